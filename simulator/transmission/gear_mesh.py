"""Helical gear pair: time-varying mesh stiffness, mesh damping and backlash, compiled.

Mesh stiffness is proportional to the total length of the contact lines (ISO 6336 idea):
a transverse slice of the face alternates between one and two tooth pairs, two during the
fraction w = εα − 1 of each mesh cycle; the helix staggers the slices over εβ mesh cycles
across the face. Averaging the slice pattern over the stagger gives, with p the mesh
position in cycles (p = z_gear·θ_gear/2π, so the mesh frequency is z_gear × shaft rate),

    k(p) = k_m·[1 + Σ_n a_n·cos(2πn·p − φ_n)],
    a_n = 2·sin(πnw)·sinc(n·εβ)/(πn·εα),  φ_n = πn·(w + εβ),  sinc x = sin(πx)/(πx).

Pair frame (for wiring): each gear's rotation is positive in the driving sense (so
r_bp·θp = r_bg·θg without load), "loa" is the displacement along the transverse line of
action in the direction the pinion pushes the gear, "axial" along the gear axis. The normal
mesh deflection is δ = (r_bp·θp − r_bg·θg + loa_p − loa_g)·cos βb + (axial_p − axial_g)·sin βb,
the normal force F = k(p)·(δ ∓ j/2) beyond half the backlash j/2, plus c_m·δ̇, zero inside.

``params`` layout (``pack_params``): the scalar slots named below, then the harmonic
coefficients A_n = a_n·cos φ_n, then B_n = a_n·sin φ_n, n = 1…N.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from simulator.step_kernel import step_kernel

(
    GEAR_TEETH,
    MEAN_STIFFNESS,
    DAMPING,
    HALF_BACKLASH,
    PINION_BASE_RADIUS,
    GEAR_BASE_RADIUS,
    COS_BASE_HELIX,
    SIN_BASE_HELIX,
    N_HARMONICS,
) = range(9)
N_SCALARS = 9


@dataclass(frozen=True)
class HelicalGearPair:
    """Traction gear pair, SI units (29:81, ratio ≈ 2.8, design §8; geometry assumed)."""

    pinion_teeth: int = 29
    gear_teeth: int = 81
    normal_module_m: float = 0.006  # assumed: centre distance ≈ 0.35 m
    normal_pressure_angle_rad: float = math.radians(20.0)
    helix_angle_rad: float = math.radians(20.0)  # assumed
    face_width_m: float = 0.070  # assumed
    mean_mesh_stiffness_n_m: float = 1.0e9
    mesh_damping_n_s_m: float = 1.8e4  # assumed: ≈ 7 % of critical on the pinion's mass
    backlash_m: float = 0.2e-3  # assumed: total normal backlash
    harmonics: int = 12

    def __post_init__(self) -> None:
        if self.pinion_teeth < 12 or self.gear_teeth < 12:
            raise ValueError("gears need at least 12 teeth each")
        for name in ("normal_module_m", "face_width_m", "mean_mesh_stiffness_n_m", "harmonics"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        if self.mesh_damping_n_s_m < 0 or self.backlash_m < 0:
            raise ValueError("mesh damping and backlash must be >= 0")
        if not 0 <= self.helix_angle_rad < math.radians(45):
            raise ValueError("helix angle must be in [0°, 45°)")
        if not 1.0 < self.transverse_contact_ratio < 2.0:
            raise ValueError(
                f"transverse contact ratio {self.transverse_contact_ratio:.3f} outside (1, 2)"
            )

    @property
    def gear_ratio(self) -> float:
        """i = z_gear/z_pinion: pinion turns per wheel turn."""
        return self.gear_teeth / self.pinion_teeth

    @property
    def transverse_pressure_angle_rad(self) -> float:
        """αt = atan(tan αn / cos β)."""
        return math.atan(math.tan(self.normal_pressure_angle_rad) / math.cos(self.helix_angle_rad))

    @property
    def transverse_module_m(self) -> float:
        """mt = mn / cos β."""
        return self.normal_module_m / math.cos(self.helix_angle_rad)

    def pitch_radius_m(self, teeth: int) -> float:
        """r = z·mt/2."""
        return 0.5 * teeth * self.transverse_module_m

    def base_radius_m(self, teeth: int) -> float:
        """rb = r·cos αt."""
        return self.pitch_radius_m(teeth) * math.cos(self.transverse_pressure_angle_rad)

    @property
    def base_helix_angle_rad(self) -> float:
        """βb = atan(tan β·cos αt)."""
        return math.atan(
            math.tan(self.helix_angle_rad) * math.cos(self.transverse_pressure_angle_rad)
        )

    @property
    def transverse_contact_ratio(self) -> float:
        """εα = [√(ra1² − rb1²) + √(ra2² − rb2²) − a·sin αt]/(π·mt·cos αt), standard addendum mn."""
        alpha_t = self.transverse_pressure_angle_rad
        centre_distance = self.pitch_radius_m(self.pinion_teeth) + self.pitch_radius_m(
            self.gear_teeth
        )
        approach = 0.0
        for teeth in (self.pinion_teeth, self.gear_teeth):
            tip = self.pitch_radius_m(teeth) + self.normal_module_m
            approach += math.sqrt(tip**2 - self.base_radius_m(teeth) ** 2)
        path = approach - centre_distance * math.sin(alpha_t)
        return path / (math.pi * self.transverse_module_m * math.cos(alpha_t))

    @property
    def overlap_ratio(self) -> float:
        """εβ = b·sin β/(π·mn)."""
        return self.face_width_m * math.sin(self.helix_angle_rad) / (math.pi * self.normal_module_m)


def stiffness_harmonics(
    transverse_contact_ratio: float, overlap_ratio: float, harmonics: int
) -> tuple[np.ndarray, np.ndarray]:
    """(A_n, B_n), n = 1…N: k(p)/k_m = 1 + Σ A_n·cos(2πnp) + B_n·sin(2πnp) (module docstring)."""
    n = np.arange(1, harmonics + 1)
    double = transverse_contact_ratio - 1.0
    amplitude = (
        2.0
        * np.sin(np.pi * n * double)
        * np.sinc(n * overlap_ratio)
        / (np.pi * n * transverse_contact_ratio)
    )
    phase = np.pi * n * (double + overlap_ratio)
    return amplitude * np.cos(phase), amplitude * np.sin(phase)


def pack_params(pair: HelicalGearPair) -> np.ndarray:
    """Packed float64 parameters for the mesh functions."""
    scalars = np.zeros(N_SCALARS)
    scalars[GEAR_TEETH] = pair.gear_teeth
    scalars[MEAN_STIFFNESS] = pair.mean_mesh_stiffness_n_m
    scalars[DAMPING] = pair.mesh_damping_n_s_m
    scalars[HALF_BACKLASH] = 0.5 * pair.backlash_m
    scalars[PINION_BASE_RADIUS] = pair.base_radius_m(pair.pinion_teeth)
    scalars[GEAR_BASE_RADIUS] = pair.base_radius_m(pair.gear_teeth)
    scalars[COS_BASE_HELIX] = math.cos(pair.base_helix_angle_rad)
    scalars[SIN_BASE_HELIX] = math.sin(pair.base_helix_angle_rad)
    scalars[N_HARMONICS] = pair.harmonics
    cos_terms, sin_terms = stiffness_harmonics(
        pair.transverse_contact_ratio, pair.overlap_ratio, pair.harmonics
    )
    return np.concatenate([scalars, cos_terms, sin_terms])


@step_kernel()
def mesh_stiffness_n_m(params: np.ndarray, gear_angle_rad: float) -> float:
    """k(p), N/m, at the gear's rotation angle (one cos/sin, harmonics by angle addition)."""
    n_harmonics = int(params[N_HARMONICS])
    mesh_rad = params[GEAR_TEETH] * gear_angle_rad
    c1 = math.cos(mesh_rad)
    s1 = math.sin(mesh_rad)
    cn = c1
    sn = s1
    ratio = 1.0
    for n in range(n_harmonics):
        ratio += params[N_SCALARS + n] * cn + params[N_SCALARS + n_harmonics + n] * sn
        cn, sn = cn * c1 - sn * s1, sn * c1 + cn * s1
    return params[MEAN_STIFFNESS] * ratio


