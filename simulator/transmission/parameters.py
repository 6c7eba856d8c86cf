"""Parameters of one traction–gear transmission (design §2, §8), SI units.

The elastic connections (motor mounts frame–motor, gearbox hanger frame–gearbox, gearbox
bearings gearbox–axle, pinion bearings pinion–gearbox) are linear three-axis
spring–dampers: they are rows of the vehicle's suspension table
(``simulator.vehicle.suspension``), so only their values live here. Values marked
*(assumed)* have no public source at hand.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from simulator.transmission.coupling import FlexibleCoupling
from simulator.transmission.gear_mesh import HelicalGearPair
from simulator.transmission.motor_torque import RunningResistance, TractionMotorControl


@dataclass(frozen=True)
class ElasticMount:
    """Linear spring–damper, (x, y, z) stiffness N/m and damping N·s/m."""

    stiffness_n_m: tuple[float, float, float]
    damping_n_s_m: tuple[float, float, float]

    def __post_init__(self) -> None:
        if len(self.stiffness_n_m) != 3 or len(self.damping_n_s_m) != 3:
            raise ValueError("a mount needs three stiffness and three damping values")
        if min(self.stiffness_n_m) < 0 or min(self.damping_n_s_m) < 0:
            raise ValueError("mount stiffness and damping must be >= 0")


@dataclass(frozen=True)
class TractionMotor:
    stator_mass_kg: float = 650.0
    rotor_inertia_kg_m2: float = 8.0  # assumed
    mounts: ElasticMount = ElasticMount((10e6, 10e6, 10e6), (20e3, 20e3, 20e3))  # damping assumed


@dataclass(frozen=True)
class Pinion:
    mass_kg: float = 30.0
    roll_inertia_kg_m2: float = 0.10  # assumed
    spin_inertia_kg_m2: float = 0.15  # assumed: 30 kg disc of the pitch radius ≈ 0.09 m
    bearings: ElasticMount = ElasticMount((5e8, 3e8, 5e8), (5e3, 5e3, 5e3))  # assumed (3–5)


@dataclass(frozen=True)
class Gearbox:
    mass_kg: float = 450.0
    pitch_inertia_kg_m2: float = 40.0  # assumed
    hanger: ElasticMount = ElasticMount((0.0, 0.0, 5e6), (0.0, 0.0, 10e3))  # damping assumed
    bearings: ElasticMount = ElasticMount((8e8, 4e8, 8e8), (8e3, 8e3, 8e3))  # assumed (1–2)


def _car_control() -> TractionMotorControl:
    # assumed: gains that make the four motors hold the 54 t car on its reference position,
    # ω = √(n·Ki·i²/(r²·M)) ≈ 2.4 rad/s with damping ratio ≈ 0.6 (n·Kp·i²/r² = 2ζωM)
    return TractionMotorControl(proportional_n_m_s_rad=1000.0, integral_n_m_rad=2000.0)


@dataclass(frozen=True)
class TransmissionLayout:
    """Where the transmission sits, m (all assumed). Along x the pinion, the gearbox's CG, its
    hanger and the motor lie from the axle towards the bogie centre; the gear is at lateral
    position ``gear_y_m`` on the axle."""

    gear_y_m: float = -0.45
    gearbox_cg_from_axle_m: float = 0.15
    hanger_from_axle_m: float = 0.55
    motor_from_axle_m: float = 0.80
    motor_y_m: float = -0.10


@dataclass(frozen=True)
class TransmissionParameters:
    """One motored wheelset's transmission (every wheelset of the motor car is motored)."""

    motor: TractionMotor = field(default_factory=TractionMotor)
    pinion: Pinion = field(default_factory=Pinion)
    gearbox: Gearbox = field(default_factory=Gearbox)
    coupling: FlexibleCoupling = field(default_factory=FlexibleCoupling)
    gears: HelicalGearPair = field(default_factory=HelicalGearPair)
    control: TractionMotorControl = field(default_factory=_car_control)
    resistance: RunningResistance = field(default_factory=RunningResistance)
    layout: TransmissionLayout = field(default_factory=TransmissionLayout)

    @property
    def mass_kg(self) -> float:
        """Stator + pinion + gearbox housing, kg (the gearwheel is part of the wheelset)."""
        return self.motor.stator_mass_kg + self.pinion.mass_kg + self.gearbox.mass_kg

    @property
    def centre_distance_m(self) -> float:
        """a = r_pinion + r_gear (pitch radii)."""
        return self.gears.pitch_radius_m(self.gears.pinion_teeth) + self.gears.pitch_radius_m(
            self.gears.gear_teeth
        )

    def __post_init__(self) -> None:
        if abs(self.control.gear_ratio - self.gears.gear_ratio) > 1e-12:
            raise ValueError(
                f"controller gear ratio {self.control.gear_ratio} differs from the gears' "
                f"{self.gears.gear_ratio}"
            )
