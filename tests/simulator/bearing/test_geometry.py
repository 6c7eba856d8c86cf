"""Kinematic frequencies and reachable defect depth of the axlebox bearing (design §5)."""

from __future__ import annotations

import math

import pytest

from simulator.bearing.geometry import (
    TaperedRollerBearing,
    bpfi_hz,
    bpfo_hz,
    cage_ratio,
    reachable_defect_depth_m,
)

SHAFT_RATE_300_KMH_HZ = 300 / 3.6 / 0.46 / (2 * math.pi)


def test_fault_frequencies_at_300_kmh_match_the_design_figures() -> None:
    bearing = TaperedRollerBearing()
    assert abs(SHAFT_RATE_300_KMH_HZ - 28.8) < 0.05
    assert bpfo_hz(bearing, SHAFT_RATE_300_KMH_HZ) == pytest.approx(264, abs=1.0)
    assert bpfi_hz(bearing, SHAFT_RATE_300_KMH_HZ) == pytest.approx(341, abs=1.0)


def test_fault_frequencies_add_up_to_z_times_the_shaft_rate() -> None:
    """BPFO + BPFI = Z·fr and BPFO = Z·fr·ρ (the cage turns at ρ·fr)."""
    bearing = TaperedRollerBearing()
    z = bearing.rollers_per_row
    fr = 17.0
    assert bpfo_hz(bearing, fr) + bpfi_hz(bearing, fr) == pytest.approx(z * fr)
    assert bpfo_hz(bearing, fr) == pytest.approx(z * fr * cage_ratio(bearing))


@pytest.mark.parametrize(("width_mm", "depth_um"), [(0.4, 1.7), (0.6, 3.8), (1.0, 10.4)])
def test_reachable_depth_of_a_narrow_defect_is_limited_by_the_roller(
    width_mm: float, depth_um: float
) -> None:
    depth = reachable_defect_depth_m(0.024, width_mm * 1e-3, depth_m=1e-3)
    assert depth * 1e6 == pytest.approx(depth_um, abs=0.05)
    assert depth == pytest.approx((width_mm * 1e-3) ** 2 / (4 * 0.024), rel=0.01)


def test_reachable_depth_of_a_shallow_defect_is_its_depth() -> None:
    assert reachable_defect_depth_m(0.024, 2e-3, depth_m=5e-6) == 5e-6


def test_race_radii_straddle_the_pitch_circle() -> None:
    bearing = TaperedRollerBearing()
    mean = 0.5 * (bearing.outer_race_radius_m + bearing.inner_race_radius_m)
    assert mean == pytest.approx(0.5 * bearing.pitch_diameter_m)
    gap = bearing.outer_race_radius_m - bearing.inner_race_radius_m
    assert gap == pytest.approx(
        bearing.roller_diameter_m * math.cos(bearing.contact_angle_outer_rad)
    )


@pytest.mark.parametrize(
    "kwargs",
    [
        {"rollers_per_row": 0},
        {"roller_diameter_m": 0.3},
        {"clearance_m": -1e-6},
        {"contact_angle_outer_rad": 1.0},
        {"slip_min": 0.03, "slip_max": 0.02},
        {"damping_axial_n_s_m": -1.0},
    ],
)
def test_bad_geometry_is_refused(kwargs: dict) -> None:
    with pytest.raises(ValueError):
        TaperedRollerBearing(**kwargs)


def test_defect_wider_than_the_roller_is_refused() -> None:
    with pytest.raises(ValueError, match="defect width"):
        reachable_defect_depth_m(0.024, 0.03, 1e-3)
