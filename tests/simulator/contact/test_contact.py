"""Wheel–rail contact laws: Hertz, creep saturation, conical tread and flange."""

from __future__ import annotations

import math

import numpy as np
import pytest

from simulator.contact.creep import kalker_coefficients, saturated_creep_forces_n
from simulator.contact.hertz import (
    ellipse_coefficients,
    hertz_constant_m_per_n23,
    hertz_linear_stiffness_n_m,
    hertz_normal_force_n,
)
from simulator.contact.wheel_profile import flange_force_n, rolling_radius_m


def test_hertz_force_inverts_the_deflection_law_and_loses_contact() -> None:
    g = hertz_constant_m_per_n23(0.46)
    for load in (1e3, 62e3, 2e5):
        assert hertz_normal_force_n(g * load ** (2 / 3), g) == pytest.approx(load, rel=1e-12)
    assert hertz_normal_force_n(-1e-6, g) == 0.0
    assert hertz_normal_force_n(0.0, g) == 0.0
    # the linearised stiffness is the derivative
    d0 = g * 62e3 ** (2 / 3)
    numeric = (hertz_normal_force_n(d0 + 1e-9, g) - hertz_normal_force_n(d0 - 1e-9, g)) / 2e-9
    assert hertz_linear_stiffness_n_m(62e3, g) == pytest.approx(numeric, rel=1e-5)


def test_circular_contact_has_the_classical_radius() -> None:
    """Crossed cylinders of equal radius R act as a sphere R on a flat: a³ = 3·N·R/(4·E*)."""
    young, nu, radius = 2.1e11, 0.3, 0.5
    c_a, c_b = ellipse_coefficients(radius, radius, young, nu)
    e_star = young / (2 * (1 - nu**2))
    r_eff = radius
    assert c_a == pytest.approx(c_b, rel=1e-6)
    assert c_a == pytest.approx((3 * r_eff / (4 * e_star)) ** (1 / 3), rel=1e-6)


def test_wheel_rail_ellipse_is_longer_along_the_rail() -> None:
    c_a, c_b = ellipse_coefficients(0.46, 0.30, 2.06e11, 0.25)
    a = c_a * 62e3 ** (1 / 3)
    b = c_b * 62e3 ** (1 / 3)
    assert a > b
    assert 4e-3 < a < 9e-3 and 3e-3 < b < 8e-3  # mm-sized ellipse under a 62 kN wheel


def test_kalker_coefficients_interpolate_and_reject_out_of_range() -> None:
    c11, c22 = kalker_coefficients(1.0)
    assert (c11, c22) == pytest.approx((4.12, 3.67))
    assert kalker_coefficients(1.3)[0] > c11
    with pytest.raises(ValueError, match="Kalker"):
        kalker_coefficients(20.0)


def test_creep_forces_are_linear_when_small_and_saturate_at_friction() -> None:
    out = np.empty(2)
    f11, f22, mu_n = 9e6, 8e6, 0.35 * 62e3
    saturated_creep_forces_n(1e-6, -2e-6, f11, f22, mu_n, out)
    np.testing.assert_allclose(out, [-f11 * 1e-6, f22 * 2e-6], rtol=1e-3)
    saturated_creep_forces_n(0.05, 0.05, f11, f22, mu_n, out)
    assert math.hypot(*out) == pytest.approx(mu_n, rel=1e-12)
    assert out[0] < 0 and out[1] < 0  # opposes the slip
    saturated_creep_forces_n(0.05, 0.0, f11, f22, 0.0, out)
    assert tuple(out) == (0.0, 0.0)  # no load, no creep force


def test_conical_tread_and_flange() -> None:
    r0, lam = 0.46, 0.15
    assert rolling_radius_m(r0, lam, 1.0, 0.004) == pytest.approx(r0 + 0.0006)
    assert rolling_radius_m(r0, lam, -1.0, 0.004) == pytest.approx(r0 - 0.0006)
    assert flange_force_n(1.0, 0.007, 0.008, 5e7) == 0.0
    # left flange touches when the wheelset moves left past the clearance: pushed right
    assert flange_force_n(1.0, 0.009, 0.008, 5e7) == pytest.approx(-5e7 * 0.001)
    assert flange_force_n(-1.0, -0.009, 0.008, 5e7) == pytest.approx(5e7 * 0.001)
