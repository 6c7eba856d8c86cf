"""Where ``diagnose`` spends its time: each stage it calls, in units of one numpy.fft.rfft.

Every function ``backend/detection/diagnosis.py`` calls by name (the stages: validation,
sensor checks, gating, whitening, kurtogram, SES, comb scan, evaluation, indicators, wheel
indicators, features, ...) and its one forward ``scipy.fft.rfft`` are wrapped in a
process-time counter (only the outermost call counts, so nested stages are not counted
twice); ``diagnose`` runs ``CALLS`` times on the window of ``bench_detection.py``, fixed
and automatic band, best of ``ROUNDS`` rounds. ``diagnose body`` is the total less the
stages: its own array operations plus the counters' overhead (a few microseconds a stage).
Run: ``.venv/bin/python bench/profile_detection.py``.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import functools
import sys
import time
import timeit
from collections.abc import Callable
from pathlib import Path
from types import FunctionType, SimpleNamespace
from typing import Any

import numpy as np
import scipy.fft as sfft

sys.path.insert(0, str(Path(__file__).parent.parent))

from backend.detection import DetectionConfig, diagnose, get_bearing, shaft_rate_hz
from backend.detection import diagnosis as diagnosis_module
from tests.backend.detection.signals import defect_signal

FS = 25_600.0
CALLS = 200
ROUNDS = 3


def timed(name: str, func: Callable[..., Any], totals: dict[str, float], depth: list[int]) -> Any:
    """``func`` adding its process time to ``totals[name]`` when not called from a stage."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        if depth[0]:
            return func(*args, **kwargs)
        depth[0] += 1
        start = time.process_time()
        try:
            return func(*args, **kwargs)
        finally:
            totals[name] = totals.get(name, 0.0) + time.process_time() - start
            depth[0] -= 1

    return wrapper


def main() -> None:
    bearing = get_bearing("axlebox-trb-130x240")
    shaft = shaft_rate_hz(300.0, 0.46)
    x = defect_signal(FS, 1.0, bearing.frequencies_hz(shaft)["bpfo"], shaft, -5.0)
    timer = timeit.Timer(lambda: np.fft.rfft(x), timer=time.process_time)
    t_fft = min(timer.repeat(7, 200)) / 200
    totals: dict[str, float] = {}
    depth = [0]
    stages = {
        name: value
        for name, value in vars(diagnosis_module).items()
        if isinstance(value, FunctionType)
        and value.__module__.startswith("backend.detection")
        and name != "diagnose"
    }
    for name, func in stages.items():
        setattr(diagnosis_module, name, timed(name, func, totals, depth))
    rfft = timed("rfft of the tapered window", sfft.rfft, totals, depth)
    vars(diagnosis_module)["sfft"] = SimpleNamespace(rfft=rfft)  # its import of scipy.fft
    print(f"one numpy.fft.rfft: {t_fft * 1e6:.1f} us; {CALLS} calls, best of {ROUNDS} rounds")
    for label, config in (
        ("fixed band", DetectionConfig(band_hz=(2000.0, 8000.0))),
        ("automatic band", DetectionConfig()),
    ):
        diagnose(x, FS, shaft, bearing, config)
        best: tuple[float, dict[str, float]] = (float("inf"), {})
        for _ in range(ROUNDS):
            totals.clear()
            start = time.process_time()
            for _ in range(CALLS):
                diagnose(x, FS, shaft, bearing, config)
            elapsed = time.process_time() - start
            if elapsed < best[0]:
                best = (elapsed, dict(totals))
        elapsed, spent = best
        units = elapsed / CALLS / t_fft
        print(f"\n{label}: {units:.2f} units ({elapsed / CALLS * 1e3:.2f} ms)")
        for name, seconds in sorted(spent.items(), key=lambda item: -item[1]):
            if seconds / CALLS / t_fft >= 0.05:
                print(f"  {name:30} {seconds / CALLS / t_fft:6.2f}")
        print(f"  {'diagnose body':30} {(elapsed - sum(spent.values())) / CALLS / t_fft:6.2f}")


if __name__ == "__main__":
    main()
