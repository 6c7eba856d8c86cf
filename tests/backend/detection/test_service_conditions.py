"""Detection in service: an unknown true shaft rate, integer fault orders, one line of
another origin, and the shaft rate the window itself shows (railway-bearing faults of
``railway.py``: BPFO 9.9, BPFI 12.1 shaft orders, bursts with 1-2 % spacing jitter, 1 s at
25.6 kHz, -10 dB)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from backend.detection import DetectionConfig, DetectionError, FaultOrders, diagnose
from tests.backend.detection.railway import FS, ORDERS, SHAFT_HZ, explain, railway_window

SPEED_ERRORS = (-0.08, -0.05, -0.02, -0.01, 0.0, 0.01, 0.02, 0.05, 0.08)
NAME = {"outer": "bpfo", "inner": "bpfi"}


def right_alarm(d: object, fault: str) -> bool:
    return d.status == "alarm" and d.fault == fault  # type: ignore[attr-defined]


@pytest.mark.parametrize("fault", ["outer", "inner"])
def test_detection_with_the_given_shaft_rate_off_by_up_to_8_percent(fault: str) -> None:
    """The shaft rate given is the true one times 1 + e, e in -8 .. +8 %: at -10 dB the right
    alarm in 95 % of the windows (measured on 180 per race, docs/detection.md; here 45, so
    the bound is the binomial mean - 2 sd of a 95 % rate: 39), none the wrong race, and the
    race's comb puts the shaft rate within its stated uncertainty of the truth."""
    found = [
        diagnose(railway_window(fault, seed=200 + 10 * k + s), FS, SHAFT_HZ * (1 + e), ORDERS)
        for k, e in enumerate(SPEED_ERRORS)
        for s in range(5)
    ]
    hits = [d for d in found if right_alarm(d, fault)]
    n = len(found)
    assert len(hits) >= math.floor(0.95 * n - 2 * math.sqrt(n * 0.95 * 0.05))
    assert all(d.fault in (fault, "none") for d in found)
    for d in hits:
        assert d.shaft_source in (fault, "shaft lines")
        assert abs(d.shaft_hz_estimate - SHAFT_HZ) <= d.shaft_hz_uncertainty + 1e-9


@pytest.mark.parametrize(
    ("fault", "order"),
    [
        ("outer", 2.0),
        ("outer", 3.0),
        ("outer", 4.0),
        ("outer", 7.0),
        ("outer", 10.0),
        ("inner", 2.0),
        ("inner", 3.0),
        ("inner", 5.0),
        ("inner", 8.0),
        ("inner", 12.0),
    ],
)
def test_integer_fault_orders_are_no_blind_spot(fault: str, order: float) -> None:
    """A fault whose order is an exact integer (its lines on shaft harmonics) is detected as
    any other, at the given rate and 3 % off: shaft harmonics are discounted only where the
    SES shows a shaft comb beside the line, not in a fixed zone, and only against harmonics
    the race's own comb leaves free (an inner race of order 2 or 3 has a line, carrier or
    sideband, on every shaft harmonic: its shaft comb is its own)."""
    orders = race_orders(fault, order)
    found = [
        diagnose(railway_window(fault, seed=300 + s, order=order), FS, SHAFT_HZ * e, orders)
        for s in range(5)
        for e in (1.0, 1.03)
    ]
    assert sum(right_alarm(d, fault) for d in found) >= 9


def race_orders(fault: str, order: float) -> FaultOrders:
    """A bearing whose ``fault`` race has ``order`` (the other race at 1.222 x / 0.818 x of it,
    as the railway bearing's 12.1 / 9.9)."""
    if fault == "outer":
        return FaultOrders(order, 1.222 * order, 0.45, 2.0)
    return FaultOrders(0.818 * order, order, 0.45, 2.0)


FAULT_ORDERS = (2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 9.9, 10.0, 11.0, 12.0, 12.1, 13.0)
MET_UP_TO = {"outer": 11.0, "inner": 13.0}  # the 95 % target holds up to these orders


