"""Wheel indicators on the essence of the simulator's service windows (``railway.service_window``):
normal wear names nothing, a 30 um order-20 polygon names a polygon at alarm, the neighbouring
bogie wheelset's crosstalk names nothing, a 40 mm flat's impact train names a flat at alarm
and its partner boxes' share at most a warning. The nominal shaft rate (0.46 m wheels) is
3.4 % above the true one (0.4452 m), as in the simulator's scenarios."""

from __future__ import annotations

import numpy as np
import pytest

from backend.detection import diagnose
from backend.detection.indicators import comb_log_p
from backend.detection.wheel import (
    FLAT_ALARM_FRACTION,
    FLAT_MIN_PEAK_RATIO,
    FLAT_WARNING_FRACTION,
    POLYGON_ALARM_MPS2,
    TABLE_ERROR,
    _fisher_log_p_floor,
    angle_energy,
)

from .railway import FS, ORDERS, SHAFT_HZ, TRUE_SHAFT_HZ, railway_window, service_window

SEEDS = range(8)


def test_normal_wear_names_no_wheel_fault() -> None:
    found = [diagnose(service_window(seed=s), FS, SHAFT_HZ, ORDERS) for s in SEEDS]
    assert [d.wheel_fault for d in found] == ["none"] * len(found)
    assert all(d.wheel["wheel_polygon"].amplitude < POLYGON_ALARM_MPS2 for d in found)


def test_a_30um_polygon_alarms_and_its_neighbour_does_not() -> None:
    polygon = [diagnose(service_window(s, polygon_mps2=15.5), FS, SHAFT_HZ, ORDERS) for s in SEEDS]
    for d in polygon:
        indicator = d.wheel["wheel_polygon"]
        assert d.wheel_fault == "wheel_polygon" and indicator.status == "alarm"
        assert indicator.order == 20
        assert indicator.amplitude == pytest.approx(15.5, rel=0.15)
        assert d.wheel["wheel_flat"].status == "ok" and d.fault == "none"
    neighbour = [diagnose(service_window(s, polygon_mps2=8.0), FS, SHAFT_HZ, ORDERS) for s in SEEDS]
    assert all(d.wheel_fault == "none" for d in neighbour)


def test_a_flat_alarms_and_its_partner_box_at_most_warns() -> None:
    flat = [diagnose(service_window(s, flat_fraction=0.6), FS, SHAFT_HZ, ORDERS) for s in SEEDS]
    for d in flat:
        indicator = d.wheel["wheel_flat"]
        assert d.wheel_fault == "wheel_flat" and indicator.status == "alarm"
        assert indicator.amplitude == pytest.approx(0.6, abs=0.1)
        assert indicator.frequency_hz == pytest.approx(TRUE_SHAFT_HZ, rel=1e-3)
        assert d.wheel["wheel_polygon"].status != "alarm" and d.fault == "none"
    partner = [diagnose(service_window(s, flat_fraction=0.15), FS, SHAFT_HZ, ORDERS) for s in SEEDS]
    assert all(d.wheel["wheel_flat"].status != "alarm" for d in partner)
    assert all(d.wheel["wheel_polygon"].status != "alarm" for d in partner)


@pytest.mark.parametrize("speed_factor", [1.0, 0.2])
def test_a_wheel_flat_is_named_and_never_a_race_fault(speed_factor: float) -> None:
    """One ringing impact per wheel revolution (10 x the noise RMS) at 300 and 60 km/h, the
    rate given 3 % off: a wheel flat in every window, at alarm at 300 km/h (0.65 of the
    energy at the flat's angle) and at least warning at 60 km/h (the same impacts five
    times rarer: 0.28), never a race alarm; healthy windows name no wheel fault."""
    shaft = SHAFT_HZ * speed_factor
    found = [
        diagnose(
            railway_window("none", seed=60 + s, flat_level=10.0, shaft_hz=shaft),
            FS,
            shaft * 1.03,
            ORDERS,
        )
        for s in range(10)
    ]
    assert all(d.wheel_fault == "wheel_flat" for d in found)
    level = "alarm" if speed_factor == 1.0 else "warning"
    assert all(d.wheel["wheel_flat"].status == level for d in found)
    limit = FLAT_ALARM_FRACTION if speed_factor == 1.0 else FLAT_WARNING_FRACTION
    assert all(d.wheel["wheel_flat"].amplitude >= limit for d in found)
    assert all(d.status != "alarm" and d.fault == "none" for d in found)
    assert all(d.gated_impacts == 0 for d in found)  # a steady train is not gated
    healthy = [
        diagnose(railway_window("none", seed=80 + s), FS, SHAFT_HZ, ORDERS) for s in range(10)
    ]
    assert all(d.wheel_fault == "none" for d in healthy)
    data = found[0].to_dict()
    assert set(data["wheel"]) == {"wheel_flat", "wheel_polygon"}


