"""Speed of ``diagnose`` per 1 s window at 25.6 kHz, as ratios to one numpy.fft.rfft.

Targets (issue #3): fixed band <= 8x one rfft of the same length, automatic band <= 40x.
The baseline is ``numpy.fft.rfft`` of the float64 window of 25 600 samples, as the issue
defines it (the library itself uses ``scipy.fft``). Both are measured in the same run,
single-threaded, in CPU time, best of several rounds, on the synthetic outer-race window of
the test suite. Every call of the fixed-band row reuses the comb layout cached for its shaft
rate (``indicators.comb_layout``), as consecutive windows at one speed do; the row "new shaft
rate every call" gives the cost when it is rebuilt for every window. Also measured: the FFTs
alone that the fixed-band path needs (the tapered rfft, the envelope's inverse FFT and
rfft, the band-passed signal's irfft), the floor of that path; and what the squared envelope
spectra cost at the reduced rate the library uses (the band shifted to baseband,
M = W + A + 1 points) against the same computation at the full rate N, for the fixed band
and for the 11 bands the automatic path scores.
Run: ``.venv/bin/python bench/bench_detection.py``; ``--compare REF`` measures the
detector of git revision REF (its ``backend/`` exported to a temporary directory) and this
one in turn, in alternating subprocesses of this run (two rounds each), and prints both, so
old and new are measured under the same load of a shared machine. The service's image sets
glibc's malloc tunables (``GLIBC_TUNABLES`` in the Dockerfile: without them the automatic
path's temporaries are mapped and unmapped every call, page faults counted as process
time); run with the same variable exported to measure that configuration (it is passed on
to the subprocesses of ``--compare``); the first line says whether it is set, and the
last the minor page faults per call of ``diagnose`` (``getrusage``: each costs microseconds
on a virtual machine; 0 when the heap keeps the temporaries). ``--rounds K`` repeats the
alternation of ``--compare`` K times (default 2): on a shared machine the figures of one
process vary by several per cent.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import functools
import itertools
import math
import resource
import subprocess
import sys
import tempfile
import time
import timeit
from collections.abc import Callable
from pathlib import Path

import numpy as np
import scipy.fft as sfft

sys.path.insert(0, os.environ.get("AXLEWATCH_BENCH_ROOT", str(Path(__file__).parent.parent)))

from backend.detection import DetectionConfig, diagnose, get_bearing, shaft_rate_hz
from backend.detection import diagnosis as diagnosis_module
from backend.detection.envelope import squared_envelope_spectra
from tests.backend.detection.signals import defect_signal

ROOT = Path(__file__).resolve().parent.parent
FS = 25_600.0
REPEATS = 15


def best_times(funcs: dict[str, object], numbers: dict[str, int]) -> dict[str, float]:
    """Best mean CPU time of one call of each function, seconds (process CPU time, so time
    spent descheduled on a shared machine does not count). The functions take turns,
    REPEATS rounds, so a busy moment hits all of them alike."""
    best = dict.fromkeys(funcs, float("inf"))
    for _ in range(REPEATS):
        for name, func in funcs.items():
            timer = timeit.Timer(func, timer=time.process_time)  # type: ignore[arg-type]
            t = timer.timeit(number=numbers[name]) / numbers[name]
            best[name] = min(best[name], t)
    return best


FFTCall = tuple[Callable, np.ndarray, tuple, dict]


def recorded_ffts(run: Callable[[], object]) -> list[FFTCall]:
    """The scipy.fft calls ``run`` makes: (function, a copy of the input, args, kwargs), without
    ``overwrite_x`` so that replaying them leaves the copies intact."""
    calls: list[FFTCall] = []
    originals = {name: getattr(sfft, name) for name in ("rfft", "irfft", "fft", "ifft")}

    def recording(func: Callable) -> Callable:
        def wrapper(data: np.ndarray, *args: object, **kwargs: object) -> np.ndarray:
            kept = {k: v for k, v in kwargs.items() if k != "overwrite_x"}
            calls.append((func, np.array(data), args, kept))
            return func(data, *args, **kwargs)

        return wrapper

    try:
        for name, func in originals.items():
            setattr(sfft, name, recording(func))
        run()
    finally:
        for name, func in originals.items():
            setattr(sfft, name, func)
    return calls


def full_rate_ses(spectrum: np.ndarray, bands: list[tuple[int, int]], top: int) -> list:
    """The squared envelope spectra of ``squared_envelope_spectra`` computed at the full rate,
    in the same precision: the analytic band signal of N points, |z|^2, its N-point rfft."""
    n = 2 * (spectrum.size - 1)
    out = []
    for k1, k2 in bands:
        analytic = np.zeros(n, dtype=np.complex64)
        analytic[k1:k2] = spectrum[k1:k2]
        z = sfft.ifft(analytic, overwrite_x=True)
        squared = z.real * z.real + z.imag * z.imag
        squared -= squared.mean()
        ses = sfft.rfft(squared, overwrite_x=True)[: top + 1]
        out.append(ses.real * ses.real + ses.imag * ses.imag)
    return out


def recorded_envelope_call(run: Callable[[], object]) -> tuple:
    """The arguments (spectrum, bands, duration, top Hz) ``run`` passes to
    ``squared_envelope_spectra`` (``diagnose`` calls it once)."""
    calls: list[tuple] = []

    def recording(*args: object) -> object:
        calls.append(args)
        return squared_envelope_spectra(*args)  # type: ignore[arg-type]

    diagnosis_module.squared_envelope_spectra = recording  # type: ignore[assignment]
    try:
        run()
    finally:
        diagnosis_module.squared_envelope_spectra = squared_envelope_spectra
    (args,) = calls
    return args


def page_faults(run: Callable[[], object], calls: int) -> float:
    """Minor page faults per call of ``run`` (warm: after one call)."""
    run()
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(calls):
        run()
    return (resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before) / calls


def main() -> None:
    bearing = get_bearing("axlebox-trb-130x240")
    shaft = shaft_rate_hz(300.0, 0.46)
    x = defect_signal(FS, 1.0, bearing.frequencies_hz(shaft)["bpfo"], shaft, -5.0)
    fixed = DetectionConfig(band_hz=(2000.0, 8000.0))
    auto = DetectionConfig()
    for config in (fixed, auto):
        diagnose(x, FS, shaft, bearing, config)
    calls = recorded_ffts(lambda: diagnose(x, FS, shaft, bearing, fixed))

    envelope_calls = {
        name: recorded_envelope_call(functools.partial(diagnose, x, FS, shaft, bearing, config))
        for name, config in (("fixed", fixed), ("auto", auto))
    }

    def reduced_rate(name: str) -> Callable[[], object]:
        return lambda: squared_envelope_spectra(*envelope_calls[name])

    def full_rate(name: str) -> Callable[[], object]:
        spectrum, bands, duration, top_hz = envelope_calls[name][:4]
        return lambda: full_rate_ses(spectrum, bands, math.ceil(top_hz * duration))

    def fixed_band_ffts() -> None:
        for func, data, args, kwargs in calls:
            func(data, *args, **kwargs)

    # 1 000 shaft rates within 0.1 % of the nominal one: the comb layout is rebuilt every call
    new_shafts = itertools.cycle(shaft * (1 + 1e-3 * np.linspace(0, 1, 1000)))

    ramp = [shaft, 1.02 * shaft]  # the shaft rate given as start and end: order tracking
    try:
        diagnose(x, FS, ramp, bearing, auto)
        tracked: dict[str, Callable[[], object]] = {
            "auto_tracked": lambda: diagnose(x, FS, ramp, bearing, auto)
        }
    except (TypeError, ValueError):  # a detector without order tracking
        tracked = {}
    times = best_times(
        {
            **tracked,
            "fft": lambda: np.fft.rfft(x),
            "floor": fixed_band_ffts,
            "fixed": lambda: diagnose(x, FS, shaft, bearing, fixed),
            "fixed_new_shaft": lambda: diagnose(x, FS, next(new_shafts), bearing, fixed),
            "auto": lambda: diagnose(x, FS, shaft, bearing, auto),
            "ses_fixed": reduced_rate("fixed"),
            "ses_fixed_full": full_rate("fixed"),
            "ses_auto": reduced_rate("auto"),
            "ses_auto_full": full_rate("auto"),
        },
        {
            "fft": 200,
            "floor": 40,
            "fixed": 20,
            "fixed_new_shaft": 20,
            "auto": 10,
            "ses_fixed": 40,
            "ses_fixed_full": 20,
            "ses_auto": 10,
            "ses_auto_full": 4,
            "auto_tracked": 10,
        },
    )
    t_fft, t_fixed, t_auto = times["fft"], times["fixed"], times["auto"]
    print(f"GLIBC_TUNABLES: {os.environ.get('GLIBC_TUNABLES', 'unset')}")
    print(f"window: {x.size} samples (1 s at {FS:g} Hz), numpy {np.__version__}")
    print(f"one numpy.fft.rfft:      {t_fft * 1e6:8.1f} us")
    print(f"diagnose, fixed band: {t_fixed * 1e3:6.2f} ms = {t_fixed / t_fft:5.1f} x (target 8)")
    t_new = times["fixed_new_shaft"]
    print(f"  new shaft rate every call: {t_new * 1e3:6.2f} ms = {t_new / t_fft:5.1f} x")
    t_floor = times["floor"]
    print(f"its FFTs alone:       {t_floor * 1e3:6.2f} ms = {t_floor / t_fft:5.1f} x")
    print(f"diagnose, automatic:  {t_auto * 1e3:6.2f} ms = {t_auto / t_fft:5.1f} x (target 40)")
    if "auto_tracked" in times:
        t_track = times["auto_tracked"]
        print(f"  order tracked (a ramp): {t_track * 1e3:6.2f} ms = {t_track / t_fft:5.1f} x")
    for name, (_, bands, *_) in envelope_calls.items():
        reduced, full = times[f"ses_{name}"] / t_fft, times[f"ses_{name}_full"] / t_fft
        label = f"SES of the {name} path's {len(bands)} band(s):"
        print(f"{label:34} reduced rate {reduced:5.2f} x, full rate {full:5.2f} x")
    fixed_faults, auto_faults = (
        page_faults(functools.partial(diagnose, x, FS, shaft, bearing, config), 10)
        for config in (fixed, auto)
    )
    print(f"minor page faults per call: fixed {fixed_faults:.0f}, automatic {auto_faults:.0f}")


def compare(revision: str, rounds: int) -> None:
    """This bench for git ``revision``'s detector and for this one, alternating, ``rounds``
    times."""
    with tempfile.TemporaryDirectory() as tmp:
        archive = subprocess.run(
            ["git", "-C", str(ROOT), "archive", revision, "backend", "tests"],
            check=True,
            capture_output=True,
        ).stdout
        subprocess.run(["tar", "-x", "-C", tmp], input=archive, check=True)
        for round_ in range(1, rounds + 1):
            for label, root in ((f"{revision} (old)", tmp), ("this tree (new)", str(ROOT))):
                env = dict(os.environ, AXLEWATCH_BENCH_ROOT=root)
                out = subprocess.run(
                    [sys.executable, __file__], env=env, check=True, capture_output=True, text=True
                ).stdout
                print(f"--- round {round_}, {label}\n{out}", flush=True)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--compare", metavar="REF", help="also measure git revision REF")
    parser.add_argument("--rounds", type=int, default=2, help="alternations of --compare")
    args = parser.parse_args()
    if args.compare:
        compare(args.compare, args.rounds)
    else:
        main()