@step_kernel()
def mesh_deflection_m(
    params: np.ndarray,
    pinion_rotation_rad: float,
    gear_rotation_rad: float,
    pinion_loa_m: float,
    gear_loa_m: float,
    pinion_axial_m: float,
    gear_axial_m: float,
) -> float:
    """Normal mesh deflection δ, m (module docstring). Linear: given rates it returns δ̇."""
    transverse = (
        params[PINION_BASE_RADIUS] * pinion_rotation_rad
        - params[GEAR_BASE_RADIUS] * gear_rotation_rad
        + pinion_loa_m
        - gear_loa_m
    )
    return (
        transverse * params[COS_BASE_HELIX]
        + (pinion_axial_m - gear_axial_m) * params[SIN_BASE_HELIX]
    )


@step_kernel()
def mesh_force_n(
    params: np.ndarray, gear_angle_rad: float, deflection_m: float, deflection_rate_m_s: float
) -> float:
    """Normal mesh force on the gear, N: k(p)·(δ ∓ j/2) + c_m·δ̇ in contact, 0 in the backlash."""
    half_backlash = params[HALF_BACKLASH]
    if deflection_m > half_backlash:
        elastic = deflection_m - half_backlash
    elif deflection_m < -half_backlash:
        elastic = deflection_m + half_backlash
    else:
        return 0.0
    return (
        mesh_stiffness_n_m(params, gear_angle_rad) * elastic + params[DAMPING] * deflection_rate_m_s
    )


@step_kernel()
def mesh_loads(
    params: np.ndarray, normal_force_n: float, out_pinion: np.ndarray, out_gear: np.ndarray
) -> None:
    """Generalised loads of the normal force F on (loa N, axial N, torque N·m) of each gear.

    Gear: (F·cos βb, F·sin βb, F·cos βb·r_bg) (the pinion drives it); pinion:
    (−F·cos βb, −F·sin βb, −F·cos βb·r_bp) (the gear resists). These are −∂V/∂q of
    V = ½k·δ² for the coordinates of ``mesh_deflection_m``.
    """
    transverse = normal_force_n * params[COS_BASE_HELIX]
    axial = normal_force_n * params[SIN_BASE_HELIX]
    out_pinion[0] = -transverse
    out_pinion[1] = -axial
    out_pinion[2] = -transverse * params[PINION_BASE_RADIUS]
    out_gear[0] = transverse
    out_gear[1] = axial
    out_gear[2] = transverse * params[GEAR_BASE_RADIUS]
