"""Per-bearing baseline: running mean and variance (Welford) of the first healthy windows."""

from __future__ import annotations

import math
from typing import Any

INDICATOR_NAMES = ("bpfo", "bpfi", "ftf", "bsf")


def update_statistics(
    statistics: dict[str, Any], n_before: int, features: dict[str, float], scores: dict[str, float]
) -> dict[str, Any]:
    """Add one window to ``statistics`` (``{"features"|"indicators": {name: [mean, m2]}}``).

    Welford's update with n = n_before + 1: mean += (x - mean) / n, m2 += (x - mean_old)(x -
    mean_new). Returns a new dict (the stored JSON is replaced, not mutated).
    """
    n = n_before + 1
    out: dict[str, Any] = {}
    for group, values in (("features", features), ("indicators", scores)):
        previous = statistics.get(group, {})
        updated = {}
        for name, value in values.items():
            if not math.isfinite(value):
                continue
            mean, m2 = previous.get(name, (0.0, 0.0)) if n_before else (0.0, 0.0)
            delta = value - mean
            mean += delta / n
            updated[name] = [mean, m2 + delta * (value - mean)]
        out[group] = updated
    return out


def summarise(statistics: dict[str, Any], n: int) -> dict[str, dict[str, dict[str, float]]]:
    """Mean and sample standard deviation of each value: ``{group: {name: {mean, std}}}``."""
    return {
        group: {
            name: {"mean": mean, "std": math.sqrt(m2 / (n - 1)) if n > 1 else 0.0}
            for name, (mean, m2) in statistics.get(group, {}).items()
        }
        for group in ("features", "indicators")
    }


def relative_to_baseline(
    summary: dict[str, dict[str, dict[str, float]]],
    features: dict[str, float],
    scores: dict[str, float],
) -> dict[str, float]:
    """Each feature and indicator score divided by its baseline mean (skipping zero means)."""
    out = {}
    for group, values in (("features", features), ("indicators", scores)):
        for name, value in values.items():
            mean = summary.get(group, {}).get(name, {}).get("mean")
            if mean:
                out[name] = value / mean
    return out
