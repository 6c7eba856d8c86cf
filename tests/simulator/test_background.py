"""The high-frequency background: its level, band, speed law, continuity and seeding."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal

from simulator.background import Background
from simulator.parameters import BackgroundParameters, SensorParameters

SENSOR = SensorParameters()
FS = SENSOR.sample_rate_hz


def make(seed: int = 1, **kwargs: float) -> Background:
    return Background(
        BackgroundParameters(**kwargs), SENSOR, n_channels=3, rng=np.random.default_rng(seed)
    )


def test_level_and_band_at_the_reference_speed() -> None:
    background = make(rms_m_s2=1.0, low_hz=2000.0)
    x = background.samples_m_s2(np.full(int(8 * FS), 300.0))
    assert np.allclose(x[:, int(FS) :].std(axis=1), 1.0, rtol=0.05)
    f, p = scipy.signal.welch(x, fs=FS, nperseg=4096, axis=1)
    inside = p[:, (f > 3000) & (f < 9000)].mean(axis=1)
    below = p[:, (f > 50) & (f < 800)].mean(axis=1)
    assert np.all(below < 1e-3 * inside)


def test_speed_law_and_standstill() -> None:
    background = make(rms_m_s2=1.0, speed_exponent=1.5)
    fast = background.samples_m_s2(np.full(int(4 * FS), 300.0))[:, int(FS) :].std()
    slow = background.samples_m_s2(np.full(int(4 * FS), 150.0))[:, int(FS) :].std()
    assert slow / fast == pytest.approx(0.5**1.5, rel=0.06)
    assert not np.any(background.samples_m_s2(np.zeros(1000)))


def test_continuous_across_windows_and_seeded() -> None:
    speed = np.full(3000, 300.0)
    whole = make(seed=4).samples_m_s2(speed)
    pieces = make(seed=4)
    split = np.concatenate(
        [pieces.samples_m_s2(speed[:1000]), pieces.samples_m_s2(speed[1000:])], axis=1
    )
    assert np.allclose(whole, split, rtol=0, atol=1e-12)
    assert not np.allclose(whole, make(seed=5).samples_m_s2(speed))


def test_bad_parameters_are_refused() -> None:
    with pytest.raises(ValueError, match="below the sensor bandwidth"):
        make(low_hz=12_000.0)
    with pytest.raises(ValueError, match="rms_m_s2"):
        BackgroundParameters(rms_m_s2=-1.0)
