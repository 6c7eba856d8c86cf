"""The generator API of part 2: per-axlebox bearings and seeds, defects changed between
windows, the sensor's noise floor and bandwidth, shipped defect scenarios."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.signal

from simulator import Simulation, load_scenario
from simulator.bearing import tapered_roller
from simulator.bearing.defects import Race, RacewayDefect
from simulator.bearing.geometry import TaperedRollerBearing
from simulator.parameters import SensorParameters
from simulator.run import bearing_rows
from tests.simulator.helpers import fra, smooth

SLIP_START = tapered_roller.N_SCALARS + 2 * 21


def rms(x: np.ndarray) -> np.ndarray:
    return np.sqrt(np.mean(x**2, axis=-1))


def test_each_axlebox_has_its_own_seeded_roller_slip() -> None:
    rows = bearing_rows(fra(6, 300.0))
    assert rows.shape[0] == 8
    slips = rows[:, SLIP_START : SLIP_START + 64]
    assert len({tuple(s) for s in slips}) == 8  # all different
    assert np.all((slips >= 0.01) & (slips <= 0.02))
    np.testing.assert_array_equal(rows, bearing_rows(fra(6, 300.0)))  # reproducible
    other_seed = bearing_rows(dataclasses.replace(fra(6, 300.0), seed=2))
    assert not np.array_equal(rows[:, SLIP_START:], other_seed[:, SLIP_START:])


def test_the_scenario_bearing_reaches_the_model() -> None:
    bearing = TaperedRollerBearing(clearance_m=0.1e-3)
    rows = bearing_rows(dataclasses.replace(fra(6, 300.0), bearing=bearing))
    assert rows[0, tapered_roller.HALF_CLEARANCE] == pytest.approx(0.05e-3)


def test_a_defect_set_between_windows_appears_in_the_signal_and_the_truth() -> None:
    """The worker's progressive scenario: the model runs on, the defect grows."""
    sim = Simulation(fra(6, 300.0))
    reference = Simulation(fra(6, 300.0))
    for s in (sim, reference):
        s.advance(0.05)
    sim.set_defects("W2-R", [RacewayDefect(Race.OUTER, 1.0e-3)])
    grown = sim.advance(0.1)
    healthy = reference.advance(0.1)
    assert grown.truth["W2-R"][0]["race"] == "outer"
    assert grown.truth["W2-R"][0]["width_m"] == 1.0e-3
    assert healthy.truth["W2-R"] == []
    gain = rms(grown.accel_vertical) - rms(healthy.accel_vertical)
    assert gain[3] > 1.0
    assert np.all(np.abs(np.delete(gain, 3)) < 0.05 * gain[3])
    sim.set_defects(3, [])  # by index; healthy again
    assert sim.advance(0.01).truth["W2-R"] == []
    assert sim.scenario.defects == {}


def test_bad_defect_changes_are_refused() -> None:
    sim = Simulation(smooth(100.0))
    with pytest.raises(ValueError, match="unknown axlebox"):
        sim.set_defects("W5-L", [])
    with pytest.raises(ValueError, match="0–7"):
        sim.set_defects(8, [])
    with pytest.raises(ValueError, match="at most 4"):
        sim.set_defects(0, [RacewayDefect(Race.OUTER, 1e-3)] * 5)


def test_the_sensor_noise_floor_is_seeded_white_noise_of_the_set_level() -> None:
    quiet = dataclasses.replace(smooth(100.0), sensor=SensorParameters(noise_rms_m_s2=0.0))
    noisy = dataclasses.replace(smooth(100.0), sensor=SensorParameters(noise_rms_m_s2=0.5))
    a = Simulation(quiet).advance(0.1).accel_vertical
    b = Simulation(noisy).advance(0.1).accel_vertical
    assert rms(b - a) == pytest.approx(0.5, rel=0.05)
    np.testing.assert_array_equal(b, Simulation(noisy).advance(0.1).accel_vertical)


def test_the_sensor_bandwidth_cuts_the_impacts_ringing() -> None:
    """A 1 mm outer defect rings the 5 kHz housing mode: inside a 10.24 kHz bandwidth it is
    recorded, with a 3.2 kHz bandwidth (0.125 of the rate) it is cut."""
    base = load_scenario("outer-1mm-300kmh-fra6")
    narrow = dataclasses.replace(base, sensor=SensorParameters(passband_fraction=0.125))
    levels = []
    for scenario in (base, narrow):
        window = Simulation(scenario).advance(0.1)
        f, p = scipy.signal.welch(window.accel_vertical[0], fs=window.fs_hz, nperseg=1024)
        levels.append(np.sum(p[(f > 4500) & (f < 5500)]))
    assert levels[1] < 1e-3 * levels[0]


def test_the_defect_scenarios_ship() -> None:
    outer = load_scenario("outer-1mm-300kmh-fra6")
    assert outer.defects["W1-L"][0].race == Race.OUTER
    inner = load_scenario("inner-0.6mm-300kmh-fra6")
    assert inner.defects["W2-R"][0].width_m == 0.6e-3
    mixed = load_scenario("mixed-defects-300kmh-fra6")
    assert len(mixed.defects["W3-R"]) == 2