@pytest.mark.slow
@pytest.mark.parametrize("fault", ["outer", "inner"])
def test_fault_orders_from_2_to_15(fault: str) -> None:
    """Fault orders 2-15, exact integers included, at -10 dB and the given rate (3 windows
    per order): up to the order the 95 % target is met (docs/detection.md: outer race to 11,
    inner to 13) the right alarm in at least the binomial mean - 2 sd of a 95 % rate, each
    order in at least 2 of 3; beyond it (outer 12-15, inner 14-15: the 2nd and 3rd
    harmonics too weak for the series rule at this SNR, not met) never the wrong race."""
    hits: dict[float, int] = {}
    for order in (*FAULT_ORDERS, 14.0, 15.0):
        found = [
            diagnose(
                railway_window(fault, seed=600 + s, order=order),
                FS,
                SHAFT_HZ,
                race_orders(fault, order),
            )
            for s in range(3)
        ]
        assert all(d.fault in (fault, "none") for d in found)
        hits[order] = sum(right_alarm(d, fault) for d in found)
    met = [k for k in hits if k <= MET_UP_TO[fault]]
    n = 3 * len(met)
    assert sum(hits[k] for k in met) >= math.floor(0.95 * n - 2 * math.sqrt(n * 0.95 * 0.05))
    assert all(hits[k] >= 2 for k in met)


def test_an_outer_race_of_order_12_is_read_in_the_resonance_band() -> None:
    """With BPFO 12 (BPFI 14.7) the highest tested line is 45 orders, 1.3 kHz at 28.8 Hz:
    the narrowest band is that times the scan range (1.08 x 1.02), so the 1.6 kHz bands of
    kurtogram level 3 compete, and the one on the 4 kHz resonance (3.2-4.8 kHz) is chosen
    in most windows (before, 1.25 x that line excluded them: 1 alarm in these 8 windows)."""
    found = [
        diagnose(
            railway_window("outer", seed=600 + s, order=12.0),
            FS,
            SHAFT_HZ,
            race_orders("outer", 12.0),
        )
        for s in range(8)
    ]
    assert sum(d.band_hz[0] == 3200.0 and d.band_hz[1] < 4900.0 for d in found) >= 5
    assert sum(right_alarm(d, "outer") for d in found) >= 5


@pytest.mark.slow
def test_one_amplitude_modulated_line_is_no_race_fault() -> None:
    """Noise amplitude-modulated by 10 % at one defect harmonic (2 x BPFO, 1 x BPFO or
    2 x BPFI) puts one strong SES line there and nothing at the other harmonics or
    sidebands: a race fault needs a series, so over 60 windows of each (the shaft rate
    given up to 5 % off) the alarms stay within the binomial bound (mean + 3 sd) of the
    configured probability, at the default 1e-3 and at 0.05."""
    t = np.arange(int(FS)) / FS
    loose = DetectionConfig(false_alarm_probability=0.05, warning_probability=0.1)
    alarms = {"default": 0, "loose": 0}
    n = 0
    for factor, name in ((2, "bpfo"), (1, "bpfo"), (2, "bpfi")):
        f = factor * getattr(ORDERS, name) * SHAFT_HZ
        for s in range(60):
            rng = np.random.default_rng(40_000 + s)
            am = 1 + 0.1 * np.cos(2 * np.pi * f * t + rng.uniform(0, 6))
            x = rng.standard_normal(t.size) * am
            shaft = SHAFT_HZ * (1 + rng.uniform(-0.05, 0.05))
            alarms["default"] += diagnose(x, FS, shaft, ORDERS).status == "alarm"
            alarms["loose"] += diagnose(x, FS, shaft, ORDERS, loose).status == "alarm"
            n += 1
    for key, alpha in (("default", 1e-3), ("loose", 0.05)):
        assert alarms[key] <= n * alpha + 3 * math.sqrt(n * alpha * (1 - alpha))


