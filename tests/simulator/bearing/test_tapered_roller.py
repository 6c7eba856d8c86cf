"""The compiled bearing force law against an independent per-roller evaluation."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from simulator.bearing.defects import N_COLUMNS, Race, RacewayDefect, pack_defects
from simulator.bearing.geometry import TaperedRollerBearing, cage_ratio
from simulator.bearing.load_zone import roller_azimuths_rad
from simulator.bearing.tapered_roller import (
    CAGE_RATIO,
    bearing_force,
    cage_angle_rad,
    hertz_constant_si,
    inner_and_flange_loads,
    pack_params,
)

BEARING = TaperedRollerBearing()
HEALTHY = np.zeros((0, N_COLUMNS))


def evaluate(
    params: np.ndarray,
    defects: np.ndarray,
    rel_disp: np.ndarray,
    shaft_angle: float = 0.0,
    shaft_rate: float = 0.0,
    rel_vel: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    force = np.zeros(3)
    loads = np.zeros((2, BEARING.rollers_per_row))
    velocity = np.zeros(3) if rel_vel is None else rel_vel
    bearing_force(params, defects, rel_disp, velocity, shaft_angle, shaft_rate, force, loads)
    return force, loads


def reference_loads(bearing: TaperedRollerBearing, rel_disp: np.ndarray, azimuths: np.ndarray):
    """Design §5 written out roller by roller with numpy trigonometry (healthy bearing)."""
    alpha = bearing.contact_angle_outer_rad
    k = 35948.0 * (bearing.roller_length_m * 1e3) ** (8 / 9)  # N / mm^(10/9)
    loads = np.zeros_like(azimuths)
    force = np.zeros(3)
    for row, side in ((0, 1.0), (1, -1.0)):
        for j, psi in enumerate(azimuths[row]):
            radial = rel_disp[0] * math.sin(psi) + rel_disp[2] * math.cos(psi)
            delta_m = (radial - bearing.clearance_m / 2) * math.cos(alpha)
            delta_m += side * rel_disp[1] * math.sin(alpha)
            q = k * (delta_m * 1e3) ** (10 / 9) if delta_m > 0 else 0.0
            loads[row, j] = q
            force += q * np.array(
                [
                    math.cos(alpha) * math.sin(psi),
                    side * math.sin(alpha),
                    math.cos(alpha) * math.cos(psi),
                ]
            )
    return force, loads


def test_the_car_evaluates_this_kernel_for_its_axleboxes() -> None:
    import simulator.forces

    assert simulator.forces.bearing_force is bearing_force


def test_hertz_constant_converts_the_millimetre_formula() -> None:
    length_m, delta_m = 0.02, 12e-6
    q_mm = 35948.0 * (length_m * 1e3) ** (8 / 9) * (delta_m * 1e3) ** (10 / 9)
    assert hertz_constant_si(length_m) * delta_m ** (10 / 9) == pytest.approx(q_mm, rel=1e-12)


@pytest.mark.parametrize("seed", range(6))
def test_kernel_matches_roller_by_roller_trigonometry(seed: int) -> None:
    rng = np.random.default_rng(seed)
    params = pack_params(BEARING)
    radial_rad = rng.uniform(0.0, 2 * np.pi)
    radial_m = rng.uniform(40e-6, 80e-6)
    rel_disp = np.array(
        [
            radial_m * math.sin(radial_rad),
            rng.uniform(-20e-6, 20e-6),
            radial_m * math.cos(radial_rad),
        ]
    )
    shaft_angle = rng.uniform(-50.0, 500.0)
    force, loads = evaluate(params, HEALTHY, rel_disp, shaft_angle)
    expected_force, expected_loads = reference_loads(
        BEARING, rel_disp, roller_azimuths_rad(params, shaft_angle)
    )
    assert np.count_nonzero(expected_loads) > 4
    np.testing.assert_allclose(loads, expected_loads, rtol=1e-9, atol=1e-6)
    np.testing.assert_allclose(force, expected_force, rtol=1e-9, atol=1e-6)


@pytest.mark.parametrize(
    ("radial_m", "axial_m"),
    [(30e-6, 0.0), (80e-6, 10e-6), (60e-6, 150e-6), (400e-6, 0.0), (20e-6, 400e-6)],
)
def test_kernel_matches_the_reference_wherever_the_load_zone_sits(
    radial_m: float, axial_m: float
) -> None:
    """Load zones of a few rollers to all of them (an axial push), at every position of the
    cage over a revolution (so also across roller Z − 1 to 0)."""
    params = pack_params(BEARING)
    for shaft_angle in np.linspace(0.0, 2 * np.pi / cage_ratio(BEARING), 85):
        rel_disp = np.array([0.3 * radial_m, axial_m, radial_m])
        force, loads = evaluate(params, HEALTHY, rel_disp, shaft_angle)
        expected_force, expected_loads = reference_loads(
            BEARING, rel_disp, roller_azimuths_rad(params, shaft_angle)
        )
        np.testing.assert_allclose(loads, expected_loads, rtol=1e-9, atol=1e-6)
        np.testing.assert_allclose(force, expected_force, rtol=1e-9, atol=1e-6)


def test_centred_journal_inside_the_clearance_carries_nothing() -> None:
    params = pack_params(BEARING)
    force, loads = evaluate(params, HEALTHY, np.array([0.0, 0.0, 0.4 * BEARING.clearance_m / 2]))
    assert np.all(force == 0.0)
    assert np.all(loads == 0.0)


def test_force_points_along_the_displacement_in_any_radial_direction() -> None:
    params = pack_params(BEARING)
    magnitudes = []
    for angle in np.linspace(0.0, 2 * np.pi, 13):
        direction = np.array([math.sin(angle), 0.0, math.cos(angle)])
        force, _ = evaluate(params, HEALTHY, 60e-6 * direction)
        magnitudes.append(np.linalg.norm(force))
        assert np.dot(force, direction) / np.linalg.norm(force) > 0.999
    assert max(magnitudes) / min(magnitudes) < 1.02


def test_axial_displacement_loads_one_row_and_pushes_the_axlebox_axially() -> None:
    params = pack_params(BEARING)
    force, loads = evaluate(params, HEALTHY, np.array([0.0, 80e-6, 40e-6]))
    assert force[1] > 0.0
    assert loads[0].sum() > 2 * loads[1].sum()
    force_back, _ = evaluate(params, HEALTHY, np.array([0.0, -80e-6, 40e-6]))
    assert force_back[1] == pytest.approx(-force[1], rel=0.02)


def test_damping_adds_the_relative_velocity_times_the_bearing_damping() -> None:
    params = pack_params(BEARING)
    rel_disp = np.array([0.0, 0.0, 50e-6])
    still, _ = evaluate(params, HEALTHY, rel_disp)
    velocity = np.array([0.01, -0.02, 0.03])
    moving, _ = evaluate(params, HEALTHY, rel_disp, rel_vel=velocity)
    expected = np.array(
        [BEARING.damping_radial_n_s_m, BEARING.damping_axial_n_s_m, BEARING.damping_radial_n_s_m]
    )
    np.testing.assert_allclose(moving - still, expected * velocity, rtol=1e-12)


def test_centrifugal_force_loads_every_roller_but_not_the_resultant() -> None:
    params = pack_params(BEARING)
    rel_disp = np.array([0.0, 0.0, 50e-6])
    rate = 181.0
    still_force, still_loads = evaluate(params, HEALTHY, rel_disp, 0.0, 0.0)
    spin_force, spin_loads = evaluate(params, HEALTHY, rel_disp, 0.0, rate)
    alpha_e, alpha_f = BEARING.contact_angle_outer_rad, BEARING.contact_angle_flange_rad
    omega_cage = cage_ratio(BEARING) * rate
    centrifugal = BEARING.roller_mass_kg * BEARING.pitch_diameter_m / 2 * omega_cage**2
    cup_share = centrifugal * math.sin(alpha_f) / math.sin(alpha_e + alpha_f)
    np.testing.assert_allclose(spin_loads - still_loads, cup_share, rtol=1e-12)
    assert cup_share > 10.0
    np.testing.assert_allclose(spin_force, still_force, rtol=1e-12)


def test_roller_equilibrium_balances_cup_cone_rib_and_centrifugal_forces() -> None:
    alpha_e, alpha_i, alpha_f = np.radians([10.5, 8.0, 80.0])
    for q_e, f_c in [(5000.0, 0.0), (5000.0, 60.0), (200.0, 40.0)]:
        q_i, q_f = inner_and_flange_loads(q_e, f_c, alpha_e, alpha_i, alpha_f)
        total = (
            q_e * np.array([-math.cos(alpha_e), math.sin(alpha_e)])
            + q_i * np.array([math.cos(alpha_i), -math.sin(alpha_i)])
            + q_f * np.array([-math.cos(alpha_f), -math.sin(alpha_f)])
            + f_c * np.array([1.0, 0.0])
        )
        np.testing.assert_allclose(total, 0.0, atol=1e-9 * q_e)
        assert q_i > 0 and q_f > 0
    # centrifugal force unloads the cone and loads the rib
    spun = inner_and_flange_loads(5000.0, 60.0, alpha_e, alpha_i, alpha_f)
    still = inner_and_flange_loads(5000.0, 0.0, alpha_e, alpha_i, alpha_f)
    assert spun[0] < still[0] and spun[1] > still[1]


def test_cage_speed_lags_the_kinematic_speed_by_the_slip() -> None:
    params = pack_params(BEARING)
    ratio = cage_ratio(BEARING)
    shaft = np.linspace(0.0, 2 * np.pi * 500, 200_001)
    cage = np.array([cage_angle_rad(params, 0, angle) for angle in shaft])
    mean_slip = 1.0 - (cage[-1] - cage[0]) / (ratio * (shaft[-1] - shaft[0]))
    assert BEARING.slip_min < mean_slip < BEARING.slip_max
    rate = np.diff(cage) / np.diff(shaft) / ratio
    assert np.all(rate >= 1.0 - BEARING.slip_max - 1e-9)
    assert np.all(rate <= 1.0 - BEARING.slip_min + 1e-9)
    assert rate.std() > 0.001  # it jitters from one revolution to the next


def test_cage_angle_is_continuous_across_the_slip_table_wrap_and_below_zero() -> None:
    params = pack_params(BEARING)
    period = 2 * np.pi * BEARING.slip_table_revolutions
    for angle in (0.0, 2 * np.pi * 3, period, 7 * period):
        before = cage_angle_rad(params, 1, angle - 1e-9)
        after = cage_angle_rad(params, 1, angle + 1e-9)
        assert abs(after - before) < 1e-8


def test_slip_is_seeded() -> None:
    same = pack_params(BEARING)
    other = pack_params(replace(BEARING, slip_seed=1))
    np.testing.assert_array_equal(same, pack_params(BEARING))
    assert cage_angle_rad(same, 0, 300.0) != cage_angle_rad(other, 0, 300.0)


def shaft_angle_putting_roller_0_at(params: np.ndarray, defect_rad: float) -> float:
    """A shaft angle that puts roller 0 of row 0 exactly on the azimuth ``defect_rad``."""
    ratio = params[CAGE_RATIO]
    shaft = defect_rad / ratio
    for _ in range(20):  # fixed point through the slip lag
        shaft += (defect_rad - cage_angle_rad(params, 0, shaft)) / ratio
    return shaft


@pytest.mark.parametrize(("width_m", "depth_m"), [(1e-3, 1e-3), (2e-3, 4e-6), (0.4e-3, 1e-3)])
def test_roller_over_an_outer_defect_loses_the_reachable_depth(
    width_m: float, depth_m: float
) -> None:
    params = pack_params(replace(BEARING, clearance_m=0.0))
    defect_rad = 0.3
    shaft = shaft_angle_putting_roller_0_at(params, defect_rad)
    roller = 0
    direction = np.array([math.sin(defect_rad), 0.0, math.cos(defect_rad)])
    rel_disp = 20e-6 * direction
    defects = pack_defects([RacewayDefect(Race.OUTER, width_m, depth_m, angle_rad=defect_rad)])
    _, healthy = evaluate(params, HEALTHY, rel_disp, shaft)
    _, faulty = evaluate(params, defects, rel_disp, shaft)
    k = hertz_constant_si(BEARING.roller_length_m)
    delta = (healthy[0, roller] / k) ** 0.9
    half_d = BEARING.roller_diameter_m / 2
    reach = min(depth_m, half_d - math.sqrt(half_d**2 - width_m**2 / 4))
    assert faulty[0, roller] == pytest.approx(k * (delta - reach) ** (10 / 9), rel=1e-9)
    others = np.ones_like(healthy, dtype=bool)
    others[0, roller] = False
    np.testing.assert_array_equal(faulty[others], healthy[others])


def test_roller_enters_an_outer_defect_smoothly() -> None:
    params = pack_params(replace(BEARING, clearance_m=0.0))
    width = 1e-3
    defects = pack_defects([RacewayDefect(Race.OUTER, width)])
    rel_disp = np.array([0.0, 0.0, 20e-6])
    centre = shaft_angle_putting_roller_0_at(params, 0.0)
    roller = 0
    arc_per_shaft_rad = params[CAGE_RATIO] * BEARING.outer_race_radius_m
    shafts = centre + np.linspace(-0.8, 0.8, 801) * width / arc_per_shaft_rad
    drop = []
    for shaft in shafts:
        _, healthy = evaluate(params, HEALTHY, rel_disp, shaft)
        _, faulty = evaluate(params, defects, rel_disp, shaft)
        drop.append(healthy[0, roller] - faulty[0, roller])
    drop = np.array(drop)
    assert drop[0] == 0.0 and drop[-1] == 0.0
    assert np.argmax(drop) == pytest.approx(400, abs=3)
    steps = np.abs(np.diff(drop))
    assert steps.max() < 0.02 * drop.max()  # no step: the roller rolls over the edge


def test_inner_defect_turns_with_the_shaft() -> None:
    params = pack_params(replace(BEARING, clearance_m=0.0))
    defects = pack_defects([RacewayDefect(Race.INNER, 1e-3, angle_rad=0.0)])
    rel_disp = np.array([0.0, 0.0, 20e-6])
    hits = []
    for shaft in np.linspace(0.0, 2 * np.pi, 20_001):
        _, healthy = evaluate(params, HEALTHY, rel_disp, shaft)
        _, faulty = evaluate(params, defects, rel_disp, shaft)
        changed = np.flatnonzero((healthy - faulty)[0] > 0)
        if changed.size:
            azimuth = roller_azimuths_rad(params, shaft)[0, changed[0]]
            hits.append(math.remainder(azimuth - shaft, 2 * np.pi))
    assert len(hits) > 50
    # the roller under the defect is always at the defect, which sits at ψd0 + shaft angle
    arc = np.abs(np.array(hits)) * BEARING.inner_race_radius_m
    assert arc.max() <= 0.5e-3 + 1e-9


def test_two_defects_act_at_once() -> None:
    params = pack_params(replace(BEARING, clearance_m=0.0))
    rel_disp = np.array([0.0, 0.0, 20e-6])
    shaft = shaft_angle_putting_roller_0_at(params, 0.0)
    one = pack_defects([RacewayDefect(Race.OUTER, 1e-3)])
    second_rad = 2 * np.pi * 3 / BEARING.rollers_per_row
    both = pack_defects(
        [RacewayDefect(Race.OUTER, 1e-3), RacewayDefect(Race.OUTER, 1e-3, angle_rad=second_rad)]
    )
    _, healthy = evaluate(params, HEALTHY, rel_disp, shaft)
    _, single = evaluate(params, one, rel_disp, shaft)
    _, double = evaluate(params, both, rel_disp, shaft)
    assert single[0, 0] < healthy[0, 0] and double[0, 0] == single[0, 0]
    assert double[0, 3] < single[0, 3] == healthy[0, 3]


def test_a_defect_acts_only_on_its_row() -> None:
    params = pack_params(replace(BEARING, clearance_m=0.0))
    rel_disp = np.array([0.0, 0.0, 20e-6])
    defects = pack_defects([RacewayDefect(Race.OUTER, 1e-3, row=1)])
    touched_rows = set()
    for shaft in np.linspace(0.0, 2.0, 4001):
        _, healthy = evaluate(params, HEALTHY, rel_disp, shaft)
        _, faulty = evaluate(params, defects, rel_disp, shaft)
        touched_rows.update(np.flatnonzero(np.any(faulty != healthy, axis=1)).tolist())
    assert touched_rows == {1}


@pytest.mark.parametrize(
    "kwargs",
    [
        {"width_m": 0.05e-3},
        {"width_m": 2.5e-3},
        {"width_m": 1e-3, "depth_m": 0.0},
        {"width_m": 1e-3, "row": 2},
    ],
)
def test_bad_defects_are_refused(kwargs: dict) -> None:
    with pytest.raises(ValueError):
        RacewayDefect(Race.OUTER, **kwargs)
