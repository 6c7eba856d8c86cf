"""Fault-frequency markers for plotting spectra: harmonics and sidebands, in Hz."""

from __future__ import annotations

from typing import Any

HARMONICS = (1, 2, 3)


def window_markers(fault_orders: dict[str, float], shaft_hz: float) -> list[dict[str, Any]]:
    """BPFO and BPFI harmonics 1-3, BPFI ± shaft-rate sidebands of each, FTF, BSF, shaft.

    Frequencies are order x shaft rate (Hz); a sideband of harmonic h is h·BPFI ± fr.
    """
    markers: list[dict[str, Any]] = []
    for name, key in (("BPFO", "bpfo"), ("BPFI", "bpfi")):
        for h in HARMONICS:
            markers.append(
                {"name": name, "harmonic": h, "frequency_hz": h * fault_orders[key] * shaft_hz}
            )
    for h in HARMONICS:
        centre = h * fault_orders["bpfi"] * shaft_hz
        markers.append({"name": "BPFI-fr", "harmonic": h, "frequency_hz": centre - shaft_hz})
        markers.append({"name": "BPFI+fr", "harmonic": h, "frequency_hz": centre + shaft_hz})
    markers.append({"name": "FTF", "harmonic": 1, "frequency_hz": fault_orders["ftf"] * shaft_hz})
    markers.append({"name": "BSF", "harmonic": 1, "frequency_hz": fault_orders["bsf"] * shaft_hz})
    markers.append({"name": "shaft", "harmonic": 1, "frequency_hz": shaft_hz})
    return markers


def order_markers(fault_orders: dict[str, float], shaft_hz: float) -> list[dict[str, Any]]:
    """The fundamental defect frequencies with their orders (for the waterfall)."""
    names = (("BPFO", "bpfo"), ("BPFI", "bpfi"), ("FTF", "ftf"), ("BSF", "bsf"))
    markers = [
        {"name": name, "order": fault_orders[key], "frequency_hz": fault_orders[key] * shaft_hz}
        for name, key in names
    ]
    markers.append({"name": "shaft", "order": 1.0, "frequency_hz": shaft_hz})
    return markers