def test_the_shaft_rate_from_the_shaft_lines_of_the_envelope() -> None:
    """Noise modulated at the true shaft rate and its harmonics (a shaft-synchronous
    modulation, as unbalance or a wheel flat makes): given a rate 5 % off, the window
    reports the true one within its uncertainty, from its shaft lines, and no race fault."""
    t = np.arange(int(FS)) / FS
    rng = np.random.default_rng(5)
    modulation = 1 + sum(0.15 / k * np.cos(2 * np.pi * k * SHAFT_HZ * t + k) for k in range(1, 9))
    x = rng.standard_normal(t.size) * modulation
    d = diagnose(x, FS, SHAFT_HZ * 1.05, ORDERS)
    assert d.shaft_source == "shaft lines"
    assert abs(d.shaft_hz_estimate - SHAFT_HZ) <= d.shaft_hz_uncertainty
    assert d.shaft_hz_uncertainty < 0.01 * SHAFT_HZ
    assert d.status == "ok"
    nominal = diagnose(np.random.default_rng(6).standard_normal(t.size), FS, SHAFT_HZ, ORDERS)
    assert nominal.shaft_source == "nominal"
    assert nominal.shaft_hz_uncertainty == pytest.approx(0.08 * SHAFT_HZ)


@pytest.mark.parametrize("fault", ["outer", "inner"])
def test_random_impacts_do_not_bury_the_fault(fault: str) -> None:
    """2-5 random ringing impacts per second, 10-30 x the noise RMS, on a -10 dB fault: they
    are gated out before the spectrum (and the squared envelope clipped), so at least 90 %
    of the windows still raise the right alarm (20 windows, the binomial mean - 2 sd of a
    90 % rate: 16); without gating at most 2 of 5 do (the impacts bury the fault in most
    bands; one free of them is among the 20 bands tried in some windows)."""
    found = [
        diagnose(railway_window(fault, seed=900 + s, impacts_per_s=(2, 5)), FS, SHAFT_HZ, ORDERS)
        for s in range(20)
    ]
    assert sum(right_alarm(d, fault) for d in found) >= 16
    assert all(d.fault in (fault, "none") for d in found)
    assert sum(2 <= d.gated_impacts <= 5 for d in found) >= 18  # two may merge into one
    off = DetectionConfig(gate_impacts=False, impulse_gate=None)
    ungated = [
        diagnose(
            railway_window(fault, seed=900 + s, impacts_per_s=(2, 5)), FS, SHAFT_HZ, ORDERS, off
        )
        for s in range(5)
    ]
    assert sum(right_alarm(d, fault) for d in ungated) <= 2


def test_impacts_on_a_healthy_bearing_raise_no_alarm() -> None:
    found = [
        diagnose(railway_window("none", seed=950 + s, impacts_per_s=(2, 5)), FS, SHAFT_HZ, ORDERS)
        for s in range(20)
    ]
    assert not any(d.status == "alarm" for d in found)
    assert all(d.status != "unknown" for d in found)


def shaft_of(speed_kmh: float) -> float:
    return speed_kmh / 3.6 / (2 * np.pi * 0.46)


def test_an_impact_that_resampling_leaves_below_the_gate_is_no_crash() -> None:
    """Order tracking moves the samples, so the tracked window's extremes are its own: a
    lone spike that the angle resampling spreads below the 8-sigma gate once raised an
    IndexError in the gate (the original window's extremes said there was an impact)."""
    base = np.random.default_rng(0).standard_normal(int(FS))
    outcomes = []
    for position in range(20000, 20040):
        x = base.copy()
        x[position] = 8.3
        d = diagnose(x, FS, [28.8, 29.8], ORDERS)
        assert d.order_tracked
        outcomes.append(d.status)
    assert "alarm" not in outcomes


