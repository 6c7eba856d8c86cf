"""Static load distribution of the bearing: the journal displacement that carries a load.

Newton's method on ``bearing_force`` itself (no separate static model): find u with
F(u) = F_applied, F the force on the axlebox by the journal at zero velocity and zero
shaft rate. The roller loads at that u are the load zone; design §9.2 checks them against
Stribeck's Qmax ≈ 4.08·Fr/(Z·cos α) per row for a line contact with zero clearance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from simulator.bearing.tapered_roller import (
    COS_ALPHA,
    HALF_CLEARANCE,
    K_HERTZ,
    N_ROLLERS,
    bearing_force,
    cage_angle_rad,
)

STRIBECK_LINE_CONTACT = 4.08


@dataclass(frozen=True)
class LoadZone:
    """Static solution: displacement (m), roller loads Q (N, [2, Z]), roller azimuths (rad)."""

    rel_disp_m: np.ndarray
    roller_loads_n: np.ndarray
    roller_azimuth_rad: np.ndarray

    def loaded_arc_rad(self) -> float:
        """Angular extent of the loaded rollers of row 0, one pitch per loaded roller."""
        z = self.roller_loads_n.shape[1]
        return float(np.count_nonzero(self.roller_loads_n[0] > 0.0)) * 2.0 * np.pi / z


def stribeck_max_roller_load_n(row_load_n: float, rollers: int, contact_angle_rad: float) -> float:
    """Qmax ≈ 4.08·Fr/(Z·cos α), N, for one row of a line-contact bearing, zero clearance."""
    return STRIBECK_LINE_CONTACT * row_load_n / (rollers * np.cos(contact_angle_rad))


def roller_azimuths_rad(params: np.ndarray, shaft_angle_rad: float) -> np.ndarray:
    """Azimuth ψ_mj (rad, from +z about +y) of every roller, [2, Z]."""
    z = int(params[N_ROLLERS])
    pitch = 2.0 * np.pi * np.arange(z) / z
    return np.array([cage_angle_rad(params, row, shaft_angle_rad) + pitch for row in (0, 1)])


def solve_load_zone(
    params: np.ndarray,
    defects: np.ndarray,
    load_n: np.ndarray,
    shaft_angle_rad: float = 0.0,
    tolerance_n: float = 1e-6,
    max_iterations: int = 60,
) -> LoadZone:
    """Roller loads when the journal pushes the axlebox with ``load_n`` (x, y, z), N.

    Raises ValueError for a zero load or when Newton's method does not converge.
    """
    load = np.asarray(load_n, dtype=float)
    magnitude = float(np.linalg.norm(load))
    if magnitude == 0.0:
        raise ValueError("the load must be non-zero")
    z = int(params[N_ROLLERS])
    cos_a = params[COS_ALPHA]
    # Start beyond the solution (Hertz forces are convex in u): twice Stribeck's deflection.
    q_guess = STRIBECK_LINE_CONTACT * magnitude / (2 * z * cos_a)
    delta_guess = (q_guess / params[K_HERTZ]) ** 0.9
    u = load / magnitude * 2.0 * (params[HALF_CLEARANCE] + delta_guess / cos_a)
    zero = np.zeros(3)
    force = np.zeros(3)
    loads = np.zeros((2, z))
    step_m = 1e-10
    for _ in range(max_iterations):
        bearing_force(params, defects, u, zero, shaft_angle_rad, 0.0, force, loads)
        residual = force - load
        if np.max(np.abs(residual)) < tolerance_n * max(1.0, magnitude):
            return LoadZone(u.copy(), loads.copy(), roller_azimuths_rad(params, shaft_angle_rad))
        jacobian = np.zeros((3, 3))
        for axis in range(3):
            shifted = u.copy()
            shifted[axis] += step_m
            probe = np.zeros(3)
            bearing_force(params, defects, shifted, zero, shaft_angle_rad, 0.0, probe, loads)
            jacobian[:, axis] = (probe - force) / step_m
        u = u - np.linalg.solve(jacobian, residual)
    raise ValueError(f"load-zone solve did not converge for load {load} N")
