"""The generator API the worker streams: windows, speed profiles, stops, truth."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest

from simulator import Simulation, Window
from simulator.bearing.defects import Race, RacewayDefect
from simulator.parameters import SpeedPoint, SpeedProfile
from tests.simulator.helpers import fra, smooth


def test_windows_cover_the_duration_contiguously() -> None:
    sim = Simulation(dataclasses.replace(fra(6, 200.0), duration_s=0.05))
    windows = list(sim.windows(0.02))
    assert [w.n_samples for w in windows] == [512, 512, 256]
    for a, b in itertools.pairwise(windows):
        assert b.t0_s == pytest.approx(a.t0_s + a.n_samples / a.fs_hz)
    w = windows[0]
    assert isinstance(w, Window)
    assert w.fs_hz == 25_600.0
    assert w.axlebox_names == ("W1-L", "W1-R", "W2-L", "W2-R", "W3-L", "W3-R", "W4-L", "W4-R")
    for signal in (w.accel_vertical, w.accel_lateral, w.accel_longitudinal):
        assert signal.shape == (8, 512) and np.all(np.isfinite(signal))
    assert w.wheel_rail_forces.shape == (8, 512)
    assert w.speed_kmh.shape == (512,)
    np.testing.assert_allclose(w.speed_kmh, 200.0)
    # shaft rate = V / (2π r0) within the rolling-radius variation
    expected_hz = 200 / 3.6 / (2 * math.pi * 0.46)
    np.testing.assert_allclose(w.shaft_hz, expected_hz, rtol=2e-3)
    assert w.truth == {name: [] for name in w.axlebox_names}


def test_windows_without_duration_go_on() -> None:
    sim = Simulation(smooth(100.0))
    stream = sim.windows(0.01)
    for _ in range(3):
        next(stream)
    assert sim.time_s == pytest.approx(0.03)


def test_braking_to_a_stop_and_standing() -> None:
    profile = SpeedProfile((SpeedPoint(0.0, 9.0), SpeedPoint(1.0, 0.0)))  # −2.5 m/s²
    sim = Simulation(dataclasses.replace(smooth(), speed=profile))
    first = sim.advance(0.8)
    assert np.all(np.diff(first.speed_kmh) < 0)
    # the axleboxes decelerate with the train (absolute longitudinal acceleration)
    assert np.median(first.accel_longitudinal[:, 5000:]) == pytest.approx(-2.5, rel=0.05)
    second = sim.advance(0.3)
    assert second.speed_kmh[-1] == 0.0
    assert np.all(np.isfinite(second.accel_vertical))
    standing = sim.advance(0.2)
    assert np.all(np.abs(standing.shaft_hz) < 0.05 * first.shaft_hz[0])


def test_braking_beyond_adhesion_slides_at_mu_g() -> None:
    """Asking for 20 m/s² gets what friction allows, μ·g ≈ 3.4 m/s²: creep forces saturate."""
    profile = SpeedProfile((SpeedPoint(0.0, 100.0), SpeedPoint(1.0, 28.0)))
    sim = Simulation(dataclasses.replace(smooth(), speed=profile))
    carbody_x = sim.assembled.index.dof_table[0, 0]

    def train_speed(window: Window) -> float:
        return window.speed_kmh[-1] / 3.6 + sim.v[carbody_x]

    start = train_speed(sim.advance(0.1))
    # the wheels slide and the drive lines judder (motor and brake torques through the
    # mesh), so the car's mean deceleration is read from its speed, not a box's signal
    achieved = (train_speed(sim.advance(0.2)) - start) / 0.2
    mu_g = sim.scenario.contact.friction_coefficient * 9.81
    assert achieved == pytest.approx(-mu_g, rel=0.1)


def test_the_worker_can_change_the_speed_between_windows() -> None:
    sim = Simulation(smooth(100.0))
    sim.advance(0.02)
    with pytest.raises(ValueError, match="current speed"):
        sim.set_speed_profile(SpeedProfile.constant(200.0))
    sim.set_speed_profile(SpeedProfile((SpeedPoint(0.0, 100.0), SpeedPoint(0.1, 110.0))))
    window = sim.advance(0.1)
    assert window.speed_kmh[0] == pytest.approx(100.0, abs=0.1)
    assert window.speed_kmh[-1] == pytest.approx(110.0, abs=0.1)


def test_defects_travel_as_truth() -> None:
    defect = RacewayDefect(Race.OUTER, width_m=1e-3, depth_m=0.5e-3)
    sim = Simulation(dataclasses.replace(smooth(), defects={"W3-L": (defect,)}))
    truth = sim.advance(0.005).truth
    assert truth["W3-L"] == [
        {"race": "outer", "width_m": 1e-3, "depth_m": 0.5e-3, "angle_rad": 0.0, "row": 0}
    ]
    assert truth["W1-L"] == []


def test_too_short_a_window_is_rejected() -> None:
    sim = Simulation(smooth(100.0))
    with pytest.raises(ValueError, match="under one sample"):
        sim.advance(1e-6)
