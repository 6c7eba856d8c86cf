"""Flexible coupling between the traction motor's rotor and the pinion: a torsion spring–damper.

T = k_t·(θ_rotor − θ_pinion) + c_t·(ω_rotor − ω_pinion), the torque on the pinion, N·m;
the rotor receives −T. ``params`` = [k_t N·m/rad, c_t N·m·s/rad] (``pack_params``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from simulator.step_kernel import step_kernel

STIFFNESS, DAMPING = range(2)


@dataclass(frozen=True)
class FlexibleCoupling:
    """Torsion stiffness (design §8) and damping (assumed) of the coupling."""

    torsion_stiffness_n_m_rad: float = 1.0e5
    torsion_damping_n_m_s_rad: float = 50.0  # assumed

    def __post_init__(self) -> None:
        if not self.torsion_stiffness_n_m_rad > 0 or self.torsion_damping_n_m_s_rad < 0:
            raise ValueError("coupling stiffness must be positive and damping >= 0")


def pack_params(coupling: FlexibleCoupling) -> np.ndarray:
    """Packed float64 parameters for ``coupling_torque_n_m``."""
    return np.array([coupling.torsion_stiffness_n_m_rad, coupling.torsion_damping_n_m_s_rad])


@step_kernel()
def coupling_torque_n_m(
    params: np.ndarray,
    rotor_angle_rad: float,
    pinion_angle_rad: float,
    rotor_rate_rad_s: float,
    pinion_rate_rad_s: float,
) -> float:
    """Torque on the pinion by the rotor through the coupling, N·m."""
    return params[STIFFNESS] * (rotor_angle_rad - pinion_angle_rad) + params[DAMPING] * (
        rotor_rate_rad_s - pinion_rate_rad_s
    )
