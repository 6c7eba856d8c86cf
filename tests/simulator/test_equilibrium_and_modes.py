"""Design §9.1 and §9.3: static equilibrium, body and track modes, the time step's margin."""

from __future__ import annotations

import math

import numpy as np
import pytest

from simulator import Simulation
from simulator.equilibrium import forces_n, weight_carrying_dofs
from simulator.modes import ModalAnalysis, modal_analysis, zhai_amplification, zhai_stability_limit
from simulator.parameters import GRAVITY_M_S2
from simulator.run import IRREGULARITY_STEP_M
from tests.simulator.helpers import fra, smooth


@pytest.fixture(scope="module")
def smooth_sim() -> Simulation:
    return Simulation(smooth(300.0))


@pytest.fixture(scope="module")
def modes(smooth_sim: Simulation) -> ModalAnalysis:
    return modal_analysis(smooth_sim)


def weight_n(sim: Simulation) -> float:
    return sim.scenario.vehicle.total_mass_kg * GRAVITY_M_S2


def test_static_wheel_loads_add_up_to_the_weight(smooth_sim: Simulation) -> None:
    loads = smooth_sim._wheel[:8]
    assert loads.sum() == pytest.approx(weight_n(smooth_sim), rel=0.005)
    np.testing.assert_allclose(loads, weight_n(smooth_sim) / 8, rtol=0.005)


def test_equilibrium_holds_on_irregular_track() -> None:
    sim = Simulation(fra(5, 300.0))
    assert sim._wheel[:8].sum() == pytest.approx(weight_n(sim), rel=0.005)
    carrying = weight_carrying_dofs(sim.assembled)
    forces, wheel = forces_n(
        sim.assembled,
        sim._scratch,
        sim.x,
        np.zeros_like(sim.x),
        0.0,
        0.0,
        sim._irr,
        sim._irr_x0,
        IRREGULARITY_STEP_M,
    )
    assert np.max(np.abs(forces[carrying])) < 1e-5 * weight_n(sim)
    assert np.std(wheel[:8]) > 10.0  # the irregularity does load the wheels unevenly


def test_running_on_smooth_track_keeps_the_mean_load() -> None:
    sim = Simulation(smooth(300.0))
    window = sim.advance(0.1)
    total = window.wheel_rail_forces.sum(axis=0).mean()
    assert total == pytest.approx(weight_n(sim), rel=0.005)


def test_body_modes_lie_in_the_expected_ranges(modes: ModalAnalysis) -> None:
    assert 0.7 <= modes.dominant("carbody") <= 1.5  # carbody bounce
    assert 0.7 <= modes.dominant("carbody-pitch") <= 2.0
    assert 5.0 <= modes.dominant("frame") <= 10.0  # bogie bounce
    assert modes.dominant("frame-pitch") > modes.dominant("frame")


def test_track_modes_lie_in_the_expected_ranges(modes: ModalAnalysis) -> None:
    # P2: unsprung mass on pads in series with the slab on mortar. With the design's
    # 40 MN/m pads and 60 MN/m mortar it falls at ~36 Hz, just below the 40–100 Hz of
    # stiffer (ballasted) tracks; see docs/validation.md.
    p2 = modes.dominant("wheelset", (20.0, 200.0))
    assert 30.0 <= p2 <= 100.0
    # pinned–pinned: Euler–Bernoulli gives (π/d)²·√(EI/m)/2π = 1.31 kHz at d = 0.63 m
    pinned = modes.dominant("pinned-pinned")
    assert 1000.0 <= pinned <= 1450.0


def test_zhai_limit_and_the_default_step(smooth_sim: Simulation, modes: ModalAnalysis) -> None:
    limit = zhai_stability_limit()
    assert limit == pytest.approx(2.0, abs=1e-6)
    assert max(abs(np.linalg.eigvals(zhai_amplification(1.05 * limit)))) > 1.0
    omega_dt = 2 * math.pi * modes.max_frequency_full_hz * smooth_sim.dt_s
    assert omega_dt < limit / 4  # the stiffest retained mode is far inside the limit
