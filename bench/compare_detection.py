"""Whether a change of ``backend/detection`` keeps its decisions: the diagnoses of git revision
REF and of this tree on the same windows, compared field by field.

The windows (made once, by this tree's test helpers, and given to both detectors): the first
six 1 s windows of each shared real recording (``../shared/data/bearings``, where present);
synthetic railway windows of ``tests/backend/detection/railway.py`` (outer, inner and no
fault at -10 and -14 dB with the true shaft rate 5 % below, at or 5 % above the one given;
random impacts; wheel flats; polygons; service windows with polygon lines and flat trains;
flats, a race beside a flat or a polygon, the rate given 3 % off, for the wheel-order
test and the polygon's rate scan);
order-tracked ramps (+4 %, -5 %) and the window of ``bench_detection.py``. Each is
diagnosed with the automatic band and with a fixed band (0.1-0.4 fs). Both detectors run in
subprocesses (REF's ``backend/`` exported to a temporary directory) and return
``Diagnosis.to_dict()``. Printed: the diagnoses whose status, fault, wheel fault, band or
any other text, integer or flag differ (there should be none), and the largest relative
difference of the numbers, by field (the path in ``to_dict`` with list indices dropped).

Run: ``.venv/bin/python bench/compare_detection.py REF``.
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
Case = tuple[str, np.ndarray, float, Any, Any, tuple[float, float] | None]


def cases() -> list[Case]:
    """(name, window, fs, shaft rate or ramp, bearing, fixed band) of every comparison."""
    sys.path.insert(0, str(ROOT))
    from backend.detection import FaultOrders, get_bearing, shaft_rate_hz
    from backend.detection.recordings import load_recording
    from tests.backend.detection.railway import FS, ORDERS, SHAFT_HZ, railway_window, service_window
    from tests.backend.detection.signals import defect_signal

    windows: list[tuple[str, np.ndarray, float, Any, Any]] = []
    data = Path(os.environ.get("AXLEWATCH_SHARED_DATA", ROOT.parent / "shared" / "data"))
    manifest = data / "bearings" / "MANIFEST.json"
    if manifest.is_file():
        for entry in json.loads(manifest.read_text())["files"]:
            e = entry["evaluation"]
            signal = load_recording(data / "bearings" / entry["filename"], e["variable"]).signal
            fs = float(e["sampling_rate_hz"])
            orders = FaultOrders(e["bpfo_order"], e["bpfi_order"], e["ftf_order"], e["bsf_order"])
            n = round(fs)
            for k in range(min(6, signal.size // n)):
                name = f"{entry['filename']}@{k}s"
                windows.append((name, signal[k * n : (k + 1) * n], fs, e["shaft_hz"], orders))
    seed = 0
    for fault in ("outer", "inner", "none"):
        for snr in (-10.0, -14.0):
            for error in (0.95, 1.0, 1.05):
                seed += 1
                x = railway_window(fault, snr, seed=seed, shaft_hz=SHAFT_HZ * error)
                windows.append((f"{fault} {snr:g} dB x{error:g}", x, FS, SHAFT_HZ, ORDERS))
    for s in range(4):
        x = railway_window("outer", -10.0, seed=100 + s, impacts_per_s=(2.0, 6.0))
        windows.append((f"outer with impacts {s}", x, FS, SHAFT_HZ, ORDERS))
        x = railway_window("none", seed=110 + s, impacts_per_s=(2.0, 6.0))
        windows.append((f"impacts only {s}", x, FS, SHAFT_HZ, ORDERS))
        x = railway_window("none", seed=120 + s, flat_level=3.0 + 2 * s)
        windows.append((f"wheel flat {s}", x, FS, SHAFT_HZ, ORDERS))
        x = railway_window("none", seed=130 + s, polygon=(20, 0.3 + 0.3 * s))
        windows.append((f"polygon {s}", x, FS, SHAFT_HZ, ORDERS))
        x = service_window(seed=140 + s, polygon_mps2=15.5 if s % 2 else 0.0)
        windows.append((f"service polygon {s}", x, FS, SHAFT_HZ, ORDERS))
        x = service_window(seed=150 + s, flat_fraction=(0.15, 0.4, 0.55, 0.7)[s])
        windows.append((f"service flat {s}", x, FS, SHAFT_HZ, ORDERS))
    # the wheel-order test and the polygon's rate scan, the rate given 3 % off: flats whose
    # BPFI comb integer orders explain (seeds of tests/backend/detection/test_wheel_faults.py),
    # a race beside a flat on its own wheel, an outer race beside an order-12 polygon line
    for s in (805, 809):
        for error in (1.03, 0.97):
            x = railway_window("none", seed=s, flat_level=10.0)
            windows.append((f"flat, rate x{error:g} {s}", x, FS, SHAFT_HZ * error, ORDERS))
    for fault, s in (("outer", 907), ("inner", 903)):
        x = railway_window(fault, seed=s, flat_level=10.0)
        windows.append((f"{fault} beside a flat {s}", x, FS, SHAFT_HZ * 1.03, ORDERS))
    for s in (500, 501):
        x = railway_window("outer", seed=s, polygon=(12, 15.0), duration_s=0.5)
        windows.append((f"outer beside a polygon {s}", x, FS, SHAFT_HZ * 1.03, ORDERS))
    for s, ramp in enumerate((1.04, 0.95, 1.04)):
        end = SHAFT_HZ * ramp
        x = railway_window(("outer", "inner", "none")[s], -8.0, seed=160 + s, shaft_hz_end=end)
        windows.append((f"ramp x{ramp:g} {s}", x, FS, [SHAFT_HZ, end], ORDERS))
    bearing = get_bearing("axlebox-trb-130x240")
    shaft = shaft_rate_hz(300.0, 0.46)
    x = defect_signal(25_600.0, 1.0, bearing.frequencies_hz(shaft)["bpfo"], shaft, -5.0)
    windows.append(("bench window", x, 25_600.0, shaft, bearing))
    out: list[Case] = []
    for i, (name, x, fs, rate, bearing_) in enumerate(windows):
        low = (0.1 + 0.3 * (i % 7) / 6) * fs
        out.append((name + " auto", x, fs, rate, bearing_, None))
        out.append((name + f" band {low:.0f}", x, fs, rate, bearing_, (low, low + 0.1 * fs)))
    return out


def diagnose_all(path: str) -> None:
    """In a subprocess: diagnose the pickled cases at ``path`` with the detector importable
    from ``AXLEWATCH_COMPARE_ROOT``, writing the ``to_dict`` of each (or its error) back."""
    sys.path.insert(0, os.environ["AXLEWATCH_COMPARE_ROOT"])
    from backend.detection import DetectionConfig, diagnose

    with open(path, "rb") as f:
        loaded: list[Case] = pickle.load(f)
    results = []
    for _, x, fs, rate, bearing, band in loaded:
        try:
            results.append(diagnose(x, fs, rate, bearing, DetectionConfig(band_hz=band)).to_dict())
        except Exception as exc:  # an error is a result to compare too
            results.append({"error": f"{type(exc).__name__}: {exc}"})
    with open(path, "wb") as f:
        pickle.dump(results, f)


def leaves(value: Any, path: str = "") -> Iterator[tuple[str, Any]]:
    """(path, value) of every scalar of a ``to_dict`` tree, list indices in the path."""
    if isinstance(value, dict):
        for k, v in value.items():
            yield from leaves(v, f"{path}.{k}" if path else k)
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from leaves(v, f"{path}[{i}]")
    else:
        yield path, value


def field_name(path: str) -> str:
    """The path without its list indices (one row per field)."""
    out, depth = [], 0
    for ch in path:
        depth += ch == "["
        if not depth:
            out.append(ch)
        depth -= ch == "]"
    return "".join(out)


def run(root: str, data: list[Case]) -> list[dict[str, Any]]:
    """The ``to_dict`` of every case diagnosed by the detector at ``root``."""
    with tempfile.NamedTemporaryFile(suffix=".pkl", delete=False) as f:
        pickle.dump(data, f)
    try:
        env = dict(os.environ, AXLEWATCH_COMPARE_ROOT=root)
        subprocess.run([sys.executable, __file__, "--worker", f.name], env=env, check=True)
        with open(f.name, "rb") as g:
            results: list[dict[str, Any]] = pickle.load(g)
    finally:
        os.unlink(f.name)
    return results


def main(revision: str) -> None:
    data = cases()
    with tempfile.TemporaryDirectory() as tmp:
        archive = subprocess.run(
            ["git", "-C", str(ROOT), "archive", revision, "backend"],
            check=True,
            capture_output=True,
        ).stdout
        subprocess.run(["tar", "-x", "-C", tmp], input=archive, check=True)
        old = run(tmp, data)
    new = run(str(ROOT), data)
    worst: dict[str, tuple[float, str]] = {}
    differing = []
    for (name, *_), a, b in zip(data, old, new, strict=True):
        old_leaves, new_leaves = dict(leaves(a)), dict(leaves(b))
        if old_leaves.keys() != new_leaves.keys():
            differing.append(f"{name}: fields {sorted(old_leaves.keys() ^ new_leaves.keys())[:4]}")
            continue
        for path, u in old_leaves.items():
            v = new_leaves[path]
            if isinstance(u, float) and isinstance(v, float):
                scale = max(abs(u), abs(v))
                rel = abs(u - v) / scale if scale > 0 else 0.0
                key = field_name(path)
                if rel > worst.get(key, (-1.0, ""))[0]:
                    worst[key] = (rel, name)
            elif u != v:
                differing.append(f"{name}: {path} {u!r} -> {v!r}")
    print(f"{len(data)} diagnoses ({revision} against this tree)")
    print(f"differing texts, integers, flags or NaNs: {len(differing)}")
    for line in differing[:40]:
        print("  " + line)
    print("largest relative difference of the numbers, by field (where above 0):")
    for key, (rel, name) in sorted(worst.items(), key=lambda kv: -kv[1][0]):
        if rel > 0:
            print(f"  {rel:9.2e}  {key}  ({name})")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("revision", nargs="?", help="git revision to compare with")
    parser.add_argument("--worker", metavar="PICKLE", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        diagnose_all(args.worker)
    else:
        main(args.revision)
