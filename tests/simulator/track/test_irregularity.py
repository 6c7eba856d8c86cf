"""Irregularity: spectra as published, synthesis matches them, seeded and continuous."""

from __future__ import annotations

import functools
import itertools
import math
from pathlib import Path

import numpy as np
import pytest
import scipy.signal

from simulator.parameters import IrregularityParameters
from simulator.track.irregularity import (
    CHANNELS,
    CHINESE_BALLASTLESS,
    MeasuredIrregularity,
    SpectralIrregularity,
    chinese_ballastless_psd_m2_per_rad_m,
    fra_psd_m2_per_rad_m,
    make_irregularity,
    spectrum_psd_m2_per_rad_m,
    wavelength_band_m,
)


@functools.cache
def welch_errors_db(params: IrregularityParameters, seed: int) -> list[np.ndarray]:
    """Per channel, the dB difference Welch − formula over the synthesised band, smoothed
    over 8 bins (Welch's own scatter is ±~0.8 dB per bin)."""
    field = SpectralIrregularity.from_parameters(params, seed)
    dx = 0.25
    n = 2**15  # 8.2 km
    profiles = field.channels_m(0.0, dx, n)
    shortest, longest = wavelength_band_m(params)
    errors = []
    for channel, profile in enumerate(profiles):
        f, p = scipy.signal.welch(profile, fs=1 / dx, nperseg=2**10, window="hann")
        omega = 2 * math.pi * f
        psd = p / (2 * math.pi)  # per cycle/m → per rad/m
        band = (omega > 4 * math.pi / longest) & (omega < 0.9 * 2 * math.pi / shortest)
        formula = spectrum_psd_m2_per_rad_m(params, CHANNELS[channel], omega[band])
        error = 10 * np.log10(psd[band] / formula)
        errors.append(np.convolve(error, np.ones(8) / 8, mode="valid"))
    return errors


@pytest.mark.parametrize("fra_class", [1, 6])
@pytest.mark.parametrize("channel", [0, 1, 2, 3])
def test_fra_synthesis_matches_the_formula_within_1_5_db(fra_class: int, channel: int) -> None:
    params = IrregularityParameters(kind="fra", fra_class=fra_class, harmonics=2000)
    error = welch_errors_db(params, 7)[channel]
    assert np.max(np.abs(error)) < 1.5, f"worst band error {np.max(np.abs(error)):.2f} dB"


@pytest.mark.parametrize("channel", [0, 1, 2, 3])
def test_chinese_synthesis_matches_its_formula(channel: int) -> None:
    params = IrregularityParameters(kind="chinese-ballastless", harmonics=2000)
    error = welch_errors_db(params, 3)[channel]
    assert np.max(np.abs(error)) < 1.5, f"worst band error {np.max(np.abs(error)):.2f} dB"


def test_chinese_spectrum_is_continuous_at_its_break_points() -> None:
    for channel, (breaks, _) in CHINESE_BALLASTLESS.items():
        for f in breaks:
            omega = 2 * math.pi * np.array([f * (1 - 1e-9), f * (1 + 1e-9)])
            below, above = chinese_ballastless_psd_m2_per_rad_m(omega, channel)
            assert above == pytest.approx(below, rel=0.02), (channel, f)


def test_fra_vertical_levels_order_with_the_class() -> None:
    omega = np.array([0.5])
    levels = [fra_psd_m2_per_rad_m(omega, "vertical", c)[0] for c in range(1, 7)]
    assert all(a > b for a, b in itertools.pairwise(levels))
    with pytest.raises(ValueError, match="1–6"):
        fra_psd_m2_per_rad_m(omega, "vertical", 7)


def test_profile_is_a_function_of_absolute_position() -> None:
    """Two windows that overlap give the same values: the run is seamless however long."""
    field = make_irregularity(IrregularityParameters(kind="fra", fra_class=6), seed=11)
    a = field.rails_m(1000.0, 0.02, 5001)  # 1000 … 1100 m
    b = field.rails_m(1050.0, 0.02, 2501)  # 1050 … 1100 m
    np.testing.assert_allclose(a[:, 2500:], b, atol=1e-9)
    far = field.rails_m(5.0e6, 0.02, 100)
    assert np.all(np.isfinite(far)) and np.std(far) > 0


def test_seed_selects_the_realisation() -> None:
    params = IrregularityParameters(kind="fra", fra_class=6)
    one = make_irregularity(params, seed=1).rails_m(0.0, 0.1, 100)
    again = make_irregularity(params, seed=1).rails_m(0.0, 0.1, 100)
    other = make_irregularity(params, seed=2).rails_m(0.0, 0.1, 100)
    np.testing.assert_array_equal(one, again)
    assert not np.allclose(one, other)


def test_rails_combine_profile_and_cross_level() -> None:
    field = make_irregularity(IrregularityParameters(kind="fra", fra_class=5), seed=4)
    channels = field.channels_m(0.0, 0.05, 400)
    rails = field.rails_m(0.0, 0.05, 400)
    np.testing.assert_allclose(rails[0] - rails[1], channels[2], atol=1e-12)
    np.testing.assert_allclose(0.5 * (rails[2] + rails[3]), channels[1], atol=1e-12)


def test_measured_profile_from_csv(tmp_path: Path) -> None:
    path = tmp_path / "profile.csv"
    x = np.arange(0.0, 20.0, 0.5)
    rows = ["distance_m,left_vertical_mm,right_vertical_mm,left_lateral_mm,right_lateral_mm"]
    rows += [f"{d},{np.sin(d)},{-np.sin(d)},{0.1 * d},{0.0}" for d in x]
    path.write_text("\n".join(rows) + "\n")
    field = MeasuredIrregularity.from_csv(path)
    got = field.rails_m(2.0, 0.5, 4)
    np.testing.assert_allclose(got[0], np.sin(x[4:8]) * 1e-3, atol=1e-12)
    # beyond its length the profile repeats
    np.testing.assert_allclose(field.rails_m(2.0 + 19.5, 0.5, 1), field.rails_m(2.0, 0.5, 1))


def test_bad_csv_is_rejected_clearly(tmp_path: Path) -> None:
    path = tmp_path / "bad.csv"
    path.write_text("x,y\n1,2\n")
    with pytest.raises(ValueError, match="distance_m"):
        MeasuredIrregularity.from_csv(path)
    with pytest.raises(ValueError, match="not found"):
        MeasuredIrregularity.from_csv(tmp_path / "missing.csv")
