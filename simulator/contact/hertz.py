"""Hertz normal contact between wheel and rail.

Normal force (design §4, Zhai): P = (δ/G)^1.5 for δ > 0, 0 on loss of contact, with
G = 4.57·R^−0.149·1e-8 m/N^(2/3) for a wheel of radius R (m). The contact ellipse semi-axes
for the creep forces follow Hertz's theory: with curvature sums A = 1/(2·R_wheel)
(rolling direction) and B = 1/(2·R_rail) (transverse), the eccentricity e solves
    B/A = [E(e)/(1−e²) − K(e)] / [K(e) − E(e)],
the major semi-axis is a³ = 3·N·E(e) / (2π·E*·(A+B)·(1−e²)), E* = E/(2(1−ν²)), and the
minor one a·√(1−e²) (Johnson, Contact Mechanics, §3.5), so both scale as N^(1/3).
"""

from __future__ import annotations

import math

import scipy.optimize
import scipy.special

from simulator.step_kernel import step_kernel


def hertz_constant_m_per_n23(wheel_radius_m: float) -> float:
    """G in δ = G·P^(2/3), m/N^(2/3)."""
    if wheel_radius_m <= 0:
        raise ValueError(f"wheel radius must be positive, got {wheel_radius_m}")
    return 4.57e-8 * wheel_radius_m**-0.149


@step_kernel()
def hertz_normal_force_n(penetration_m, g_m_per_n23):
    """P = (δ/G)^1.5 for δ > 0, else 0 (loss of contact)."""
    if penetration_m <= 0.0:
        return 0.0
    ratio = penetration_m / g_m_per_n23
    return ratio * math.sqrt(ratio)


def hertz_linear_stiffness_n_m(load_n: float, g_m_per_n23: float) -> float:
    """dP/dδ = 1.5·P^(1/3)/G at load P."""
    return 1.5 * load_n ** (1.0 / 3.0) / g_m_per_n23


def ellipse_coefficients(
    wheel_radius_m: float, rail_head_radius_m: float, young_modulus_pa: float, poisson: float
) -> tuple[float, float]:
    """(c_a, c_b): semi-axes a = c_a·N^(1/3) (rolling), b = c_b·N^(1/3) (lateral), m."""
    curv_a = 0.5 / wheel_radius_m
    curv_b = 0.5 / rail_head_radius_m
    ratio = max(curv_a, curv_b) / min(curv_a, curv_b)

    def mismatch(e: float) -> float:
        m = e * e
        k, ek = scipy.special.ellipk(m), scipy.special.ellipe(m)
        return (ek / (1 - m) - k) / (k - ek) - ratio

    ecc = 0.0 if ratio < 1 + 1e-9 else scipy.optimize.brentq(mismatch, 1e-6, 1 - 1e-12)
    m = ecc * ecc
    ek = scipy.special.ellipe(m)
    e_star = young_modulus_pa / (2 * (1 - poisson**2))
    major_cubed = 3.0 * ek / (2.0 * math.pi * e_star * (curv_a + curv_b) * (1 - m))
    major = major_cubed ** (1.0 / 3.0)
    minor = major * (1 - m) ** 0.5
    # the major axis lies along the direction of the smaller curvature sum
    return (major, minor) if curv_b > curv_a else (minor, major)