@pytest.mark.parametrize("fault", ["outer", "inner"])
def test_speed_ramps_are_detected_as_at_constant_speed(fault: str) -> None:
    """Accelerations of 0.5-1.5 m/s^2 between 60 and 200 km/h, the shaft rate given as
    start and end of the window: the window is resampled to the shaft angle and the fault
    found as in the same windows at constant speed (all of 18 each, at -10 dB)."""
    ramps, constant = [], []
    for a in (0.5, 1.0, 1.5):
        for v0 in (60.0, 120.0, 195.0):
            for s in range(2):
                f0, f1 = shaft_of(v0), shaft_of(v0 + 3.6 * a)
                seed = 500 + int(100 * a) + int(v0) + s
                x = railway_window(fault, seed=seed, shaft_hz=f0, shaft_hz_end=f1)
                ramps.append(diagnose(x, FS, [f0, f1], ORDERS))
                steady = railway_window(fault, seed=seed, shaft_hz=f0)
                constant.append(diagnose(steady, FS, f0, ORDERS))
    assert all(d.order_tracked for d in ramps) and not any(d.order_tracked for d in constant)
    tracked_hits = sum(right_alarm(d, fault) for d in ramps)
    assert tracked_hits >= sum(right_alarm(d, fault) for d in constant) - 1
    assert tracked_hits >= 17


def test_a_constant_series_is_a_constant_rate_and_bad_series_are_refused() -> None:
    x = railway_window("outer", seed=2)
    one = diagnose(x, FS, SHAFT_HZ, ORDERS).to_dict()
    series = diagnose(x, FS, [SHAFT_HZ] * 4, ORDERS).to_dict()
    assert series == one and not series["order_tracked"]
    for bad, message in (
        ([SHAFT_HZ], "at least 2"),
        ([SHAFT_HZ, -1.0], "positive"),
        (["a", "b"], "series of numbers"),
    ):
        with pytest.raises(DetectionError, match=message):
            diagnose(x, FS, bad, ORDERS)


def test_fault_and_confidence_mean_one_thing() -> None:
    """The fault names a race only at warning or alarm; confidence is 1 - the corrected
    p-value of the strongest race evidence in every status, so it is at least
    1 - false_alarm_probability at an alarm and at most 1 - warning_probability when ok."""
    config = DetectionConfig()
    found = [
        diagnose(railway_window("outer", seed=s, snr_db=-14.0), FS, SHAFT_HZ, ORDERS)
        for s in range(12)
    ]
    found += [diagnose(railway_window("none", seed=s), FS, SHAFT_HZ, ORDERS) for s in range(12)]
    assert {d.status for d in found} >= {"ok", "alarm"}
    for d in found:
        race = max(("bpfo", "bpfi"), key=lambda k: -d.indicators[k].p_value)
        assert d.confidence == pytest.approx(1 - d.indicators[race].p_value, abs=1e-12)
        if d.status in ("ok", "unknown"):
            assert d.fault == "none"
        if d.status == "ok":
            assert d.confidence <= 1 - config.warning_probability
        if d.status == "alarm":
            assert d.fault in ("outer", "inner")
            assert d.confidence >= 1 - config.false_alarm_probability


@pytest.mark.parametrize(("order", "seed"), [(13.0, 7000), (15.0, 17_000), (12.1, 7001)])
def test_explain_names_the_rule_that_rejected_a_window(order: float, seed: int) -> None:
    """``railway.explain`` (``--explain``, docs/detection.md 5c) says ``right`` for the
    right alarm, else the tests (Fisher, series) whose score does not exceed its threshold,
    and flags a whole order."""
    o = FaultOrders(order, 1.222 * order, 0.45, 2.0)
    d = diagnose(railway_window("outer", seed=seed, order=order), FS, SHAFT_HZ, o)
    ind = d.indicators["bpfo"]
    failed = [
        rule
        for rule, score, limit in (
            ("fisher", ind.score, ind.threshold),
            ("series", ind.series_score, ind.series_threshold),
        )
        if score <= limit
    ]
    verdict = "right" if right_alarm(d, "outer") else " and ".join(failed) or "other race"
    line = explain(d, "outer", order)
    assert line.split(": ")[-1].split(" [")[0] == verdict
    assert line.endswith("[whole order]") == order.is_integer()
