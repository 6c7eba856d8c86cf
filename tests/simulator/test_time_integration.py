"""Design §9.6 and the issue's checks: Δt convergence, long-run stability, seamless track."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from simulator import Simulation
from simulator.parameters import SensorParameters, TrackParameters
from tests.simulator.helpers import fra, smooth


def rms(x: np.ndarray) -> np.ndarray:
    return np.sqrt(np.mean(x**2, axis=-1))


def test_halving_the_time_step_changes_the_axlebox_rms_by_under_2_percent() -> None:
    base = fra(6, 300.0)
    fine = dataclasses.replace(base, sensor=SensorParameters(steps_per_sample=8))
    coarse_w = Simulation(base).advance(0.15)
    fine_w = Simulation(fine).advance(0.15)
    r_coarse = rms(coarse_w.accel_vertical)
    r_fine = rms(fine_w.accel_vertical)
    assert np.all(r_fine > 1.0)  # a real signal, not numerical noise
    np.testing.assert_allclose(r_coarse, r_fine, rtol=0.02)
    np.testing.assert_allclose(
        rms(coarse_w.wheel_rail_forces - 62e3), rms(fine_w.wheel_rail_forces - 62e3), rtol=0.02
    )


@pytest.mark.slow
def test_stable_at_350_kmh_on_fra_class_4() -> None:
    """No blow-up, no drift: windows keep their mean load and their level (1 s here; 60 s in
    bench/ and docs/validation.md)."""
    sim = Simulation(fra(4, 350.0))
    wheel_load = sim.scenario.vehicle.total_mass_kg * 9.81 / 8
    carbody_x = sim.assembled.index.dof_table[0, 0]
    levels = []
    loads = []
    for window in sim.windows(0.25):
        assert np.all(np.isfinite(window.accel_vertical))
        # long-wave FRA 4 irregularity at 350 km/h bounces the car near 1 Hz: ±15 %
        assert window.wheel_rail_forces.mean() == pytest.approx(wheel_load, rel=0.15)
        loads.append(window.wheel_rail_forces.mean())
        levels.append(rms(window.accel_vertical).mean())
        assert abs(sim.x[carbody_x]) < 0.01  # the car holds the reference position
        if sim.time_s > 1.0 - 1e-9:
            break
    assert np.mean(loads) == pytest.approx(wheel_load, rel=0.05)
    assert max(levels) < 2.0 * min(levels)


def test_a_wheel_sees_no_seam_where_the_ring_track_closes() -> None:
    """Wheelset 1 starts 10 m ahead of the car centre and crosses the ring's closure
    (30.24 m) at t ≈ 0.243 s; a ring twice as long has no closure there. The wheel loads
    around that moment must agree."""
    short = smooth(300.0)
    long = dataclasses.replace(short, track=TrackParameters(slabs=12))
    w_short = Simulation(short).advance(0.3)
    w_long = Simulation(long).advance(0.3)
    t = w_short.time_s
    around = (t > 0.20) & (t < 0.29)
    difference = w_short.wheel_rail_forces[0, around] - w_long.wheel_rail_forces[0, around]
    dynamic = w_long.wheel_rail_forces[0, around] - w_long.wheel_rail_forces[0, around].mean()
    assert np.max(np.abs(difference)) < 0.05 * np.max(np.abs(dynamic)) + 1.0
    assert np.max(np.abs(dynamic)) > 50.0  # fastening passing does vary the load


def test_a_lateral_disturbance_dies_out_at_350_kmh() -> None:
    """Kinematic stability: wheelset 1 pushed 3 mm sideways on smooth track returns to the
    centre (a sign error in creep, conicity or the suspensions makes it hunt instead)."""
    sim = Simulation(smooth(350.0))
    table = sim.assembled.index.dof_table
    lateral = [table[sim.assembled.model.ws_body[w], 1] for w in range(4)]
    sim.x[lateral[0]] += 0.003
    sim.advance(0.6)
    early = max(abs(sim.x[i]) for i in lateral)
    sim.advance(0.6)
    late = max(abs(sim.x[i]) for i in lateral)
    assert early < 0.001
    assert late < 0.5 * early
