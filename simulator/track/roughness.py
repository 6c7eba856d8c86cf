"""Short-wave rail roughness: the running surface's unevenness at 6 mm – 1.25 m wavelength.

The long-wave irregularity spectra (FRA, TB/T 3352) stop at 1.5–2 m; below that the rail
head still carries roughness of a few µm (grinding marks, wear, incipient corrugation),
which excites the wheelset, the bearings and the axlebox in the kHz range where bearing
defects are sought. It is given as one-third-octave band levels

    L(λ) = 10·log10(r²_band / r0²),  r0 = 1 µm,

per band centre λ (2 m … 0.8 mm). Two spectra, both published as such in Commission
Directive (EU) 2015/996 (CNOSSOS-EU, Annex II, rail roughness table):

- ``iso3095-limit``: the limit spectrum of EN ISO 3095:2013 for acoustic test track
  (17.1 dB at long wavelengths, −2 dB per band to −5 dB at 31.5 mm, then −0.6 dB per band);
  a well-maintained, ground rail, the default for a high-speed line;
- ``average-network``: "normally maintained, smooth" rail of an average European network.

A contact patch of about 12 mm length averages out the shorter wavelengths: the levels are
reduced by the CNOSSOS-EU contact filter for a 920 mm wheel at 50 kN (the closest tabulated
case to this car's 0.46 m wheel radius and ≈ 64 kN static wheel load), since the model's
wheel–rail contact is a point that would otherwise read them unfiltered.

Synthesis is harmonic superposition per band, independent for the two rails:
    r(x) = Σ_b Σ_k √(2·r²_b/K)·cos(Ω_bk·x + φ_bk),
Ω_bk uniform within band b's edges (centre·2^(±1/6)), φ uniform, K harmonics per band, so
each band holds r²_b. Wheel roughness (periodic with the wheel's turn) is not modelled.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from simulator.track.irregularity import harmonic_sum_m

# fmt: off
# One-third-octave band centres, m: 2000, 1600, …, 1, 0.8 mm (35 bands).
BAND_CENTRES_M = np.array(
    [
        2000, 1600, 1250, 1000, 800, 630, 500, 400, 315, 250,
        200, 160, 125, 100, 80, 63, 50, 40, 31.5, 25,
        20, 16, 12.5, 10, 8, 6.3, 5, 4, 3.15, 2.5,
        2, 1.6, 1.25, 1, 0.8,
    ]
) * 1e-3

ROUGHNESS_LEVELS_DB = {
    "iso3095-limit": np.array(
        [
            17.1, 17.1, 17.1, 17.1, 17.1, 17.1, 17.1, 17.1, 15.0, 13.0,
            11.0, 9.0, 7.0, 4.9, 2.9, 0.9, -1.1, -3.2, -5.0, -5.6,
            -6.2, -6.8, -7.4, -8.0, -8.6, -9.2, -9.8, -10.4, -11.0, -11.6,
            -12.2, -12.8, -13.4, -14.0, -14.0,
        ]
    ),
    "average-network": np.array(
        [
            35.0, 31.0, 28.0, 25.0, 23.0, 20.0, 17.0, 13.5, 10.5, 9.0,
            6.5, 5.5, 5.0, 3.5, 2.0, 0.1, -0.2, -0.3, -0.8, -3.0,
            -5.0, -7.0, -8.0, -9.0, -10.0, -12.0, -13.0, -14.0, -15.0, -16.0,
            -17.0, -18.0, -19.0, -19.0, -19.0,
        ]
    ),
}
ROUGHNESS_KINDS = ("none", *ROUGHNESS_LEVELS_DB)

# CNOSSOS-EU contact filter, wheel diameter 920 mm, wheel load 50 kN, dB per band above.
CONTACT_FILTER_DB = np.array(
    [
        0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        0.0, 0.0, -0.1, -0.1, -0.3, -0.6, -1.1, -1.3, -3.5, -5.3,
        -8.0, -12.0, -16.8, -17.7, -18.0, -21.5, -21.8, -22.8, -24.0, -24.5,
        -25.0, -27.3, -28.1, -28.9, -29.7,
    ]
)

# fmt: on

LONGEST_WAVELENGTH_M = 1.25  # band centre; its upper edge 1.40 m is below FRA's 1.524 m
SHORTEST_WAVELENGTH_M = 0.0063  # shorter bands are below −30 dB after the contact filter
BAND_HALF_WIDTH = 2.0 ** (1 / 6)


def band_rms_m(kind: str) -> np.ndarray:
    """Effective (contact-filtered) rms roughness of each band of ``BAND_CENTRES_M``, m."""
    if kind not in ROUGHNESS_LEVELS_DB:
        raise ValueError(f"unknown rail roughness {kind!r}; one of {', '.join(ROUGHNESS_KINDS)}")
    level_db = ROUGHNESS_LEVELS_DB[kind] + CONTACT_FILTER_DB
    return 1e-6 * 10.0 ** (level_db / 20.0)


def synthesised_bands() -> np.ndarray:
    """Indices of the bands synthesised: centres within [SHORTEST, LONGEST] wavelength."""
    centres = BAND_CENTRES_M
    tolerance = 1e-9
    return np.flatnonzero(
        (centres <= LONGEST_WAVELENGTH_M + tolerance)
        & (centres >= SHORTEST_WAVELENGTH_M - tolerance)
    )


@dataclass(frozen=True)
class RailRoughness:
    """Vertical roughness of the left and right rail; a fixed function of absolute x."""

    omegas_rad_m: np.ndarray  # (2, K)
    amplitudes_m: np.ndarray  # (2, K)
    phases_rad: np.ndarray  # (2, K)

    @classmethod
    def from_spectrum(cls, kind: str, harmonics_per_band: int, seed: int) -> RailRoughness:
        """Harmonics of the ``kind`` spectrum, ``harmonics_per_band`` per band and rail."""
        if harmonics_per_band < 1:
            raise ValueError(f"need at least 1 harmonic per band, got {harmonics_per_band}")
        rms = band_rms_m(kind)
        bands = synthesised_bands()
        rng = np.random.default_rng(np.random.SeedSequence([seed, 3095]))
        k = harmonics_per_band
        omegas = np.empty((2, len(bands) * k))
        amplitudes = np.empty_like(omegas)
        for j, b in enumerate(bands):
            centre_rad_m = 2 * math.pi / BAND_CENTRES_M[b]
            low, high = centre_rad_m / BAND_HALF_WIDTH, centre_rad_m * BAND_HALF_WIDTH
            omegas[:, j * k : (j + 1) * k] = rng.uniform(low, high, size=(2, k))
            amplitudes[:, j * k : (j + 1) * k] = rms[b] * math.sqrt(2.0 / k)
        phases = rng.uniform(0.0, 2 * math.pi, size=omegas.shape)
        return cls(omegas, amplitudes, phases)

    def rails_m(self, x0_m: float, dx_m: float, n: int) -> np.ndarray:
        """(2, n) left and right rail roughness at x0 + i·dx, m."""
        out = np.empty((2, n))
        harmonic_sum_m(self.omegas_rad_m, self.amplitudes_m, self.phases_rad, x0_m, dx_m, out)
        return out


def make_roughness(kind: str, harmonics_per_band: int, seed: int) -> RailRoughness | None:
    """The roughness field of ``kind`` (None for "none")."""
    if kind == "none":
        return None
    return RailRoughness.from_spectrum(kind, harmonics_per_band, seed)
