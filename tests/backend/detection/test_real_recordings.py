"""Every real recording of the shared developer set is classified correctly by default.

The manifest's ``evaluation`` block gives, per file, the variable, sample rate, shaft rate,
fault orders and the truth (none, inner, outer, ball). A ball fault must be reported as
neither race. The whole record is one window; it is also cut into 1 s windows, none of which
may name the wrong race or raise an alarm on a healthy or ball-fault bearing. Run with
``-s`` to see the table of indicators and margins (margin = score / threshold).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from backend.detection import Diagnosis, FaultOrders, diagnose
from backend.detection.recordings import load_recording

EXPECTED = {"none": "none", "inner": "inner", "outer": "outer", "ball": "none"}


def evaluate(shared_data: Path, entry: dict[str, Any]) -> tuple[Diagnosis, list[Diagnosis]]:
    e = entry["evaluation"]
    recording = load_recording(shared_data / "bearings" / entry["filename"], e["variable"])
    orders = FaultOrders(e["bpfo_order"], e["bpfi_order"], e["ftf_order"], e["bsf_order"])
    fs = float(e["sampling_rate_hz"])
    x = recording.signal
    whole = diagnose(x, fs, e["shaft_hz"], orders)
    n = int(fs)
    windows = [
        diagnose(x[i : i + n], fs, e["shaft_hz"], orders) for i in range(0, x.size - n + 1, n)
    ]
    return whole, windows


def row(entry: dict[str, Any], d: Diagnosis, windows: list[Diagnosis]) -> str:
    truth = entry["evaluation"]["truth"]
    right = sum(w.fault == EXPECTED[truth] for w in windows)
    o, i = d.indicators["bpfo"], d.indicators["bpfi"]
    return (
        f"| {entry['filename']} | {truth} | {d.fault} | {d.status}"
        f" | {o.score:.1f} / {o.threshold:.1f} | {o.margin:.2f}"
        f" | {i.score:.1f} / {i.threshold:.1f} | {i.margin:.2f}"
        f" | {d.band_hz[0]:.0f}-{d.band_hz[1]:.0f} ({d.band_source}) | {right}/{len(windows)} |"
    )


def test_every_shared_recording_is_classified_correctly(
    shared_data: Path, bearing_manifest: dict[str, Any]
) -> None:
    entries = bearing_manifest["files"]
    assert len(entries) == 14
    lines = [
        "| file | truth | fault | status | BPFO score / thr | margin | BPFI score / thr | margin"
        " | band Hz | 1 s windows right |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    wrong = []
    for entry in entries:
        truth = entry["evaluation"]["truth"]
        whole, windows = evaluate(shared_data, entry)
        lines.append(row(entry, whole, windows))
        expected = EXPECTED[truth]
        if whole.fault != expected or (expected != "none") != (whole.status == "alarm"):
            wrong.append(f"{entry['filename']}: {truth} -> {whole.status} {whole.fault}")
        for k, w in enumerate(windows):
            if w.fault not in (expected, "none") or (expected == "none" and w.status == "alarm"):
                wrong.append(f"{entry['filename']} window {k}: {truth} -> {w.status} {w.fault}")
    print("\n" + "\n".join(lines))
    assert not wrong, "\n".join(wrong)


@pytest.mark.parametrize("name", ["IR007", "OR021", "mfpt/Outer", "IR5"])
def test_fault_margin_is_large_on_clear_faults(
    name: str, shared_data: Path, bearing_manifest: dict[str, Any]
) -> None:
    entry = next(e for e in bearing_manifest["files"] if name in e["filename"])
    whole, _ = evaluate(shared_data, entry)
    indicator = whole.indicators["bpfi" if entry["evaluation"]["truth"] == "inner" else "bpfo"]
    assert indicator.margin > 3.0
    assert np.isclose(indicator.fundamental_hz, indicator.frequency_hz, rtol=0.02)
