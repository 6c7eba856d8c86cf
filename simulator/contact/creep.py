"""Creep forces: Kalker's linear theory with Shen–Hedrick–Elkins saturation.

Linear (spin neglected): F'x = −f11·ξx, F'y = −f22·ξy, f11 = G·a·b·C11, f22 = G·a·b·C22,
with G the shear modulus, a, b the Hertz semi-axes and C11, C22 Kalker's coefficients
(ν = 0.25) at the ellipse's a/b. Saturation (Shen, Hedrick & Elkins 1983): with
F' = √(F'x² + F'y²) and β = F'/(μN),
    F = μN·(β − β²/3 + β³/27) for β ≤ 3, F = μN otherwise,
and both components scaled by F/F'.
"""

from __future__ import annotations

import math

import numpy as np

from simulator.step_kernel import step_kernel

# Kalker (1967), ν = 0.25, as tabulated in Kalker's thesis and Garg & Dukkipati (1984);
# entered by hand — check against the source. Keys: g = a/b for a ≤ b, then a/b = 1/(b/a).
_KALKER_A_OVER_B = np.array(
    [
        *(0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0),
        *(1 / g for g in (0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3, 0.2, 0.1)),
    ]
)
_KALKER_C11 = np.array(
    [
        3.31,
        3.37,
        3.44,
        3.53,
        3.62,
        3.72,
        3.81,
        3.91,
        4.01,
        4.12,
        4.22,
        4.36,
        4.54,
        4.78,
        5.10,
        5.57,
        6.34,
        7.78,
        11.7,
    ]
)
_KALKER_C22 = np.array(
    [
        2.52,
        2.63,
        2.75,
        2.88,
        3.01,
        3.14,
        3.28,
        3.41,
        3.54,
        3.67,
        3.81,
        3.99,
        4.21,
        4.50,
        4.85,
        5.32,
        6.14,
        7.57,
        12.8,
    ]
)


def kalker_coefficients(a_over_b: float) -> tuple[float, float]:
    """(C11, C22) at the ellipse aspect ratio a/b (a along the rolling direction)."""
    if not _KALKER_A_OVER_B[0] <= a_over_b <= _KALKER_A_OVER_B[-1]:
        raise ValueError(f"a/b = {a_over_b:.3f} is outside Kalker's table (0.1–10)")
    log_ratio = np.log(_KALKER_A_OVER_B)
    x = math.log(a_over_b)
    return float(np.interp(x, log_ratio, _KALKER_C11)), float(np.interp(x, log_ratio, _KALKER_C22))


@step_kernel()
def saturated_creep_forces_n(xi_x, xi_y, f11_n, f22_n, mu_normal_n, out):
    """out[0], out[1] = (Fx, Fy) on the wheel from creepages ξx, ξy (Kalker + SHE)."""
    fx = -f11_n * xi_x
    fy = -f22_n * xi_y
    f_lin = math.sqrt(fx * fx + fy * fy)
    if f_lin <= 0.0 or mu_normal_n <= 0.0:
        out[0] = 0.0
        out[1] = 0.0
        return
    beta = f_lin / mu_normal_n
    if beta <= 3.0:
        f_sat = mu_normal_n * (beta - beta * beta / 3.0 + beta * beta * beta / 27.0)
    else:
        f_sat = mu_normal_n
    scale = f_sat / f_lin
    out[0] = fx * scale
    out[1] = fy * scale