@pytest.mark.parametrize("error", [0.03, -0.03])
def test_a_flat_is_not_read_as_an_inner_race_of_whole_order(error: float) -> None:
    """The railway flat (10 x noise) with the rate given 3 % off: the BPFI comb (12.1 orders)
    can fit a shaft rate f' at which its lines are the flat's integer orders 11, 12, 13, 23,
    ... of f_k = 12.1 f' / 12 (seeds 805 and 809 raised an inner-race alarm at both errors
    before the wheel-order test, ``wheel.wheel_order_combs``); no window names a race now,
    and the flat is named in every one."""
    found = [
        diagnose(
            railway_window("none", seed=800 + s, flat_level=10.0, shaft_hz=SHAFT_HZ),
            FS,
            SHAFT_HZ * (1 + error),
            ORDERS,
        )
        for s in range(10)
    ]
    assert all(d.fault == "none" and d.wheel_fault == "wheel_flat" for d in found)


@pytest.mark.parametrize("fault", ["outer", "inner"])
def test_a_race_fault_beside_a_flat_on_its_own_wheel_keeps_its_alarm(fault: str) -> None:
    """A race defect at -10 dB and a flat (10 x noise) on the same wheelset, the rate given
    3 % off: the flat's integer orders are orders of the race's own shaft rate, so the
    wheel-order test leaves the race alone: the right alarm in 10 of 10 windows."""
    found = [
        diagnose(
            railway_window(fault, seed=900 + s, flat_level=10.0, shaft_hz=SHAFT_HZ),
            FS,
            SHAFT_HZ * 1.03,
            ORDERS,
        )
        for s in range(10)
    ]
    assert all(d.status == "alarm" and d.fault == fault for d in found)


def test_a_polygon_beside_a_race_fault_is_read_at_its_peak() -> None:
    """An order-12 line of 15 m/s^2 (the noise 1 m/s^2 RMS) beside an outer-race defect,
    0.5 s windows, the rate given 3 % off: the shaft rate then comes from the race comb,
    known to the slip tolerance only, so the line may lie several bins from order 12 of it;
    read at its peak within that band it is an alarm at its amplitude in 10 of 10 windows
    (read at the comb's rate, 2 of them read 2.6 m/s^2, ``ok``)."""
    found = [
        diagnose(
            railway_window("outer", seed=500 + s, polygon=(12, 15.0), duration_s=0.5),
            FS,
            SHAFT_HZ * 1.03,
            ORDERS,
        )
        for s in range(10)
    ]
    assert all(d.fault == "outer" and d.shaft_source == "outer" for d in found)
    polygon = [d.wheel["wheel_polygon"] for d in found]
    assert all(p.status == "alarm" and p.order == 12 for p in polygon)
    assert all(p.amplitude == pytest.approx(15.0, rel=0.05) for p in polygon)


def test_angle_energy_of_an_impact_train_and_of_noise() -> None:
    """Impacts once per revolution (rate given 3 % off): the rate is found, the energy sits
    at one wheel angle; a sinusoid at order 20 and white noise spread theirs evenly."""
    n = int(FS)
    t = np.arange(n) / FS
    x = np.zeros(n)
    x[(np.arange(0.01, 1, 1 / 29.0) * FS).astype(int)] = 1.0
    energy = angle_energy(x, FS, 29.0 * 1.03, 0.08)
    assert energy.rate_hz == pytest.approx(29.0, rel=1e-3)
    assert energy.fraction > 0.9 and energy.peak_ratio > 100 and energy.log_p < -100
    for spread in (np.sin(2 * np.pi * 20 * 29.0 * t), np.random.default_rng(1).standard_normal(n)):
        energy = angle_energy(spread, FS, 29.0, 0.08)
        assert energy.fraction < 0.1 and energy.peak_ratio < FLAT_MIN_PEAK_RATIO


def test_the_fisher_floor_of_the_wheel_order_test_lies_below_the_comb_p_value() -> None:
    """``wheel._fisher_log_p_floor`` is below ``comb_log_p`` (less its tables' error) for
    1 to 200 lines and Fisher sums 0 to 20 000 (tables, far tables and the exact tail): a
    comb the wheel-order test skips could not have been present; for one line it is the
    tail itself, ln p = -x / 2."""
    n = np.arange(1, 201)[:, None]
    sums = np.concatenate((np.linspace(0.0, 600.0, 1201), np.linspace(600.0, 20_000.0, 971)))
    floor = _fisher_log_p_floor(sums[None, :], n)
    assert np.all(comb_log_p(sums[None, :], n) >= floor - TABLE_ERROR / 10)
    assert np.allclose(floor[0], -sums / 2)
