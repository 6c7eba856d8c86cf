"""On fault-free noise the alarm rate stays at or below the configured probability."""

from __future__ import annotations

import math

import numpy as np
import pytest

from backend.detection import DetectionConfig, diagnose, get_bearing, shaft_rate_hz
from tests.backend.detection.signals import coloured_noise

FS = 25_600.0
BEARING = get_bearing("axlebox-trb-130x240")
SHAFT_HZ = shaft_rate_hz(300.0, 0.46)
N_WINDOWS = 200


def upper_bound(p: float, n: int) -> int:
    """Largest count compatible with rate p in n trials: mean + 3 standard deviations."""
    return math.floor(n * p + 3 * math.sqrt(n * p * (1 - p)))


def noise(kind: str, seed: int) -> np.ndarray:
    if kind == "white":
        return np.random.default_rng(seed).standard_normal(int(FS))
    return coloured_noise(FS, 1.0, seed)


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["white", "coloured"])
@pytest.mark.parametrize(
    "config",
    [
        DetectionConfig(false_alarm_probability=0.05, warning_probability=0.1),
        DetectionConfig(false_alarm_probability=0.05, warning_probability=0.1, band_hz=(2e3, 8e3)),
    ],
    ids=["automatic-band", "fixed-band"],
)
def test_false_alarm_rate_within_its_statistical_tolerance(
    kind: str, config: DetectionConfig
) -> None:
    found = [
        diagnose(noise(kind, 10_000 + s), FS, SHAFT_HZ, BEARING, config) for s in range(N_WINDOWS)
    ]
    alarms = sum(d.status == "alarm" for d in found)
    flagged = sum(d.status != "ok" for d in found)
    assert alarms <= upper_bound(config.false_alarm_probability, N_WINDOWS)
    assert flagged <= upper_bound(config.warning_probability, N_WINDOWS)


@pytest.mark.slow
def test_default_configuration_stays_quiet_on_noise() -> None:
    config = DetectionConfig()
    found = [
        diagnose(noise("coloured", 20_000 + s), FS, SHAFT_HZ, BEARING) for s in range(N_WINDOWS)
    ]
    assert sum(d.status == "alarm" for d in found) <= upper_bound(
        config.false_alarm_probability, N_WINDOWS
    )
    assert sum(d.status != "ok" for d in found) <= upper_bound(
        config.warning_probability, N_WINDOWS
    )
