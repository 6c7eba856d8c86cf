"""Rail roughness: the published band levels, synthesis that holds them, seeded and continuous."""

from __future__ import annotations

import math

import numpy as np
import pytest

from simulator.track.roughness import (
    BAND_CENTRES_M,
    BAND_HALF_WIDTH,
    CONTACT_FILTER_DB,
    ROUGHNESS_LEVELS_DB,
    RailRoughness,
    band_rms_m,
    make_roughness,
    synthesised_bands,
)


def test_tables_cover_the_same_35_bands() -> None:
    assert len(BAND_CENTRES_M) == 35
    assert all(len(levels) == 35 for levels in ROUGHNESS_LEVELS_DB.values())
    assert len(CONTACT_FILTER_DB) == 35
    ratios = BAND_CENTRES_M[:-1] / BAND_CENTRES_M[1:]
    assert np.allclose(ratios, 2 ** (1 / 3), rtol=0.03)  # one-third octaves, nominal values


def test_iso3095_limit_is_the_published_curve() -> None:
    """17.1 dB re 1 µm at long wavelengths, −5.0 dB at 31.5 mm, −0.6 dB per band below it."""
    levels = ROUGHNESS_LEVELS_DB["iso3095-limit"]
    i_31 = int(np.argmin(abs(BAND_CENTRES_M - 0.0315)))
    assert levels[0] == 17.1 and levels[i_31] == -5.0
    assert np.allclose(np.diff(levels[i_31:-1]), -0.6)


@pytest.mark.parametrize("kind", sorted(ROUGHNESS_LEVELS_DB))
def test_synthesis_holds_each_band_level(kind: str) -> None:
    """One-third-octave band RMS of a 262 m synthesised profile (periodogram summed over the
    band's edges) within 1.5 dB of the contact-filtered table, in every synthesised band."""
    field = RailRoughness.from_spectrum(kind, harmonics_per_band=16, seed=3)
    dx = 0.001
    n = 2**18
    profile = field.rails_m(0.0, dx, n)
    k = 2 * math.pi * np.fft.rfftfreq(n, dx)
    power = (
        2
        * np.abs(np.fft.rfft(profile * np.hanning(n), axis=1)) ** 2
        / np.sum(np.hanning(n) ** 2)
        / n
    )
    expected_db = 20 * np.log10(band_rms_m(kind) / 1e-6)
    for b in synthesised_bands():
        centre = 2 * math.pi / BAND_CENTRES_M[b]
        inside = (k > centre / BAND_HALF_WIDTH) & (k < centre * BAND_HALF_WIDTH)
        for rail in range(2):
            measured_db = 10 * np.log10(power[rail, inside].sum() / 1e-12)
            assert abs(measured_db - expected_db[b]) < 1.5, (kind, BAND_CENTRES_M[b], rail)


def test_a_fixed_function_of_position_and_seed() -> None:
    field = make_roughness("iso3095-limit", 16, seed=5)
    assert field is not None
    a = field.rails_m(100.0, 0.001, 5000)
    b = field.rails_m(102.0, 0.001, 3000)  # starts at sample 2000 of a
    assert np.allclose(a[:, 2000:], b, rtol=0, atol=1e-12)
    again = make_roughness("iso3095-limit", 16, seed=5)
    other = make_roughness("iso3095-limit", 16, seed=6)
    assert again is not None and other is not None
    assert np.array_equal(again.rails_m(0.0, 0.001, 100), field.rails_m(0.0, 0.001, 100))
    assert not np.allclose(other.rails_m(0.0, 0.001, 100), field.rails_m(0.0, 0.001, 100))
    assert not np.allclose(a[0], a[1])  # the two rails are independent


def test_none_and_unknown_kinds() -> None:
    assert make_roughness("none", 16, seed=1) is None
    with pytest.raises(ValueError, match="unknown rail roughness"):
        make_roughness("corrugated", 16, seed=1)
    with pytest.raises(ValueError, match="at least 1 harmonic"):
        make_roughness("iso3095-limit", 0, seed=1)
