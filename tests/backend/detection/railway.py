"""Synthetic railway axlebox windows for the service-condition tests and figures.

The localized-defect model of ``signals.defect_signal`` (decaying resonance bursts, spacing
jitter) with the railway bearing's orders as the issue states them (BPFO 9.9, BPFI 12.1
shaft orders), plus what a railway axlebox meets in service: random ringing impacts (rail
joints, welds), a wheel flat (one impact per wheel revolution) and a polygonal wheel (lines
at integer wheel orders). Run as a module for the figures of docs/detection.md:
``.venv/bin/python -m tests.backend.detection.railway [--fresh] [--explain] [key=value ...]``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.signal import fftconvolve

from backend.detection import FaultOrders

FS = 25_600.0
SHAFT_HZ = 300.0 / 3.6 / (2 * np.pi * 0.46)  # 300 km/h on 0.46 m wheels: 28.8 Hz
ORDERS = FaultOrders(bpfo=9.9, bpfi=12.1, ftf=0.44, bsf=4.1)


def ring(fs: float, resonance_hz: float, damping: float) -> np.ndarray:
    """Impulse response of a resonance: exp(-zeta w t) sin(w_d t), 8 time constants long."""
    wn = 2 * np.pi * resonance_hz
    k = np.arange(int(fs * 8 / (damping * wn)))
    return np.exp(-damping * wn * k / fs) * np.sin(wn * np.sqrt(1 - damping**2) * k / fs)


def bursts(
    rng: np.random.Generator,
    fs: float,
    n: int,
    order: float,
    jitter: float,
    shaft_hz: float,
    inner: bool,
    resonance_hz: float = 4000.0,
    damping: float = 0.05,
    shaft_hz_end: float | None = None,
) -> np.ndarray:
    """Decaying resonance bursts ``order`` times per shaft revolution with ``jitter``
    (relative std of the spacing), amplitude-modulated by the shaft angle (load zone) for an
    inner race; the shaft rate ramps linearly from ``shaft_hz`` to ``shaft_hz_end``."""
    duration = n / fs
    end = shaft_hz if shaft_hz_end is None else shaft_hz_end
    revolutions = 0.5 * (shaft_hz + end) * duration
    spacing = (1 + jitter * rng.standard_normal(int(revolutions * order) + 3)) / order
    angles = np.cumsum(spacing) - spacing[0] * rng.uniform()  # revolutions
    angles = angles[(angles >= 0) & (angles < revolutions)]
    # theta(t) = f0 t + (f1 - f0) t^2 / (2 T), inverted
    slope = (end - shaft_hz) / duration
    if abs(slope) > 1e-12:
        times = (np.sqrt(shaft_hz**2 + 2 * slope * angles) - shaft_hz) / slope
    else:
        times = angles / shaft_hz
    impulses = np.zeros(n)
    amplitude = 1 + 0.8 * np.cos(2 * np.pi * angles) if inner else np.ones(times.size)
    np.add.at(impulses, (times * fs).astype(int), amplitude)
    return fftconvolve(impulses, ring(fs, resonance_hz, damping))[:n]


def railway_window(
    fault: str,
    snr_db: float = -10.0,
    seed: int = 0,
    shaft_hz: float = SHAFT_HZ,
    order: float | None = None,
    jitter: float | None = None,
    impacts_per_s: tuple[float, float] | None = None,
    impact_level: tuple[float, float] = (10.0, 30.0),
    fs: float = FS,
    duration_s: float = 1.0,
    shaft_hz_end: float | None = None,
    flat_level: float | None = None,
    polygon: tuple[int, float] | None = None,
) -> np.ndarray:
    """One window: a ``fault`` ("outer", "inner" or "none") of ``order`` shaft orders (the
    railway BPFO/BPFI by default) at ``snr_db`` = 10 log10(P_bursts / P_noise), spacing
    jitter 1-2 % (drawn per window unless given), white noise of unit RMS; optionally
    random ringing impacts, their count per second uniform in ``impacts_per_s``, their peak
    ``impact_level`` times the noise RMS (uniform), ringing random resonances 1.5-10 kHz.
    ``shaft_hz_end``: the shaft rate ramps linearly from ``shaft_hz`` to it over the window.
    ``flat_level``: a wheel flat, one impact per revolution ringing a 1.8 kHz resonance
    (damping 0.04), its peak that many times the noise RMS; ``polygon`` = (n, a): a polygonal
    wheel, lines at order n (amplitude a times the noise RMS) and 2n (a / 2)."""
    rng = np.random.default_rng(seed)
    n = round(fs * duration_s)
    x = rng.standard_normal(n)
    if fault != "none":
        default = ORDERS.bpfi if fault == "inner" else ORDERS.bpfo
        j = jitter if jitter is not None else rng.uniform(0.01, 0.02)
        k = order if order is not None else default
        b = bursts(rng, fs, n, k, j, shaft_hz, fault == "inner", shaft_hz_end=shaft_hz_end)
        x += b * np.sqrt(10 ** (snr_db / 10) / np.mean(b * b))
    if flat_level is not None:
        r = ring(fs, 1800.0, 0.04)
        impacts = np.zeros(n)
        first = rng.uniform(0, 1 / shaft_hz)
        impacts[(np.arange(first, n / fs, 1 / shaft_hz) * fs).astype(int)] = 1.0
        x += fftconvolve(impacts, r)[:n] * (flat_level / np.abs(r).max())
    if polygon is not None:
        t = np.arange(n) / fs
        order, amplitude = polygon
        x += amplitude * np.sin(2 * np.pi * order * shaft_hz * t + rng.uniform(0, 6))
        x += 0.5 * amplitude * np.sin(2 * np.pi * 2 * order * shaft_hz * t + rng.uniform(0, 6))
    if impacts_per_s is not None:
        count = round(rng.uniform(*impacts_per_s) * duration_s)
        for _ in range(count):
            r = ring(fs, rng.uniform(1500.0, 10_000.0), rng.uniform(0.02, 0.08))
            start = int(rng.integers(0, n))
            seg = r[: n - start] * (rng.uniform(*impact_level) / np.abs(r).max())
            x[start : start + seg.size] += seg * rng.choice([-1.0, 1.0])
    return x


TRUE_SHAFT_HZ = 300.0 / 3.6 / (2 * np.pi * 0.4452)  # the simulator's wheels, 0.4452 m: 29.8 Hz


def service_window(
    seed: int = 0,
    polygon_mps2: float = 0.0,
    flat_fraction: float = 0.0,
    shaft_hz: float = TRUE_SHAFT_HZ,
    fs: float = FS,
    duration_s: float = 1.0,
) -> np.ndarray:
    """The essence of the simulator's 1 s service windows at 300 km/h (m/s^2): broadband
    vibration of 10 m/s^2 RMS; normal wheel wear (5 um at order 20, 3 um at order 23: lines
    of 2.6 and 1.5 m/s^2) and a line of other origin at order 9 (4.5 m/s^2), as the
    simulator's axleboxes show them; ``polygon_mps2``: the order-20 line raised to that
    amplitude (15.5 m/s^2 for 30 um; 8 m/s^2 on the neighbouring wheelset of that bogie);
    ``flat_fraction``: a flat's impact train, one 1.8 kHz ringing impact per revolution,
    carrying that fraction of the window's energy (0.4-0.7 for a 40 mm flat, 0.15 on its
    partner boxes)."""
    rng = np.random.default_rng(seed)
    n = round(fs * duration_s)
    t = np.arange(n) / fs
    x = 10.0 * rng.standard_normal(n)
    lines = ((20, max(2.6, polygon_mps2)), (23, 1.5), (9, 4.5))
    for order, amplitude in lines:
        x += amplitude * np.sin(2 * np.pi * order * shaft_hz * t + rng.uniform(0, 2 * np.pi))
    if flat_fraction > 0:
        impacts = np.zeros(n)
        first = rng.uniform(0, 1 / shaft_hz)
        impacts[(np.arange(first, duration_s, 1 / shaft_hz) * fs).astype(int)] = 1.0
        train = fftconvolve(impacts, ring(fs, 1800.0, 0.04))[:n]
        # train energy E_t with E_t / (E_t + E_x) = flat_fraction
        scale = np.sqrt(flat_fraction / (1 - flat_fraction) * np.mean(x * x) / np.mean(train**2))
        x += scale * train
    return x


def explain(d: Any, fault: str, order: float) -> str:
    """One line saying why the diagnosis ``d`` of a window with a ``fault`` ("outer" or
    "inner") of ``order`` shaft orders is or is not the right alarm: status, the chosen band
    (and how it was chosen), the race's best comb (f'/f_d), -log10 p of every tested line
    (``S``: shared, left out), score / threshold, series score / series threshold, margin,
    and the rule that rejected it: ``wrong race``, ``unknown`` (its reason), ``fisher`` (the
    comb's score at or below its threshold), ``series`` (the comb without its strongest
    line at or below its own), both, or ``other race``. ``shaft refs``: the chosen band's
    SES shows the shaft comb (race lines on shaft harmonics are then measured against it);
    ``whole order``: the order is an integer, where the wheel-order test
    (``wheel.wheel_order_combs``) cannot act (the race comb and the comb of integer orders
    have the same rate)."""
    name = "bpfo" if fault == "outer" else "bpfi"
    ind = d.indicators[name]
    lines = " ".join(
        f"h{p.harmonic}{p.sideband:+d}:{-np.log10(max(p.p_value, 1e-300)):.1f}"
        + ("S" if p.shared else "")
        for p in ind.peaks
    )
    if d.status == "alarm" and d.fault == fault:
        verdict = "right"
    elif d.fault not in ("none", fault):
        verdict = "wrong race"
    elif d.status == "unknown":
        verdict = f"unknown ({d.unknown_reason})"
    else:
        tests = (
            ("fisher", ind.score, ind.threshold),
            ("series", ind.series_score, ind.series_threshold),
        )
        verdict = " and ".join(r for r, score, limit in tests if score <= limit) or "other race"
    flags = ["shaft refs"] if d.shaft_source == "shaft lines" else []
    flags += ["whole order"] if float(order).is_integer() else []
    return (
        f"{d.status} {d.fault}: band {d.band_hz[0]:.0f}-{d.band_hz[1]:.0f} Hz ({d.band_source}),"
        f" f'/f_d {ind.fundamental_hz / ind.frequency_hz:.4f}, {lines},"
        f" score {ind.score:.1f}/{ind.threshold:.1f}, series {ind.series_score:.1f}/"
        f"{ind.series_threshold:.1f}, margin {ind.margin:.2f}: {verdict}"
        + (f" [{', '.join(flags)}]" if flags else "")
    )


def _figures(  # pragma: no cover - docs tables
    fresh: bool = False, why: bool = False, **settings: Any
) -> None:
    """Detection rates under speed error, over fault orders, with impacts and speed ramps,
    and the alarms of one amplitude-modulated line (seeds fixed: reproducible; ``fresh``:
    the speed and order tables on a second seed set, ``--fresh`` on the command line), the
    speed and order tables under ``DetectionConfig(**settings)`` (``key=value`` on the
    command line, e.g. ``kurtogram_bands=10``), with the windows that named the wrong race;
    ``why`` (``--explain``): every window of the order table that is not the right alarm,
    with ``explain``'s reason."""
    from backend.detection import DetectionConfig, diagnose

    speed_seed, order_seed = (300_000, 17_000) if fresh else (100_000, 7000)
    config = DetectionConfig(**settings)
    wrong = 0

    def right(d: object, fault: str) -> bool:
        nonlocal wrong
        wrong += d.fault not in ("none", fault)  # type: ignore[attr-defined]
        return d.status == "alarm" and d.fault == fault  # type: ignore[attr-defined]

    errors = (-0.08, -0.05, -0.02, -0.01, 0.0, 0.01, 0.02, 0.05, 0.08)
    print("speed error:", " ".join(f"{e:+.0%}" for e in errors))
    for fault in ("outer", "inner"):
        hits = [
            sum(
                right(
                    diagnose(
                        railway_window(fault, seed=speed_seed + 1000 * k + s),
                        FS,
                        SHAFT_HZ * (1 + e),
                        ORDERS,
                        config,
                    ),
                    fault,
                )
                for s in range(20)
            )
            for k, e in enumerate(errors)
        ]
        print(fault, hits, f"{sum(hits)}/{20 * len(errors)}")
    orders = (2, 2.5, 3, 4, 5, 6, 7, 8, 9, 9.9, 10, 11, 12, 12.1, 13, 14, 15)
    print("orders:", orders)
    for fault in ("outer", "inner"):
        row = []
        for k in orders:
            o = (
                FaultOrders(k, 1.222 * k, 0.45, 2.0)
                if fault == "outer"
                else FaultOrders(0.818 * k, k, 0.45, 2.0)
            )
            hits = 0
            for s in range(10):
                d = diagnose(
                    railway_window(fault, seed=order_seed + s, order=k), FS, SHAFT_HZ, o, config
                )
                hits += right(d, fault)
                if why and not (d.status == "alarm" and d.fault == fault):
                    print(f"  {fault} order {k} seed {order_seed + s}: {explain(d, fault, k)}")
            row.append(hits)
        print(fault, row, sum(row))
    print("windows naming the wrong race:", wrong)
    if fresh:
        return
    rng = np.random.default_rng(3)
    for fault in ("outer", "inner", "none"):
        found = [
            diagnose(
                railway_window(fault, seed=900 + s, impacts_per_s=(2, 5)),
                FS,
                SHAFT_HZ * (1 + rng.uniform(-0.08, 0.08)),
                ORDERS,
            )
            for s in range(40)
        ]
        off = DetectionConfig(gate_impacts=False, impulse_gate=None)
        ungated = [
            diagnose(
                railway_window(fault, seed=900 + s, impacts_per_s=(2, 5)), FS, SHAFT_HZ, ORDERS, off
            )
            for s in range(20)
        ]
        print(
            "impacts",
            fault,
            sum(right(d, fault) for d in found),
            "/40 (speed +-8 %),",
            "alarms",
            sum(d.status == "alarm" for d in found),
            "; ungated",
            sum(right(d, fault) for d in ungated),
            "/20",
        )
    for fault in ("outer", "inner"):
        for a in (0.5, 1.0, 1.5):
            tracked = constant = n = 0
            for v0 in (60.0, 100.0, 150.0, 195.0):
                for s in range(5):
                    f0 = v0 / 3.6 / (2 * np.pi * 0.46)
                    f1 = (v0 + 3.6 * a) / 3.6 / (2 * np.pi * 0.46)
                    x = railway_window(
                        fault, seed=int(1000 * a) + int(v0) * 10 + s, shaft_hz=f0, shaft_hz_end=f1
                    )
                    tracked += right(diagnose(x, FS, [f0, f1], ORDERS), fault)
                    steady = railway_window(
                        fault, seed=int(1000 * a) + int(v0) * 10 + s, shaft_hz=f0
                    )
                    constant += right(diagnose(steady, FS, f0, ORDERS), fault)
                    n += 1
            print(f"ramp {fault} {a} m/s2: tracked {tracked}/{n}, constant speed {constant}/{n}")
    t = np.arange(int(FS)) / FS
    for config in (
        DetectionConfig(),
        DetectionConfig(false_alarm_probability=0.05, warning_probability=0.1),
    ):
        for factor, name in ((2, "bpfo"), (1, "bpfo"), (2, "bpfi")):
            f = factor * getattr(ORDERS, name) * SHAFT_HZ
            alarms = 0
            for s in range(100):
                g = np.random.default_rng(30_000 + s)
                x = g.standard_normal(t.size) * (
                    1 + 0.1 * np.cos(2 * np.pi * f * t + g.uniform(0, 6))
                )
                d = diagnose(x, FS, SHAFT_HZ * (1 + g.uniform(-0.05, 0.05)), ORDERS, config)
                alarms += d.status == "alarm"
            print(f"AM line {factor}x{name} alpha {config.false_alarm_probability}: {alarms}/100")


if __name__ == "__main__":  # pragma: no cover
    import ast
    import sys

    pairs = [a.split("=", 1) for a in sys.argv[1:] if "=" in a]
    _figures(
        fresh="--fresh" in sys.argv[1:],
        why="--explain" in sys.argv[1:],
        **{k: ast.literal_eval(v) for k, v in pairs},
    )
