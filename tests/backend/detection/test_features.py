"""Time-domain features against their closed forms."""

from __future__ import annotations

import numpy as np
import pytest

from backend.detection.features import time_features


def test_gaussian_noise_has_kurtosis_three_and_no_skew() -> None:
    x = np.random.default_rng(1).standard_normal(200_000) * 2.0
    f = time_features(x)
    assert f["kurtosis"] == pytest.approx(3.0, abs=0.05)
    assert f["skewness"] == pytest.approx(0.0, abs=0.02)
    assert f["rms"] == pytest.approx(2.0, rel=0.01)


def test_sine_has_crest_factor_root_two_and_kurtosis_one_and_a_half() -> None:
    t = np.arange(10_000) / 10_000
    f = time_features(3.0 * np.sin(2 * np.pi * 50 * t), prefix="band_")
    assert f["band_crest_factor"] == pytest.approx(np.sqrt(2), rel=1e-3)
    assert f["band_kurtosis"] == pytest.approx(1.5, rel=1e-3)
    assert f["band_peak_to_peak"] == pytest.approx(6.0, rel=1e-3)


def test_impulses_raise_kurtosis_and_skew_positive() -> None:
    x = np.random.default_rng(2).standard_normal(10_000)
    x[::500] += 20.0
    f = time_features(x)
    assert f["kurtosis"] > 10 and f["skewness"] > 1
    assert time_features(np.full(100, 4.0))["kurtosis"] == 3.0
