"""Geometry of the axlebox double-row tapered roller bearing and its kinematic frequencies.

Starting values from design §5 (130 × 240 × 160 mm axlebox TRB); the ones marked
*(assumed)* there have no public source and live only here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class TaperedRollerBearing:
    """Double-row tapered roller bearing, SI units.

    ``contact_angle_outer_rad`` (αe) is the cup contact angle used for the deflection
    projection and the kinematics; αi and αf (inner race, flange) enter only the
    roller equilibrium. ``clearance_m`` is the radial clearance g of design §5: the total
    radial play, so a centred journal has g/2 to take up before a roller is loaded.
    Slip: the cage lags its kinematic angle by a fraction drawn uniformly in
    [``slip_min``, ``slip_max``] for each shaft revolution, seeded by ``slip_seed``.
    """

    rollers_per_row: int = 21
    pitch_diameter_m: float = 0.185
    roller_diameter_m: float = 0.024
    roller_length_m: float = 0.020  # effective contact length (assumed)
    roller_mass_kg: float = 0.071  # steel cylinder of d × L (assumed)
    contact_angle_outer_rad: float = math.radians(10.5)
    contact_angle_inner_rad: float = math.radians(8.0)
    contact_angle_flange_rad: float = math.radians(80.0)  # (assumed)
    clearance_m: float = 0.05e-3  # (assumed)
    damping_radial_n_s_m: float = 5.0e4  # (assumed): ≈ 6 % of critical for the axlebox mode
    damping_axial_n_s_m: float = 5.0e4  # (assumed)
    slip_min: float = 0.01
    slip_max: float = 0.02
    slip_seed: int = 0
    slip_table_revolutions: int = 64

    def __post_init__(self) -> None:
        for name in (
            "rollers_per_row",
            "pitch_diameter_m",
            "roller_diameter_m",
            "roller_length_m",
            "slip_table_revolutions",
        ):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        for name in (
            "roller_mass_kg",
            "clearance_m",
            "damping_radial_n_s_m",
            "damping_axial_n_s_m",
        ):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")
        if self.roller_diameter_m >= self.pitch_diameter_m:
            raise ValueError("roller_diameter_m must be smaller than pitch_diameter_m")
        for name in ("contact_angle_outer_rad", "contact_angle_inner_rad"):
            if not 0 <= getattr(self, name) < math.pi / 4:
                raise ValueError(f"{name} must be in [0, π/4), got {getattr(self, name)}")
        if not 0 < self.contact_angle_flange_rad < math.pi / 2:
            raise ValueError("contact_angle_flange_rad must be in (0, π/2)")
        if not 0 <= self.slip_min <= self.slip_max < 0.2:
            raise ValueError(
                f"need 0 <= slip_min <= slip_max < 0.2, got {self.slip_min}, {self.slip_max}"
            )

    @property
    def diameter_ratio(self) -> float:
        """γ = (d/dm)·cos αe, the ratio in all kinematic frequencies."""
        return (
            self.roller_diameter_m / self.pitch_diameter_m * math.cos(self.contact_angle_outer_rad)
        )

    @property
    def outer_race_radius_m(self) -> float:
        """Radius of the roller–outer-race contact line, (dm + d·cos αe)/2."""
        return 0.5 * self.pitch_diameter_m * (1.0 + self.diameter_ratio)

    @property
    def inner_race_radius_m(self) -> float:
        """Radius of the roller–inner-race contact line, (dm − d·cos αe)/2."""
        return 0.5 * self.pitch_diameter_m * (1.0 - self.diameter_ratio)


def cage_ratio(bearing: TaperedRollerBearing) -> float:
    """ωc/ωw = (1 − γ)/2, the cage (orbital) speed per shaft speed without slip."""
    return 0.5 * (1.0 - bearing.diameter_ratio)


def bpfo_hz(bearing: TaperedRollerBearing, shaft_rate_hz: float) -> float:
    """Ball-pass frequency of the outer race, BPFO = (Z/2)·fr·(1 − γ), Hz."""
    return 0.5 * bearing.rollers_per_row * shaft_rate_hz * (1.0 - bearing.diameter_ratio)


def bpfi_hz(bearing: TaperedRollerBearing, shaft_rate_hz: float) -> float:
    """Ball-pass frequency of the inner race, BPFI = (Z/2)·fr·(1 + γ), Hz."""
    return 0.5 * bearing.rollers_per_row * shaft_rate_hz * (1.0 + bearing.diameter_ratio)


def reachable_defect_depth_m(roller_diameter_m: float, width_m: float, depth_m: float) -> float:
    """Depth a roller of diameter d reaches in a defect of width b and depth h.

    H = min(h, d/2 − √(d²/4 − b²/4)) ≈ b²/(4d) for b ≪ d (design §5).
    """
    if not 0 < width_m < roller_diameter_m:
        raise ValueError(f"defect width must be in (0, d={roller_diameter_m} m), got {width_m}")
    half_d = 0.5 * roller_diameter_m
    return min(depth_m, half_d - math.sqrt(half_d**2 - 0.25 * width_m**2))
