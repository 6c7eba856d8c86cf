"""Load zone of the axlebox bearing under a pure radial load (design §9.2)."""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import pytest

from simulator.bearing.defects import N_COLUMNS
from simulator.bearing.geometry import TaperedRollerBearing
from simulator.bearing.load_zone import solve_load_zone, stribeck_max_roller_load_n
from simulator.bearing.tapered_roller import pack_params

BEARING = TaperedRollerBearing()
HEALTHY = np.zeros((0, N_COLUMNS))
RADIAL_LOAD_N = 60e3  # about an axlebox's share of the car's weight


def resultant_of_roller_loads(bearing: TaperedRollerBearing, zone) -> np.ndarray:
    """Σ Q·(cos α·sin ψ, ±sin α, cos α·cos ψ) over both rows."""
    alpha = bearing.contact_angle_outer_rad
    q, psi = zone.roller_loads_n, zone.roller_azimuth_rad
    return np.array(
        [
            np.sum(q * np.cos(alpha) * np.sin(psi)),
            np.sin(alpha) * (q[0].sum() - q[1].sum()),
            np.sum(q * np.cos(alpha) * np.cos(psi)),
        ]
    )


@pytest.mark.parametrize("shaft_angle", [0.0, 0.07, 0.15, 1.0])
def test_zero_clearance_max_roller_load_is_stribecks(shaft_angle: float) -> None:
    params = pack_params(replace(BEARING, clearance_m=0.0))
    zone = solve_load_zone(params, HEALTHY, np.array([0.0, 0.0, RADIAL_LOAD_N]), shaft_angle)
    expected = stribeck_max_roller_load_n(
        RADIAL_LOAD_N / 2, BEARING.rollers_per_row, BEARING.contact_angle_outer_rad
    )
    assert zone.roller_loads_n.max() == pytest.approx(expected, rel=0.015)
    assert zone.loaded_arc_rad() == pytest.approx(np.pi, abs=2 * np.pi / 21 + 1e-9)


@pytest.mark.parametrize("clearance_m", [0.0, 0.05e-3])
@pytest.mark.parametrize("load_n", [[0.0, 0.0, 60e3], [5e3, 0.0, 40e3], [0.0, 3e3, 60e3]])
def test_roller_loads_add_up_to_the_applied_load(clearance_m: float, load_n: list) -> None:
    bearing = replace(BEARING, clearance_m=clearance_m)
    load = np.array(load_n)
    zone = solve_load_zone(pack_params(bearing), HEALTHY, load, 0.2)
    np.testing.assert_allclose(
        resultant_of_roller_loads(bearing, zone), load, atol=2e-6 * np.linalg.norm(load)
    )


def test_clearance_narrows_the_zone_and_raises_the_peak() -> None:
    arcs, peaks = [], []
    for clearance_m in (0.0, 0.02e-3, 0.05e-3, 0.1e-3):
        params = pack_params(replace(BEARING, clearance_m=clearance_m))
        zone = solve_load_zone(params, HEALTHY, np.array([0.0, 0.0, RADIAL_LOAD_N]))
        arcs.append(zone.loaded_arc_rad())
        peaks.append(zone.roller_loads_n.max())
    assert all(a > b for a, b in itertools.pairwise(arcs))
    assert all(a < b for a, b in itertools.pairwise(peaks))


def test_the_zone_is_centred_on_the_load_direction() -> None:
    params = pack_params(BEARING)
    angle = 0.6
    load = RADIAL_LOAD_N * np.array([np.sin(angle), 0.0, np.cos(angle)])
    zone = solve_load_zone(params, HEALTHY, load)
    q, psi = zone.roller_loads_n[0], zone.roller_azimuth_rad[0]
    centroid = np.angle(np.sum(q * np.exp(1j * psi)))
    assert centroid == pytest.approx(angle, abs=0.02)


def test_a_zero_load_is_refused() -> None:
    with pytest.raises(ValueError, match="non-zero"):
        solve_load_zone(pack_params(BEARING), HEALTHY, np.zeros(3))
