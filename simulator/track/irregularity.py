"""Track irregularity: spectra, seeded synthesis at absolute position, measured profiles.

Channels of a spectrum: vertical profile, alignment, cross-level, gauge. The rails see
    z_left = v + c/2, z_right = v − c/2, y_left = a + g/2, y_right = a − g/2
(v profile, a alignment, c cross-level as a height difference, g gauge widening; z up,
y left). Synthesis is harmonic superposition with one-sided S(Ω):
    r(x) = Σ_k √(2·S(Ω_k)·ΔΩ)·cos(Ω_k·x + φ_k),
Ω_k drawn uniformly inside K equal bins of [Ω_min, Ω_max] and φ_k uniform, from one seed,
so the profile is a fixed function of the absolute position x: continuous and
non-repeating however long the run.

FRA (US Federal Railroad Administration) classes 1–6, Ω in rad/m, S in cm²/(rad/m):
    S_v = k·A_v·Ωc² / (Ω²·(Ω² + Ωc²)),  S_a the same with A_a,
    S_c = 4k·A_v·Ωc² / ((Ω² + Ωc²)(Ω² + Ωs²)),  S_g the same with A_g = A_a,
with k = 0.25, Ωc = 0.8245, Ωs = 0.4380 (Garg & Dukkipati 1984, Dynamics of Railway
Vehicle Systems, Table; same values in Zhai, Vehicle–Track Coupled Dynamics 2020).

Chinese ballastless high-speed spectrum (TB/T 3352-2014): S(f) = A / f^n piecewise in the
spatial frequency f (1/m), S in mm²/(1/m), wavelengths 2–200 m. The coefficients below are
the standard's, as reproduced in the literature (to check against the standard itself).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np

from simulator.parameters import IrregularityParameters

CHANNELS = ("vertical", "alignment", "cross-level", "gauge")
RAIL_CHANNELS = ("left_vertical", "right_vertical", "left_lateral", "right_lateral")

FRA_K = 0.25
FRA_OMEGA_C = 0.8245
FRA_OMEGA_S = 0.4380
FRA_AV_CM2_RAD_M = (1.2107, 1.0181, 0.6816, 0.5376, 0.2095, 0.0339)
FRA_AA_CM2_RAD_M = (3.3634, 1.2107, 0.4128, 0.3027, 0.0762, 0.0339)

# (upper spatial-frequency break points 1/m, [(A, n) per segment]) per channel.
CHINESE_BALLASTLESS = {
    "vertical": (
        (0.0187, 0.0474, 0.1533),
        ((1.0544e-5, 3.3891), (3.5588e-3, 1.9271), (1.9784e-2, 1.3643), (3.9488e-4, 3.4516)),
    ),
    "alignment": (
        (0.0450, 0.1234),
        ((3.9513e-3, 1.8670), (1.1047e-2, 1.5354), (7.5633e-4, 2.8171)),
    ),
    "cross-level": (
        (0.0258, 0.1163),
        ((3.6148e-3, 1.7278), (4.3685e-2, 1.0461), (4.5867e-3, 2.0939)),
    ),
    "gauge": (
        (0.1090, 0.2938),
        ((5.4978e-2, 0.8282), (5.0701e-3, 1.9037), (1.8778e-4, 4.5948)),
    ),
}
CHINESE_WAVELENGTHS_M = (2.0, 200.0)


def fra_psd_m2_per_rad_m(omega_rad_m: np.ndarray, channel: str, fra_class: int) -> np.ndarray:
    """One-sided FRA PSD of ``channel`` for track class 1–6, in m²/(rad/m)."""
    if fra_class not in range(1, 7):
        raise ValueError(f"FRA track class must be 1–6, got {fra_class}")
    om = np.asarray(omega_rad_m, dtype=float)
    av = FRA_AV_CM2_RAD_M[fra_class - 1]
    aa = FRA_AA_CM2_RAD_M[fra_class - 1]
    oc2 = FRA_OMEGA_C**2
    os2 = FRA_OMEGA_S**2
    if channel == "vertical":
        s_cm2 = FRA_K * av * oc2 / (om**2 * (om**2 + oc2))
    elif channel == "alignment":
        s_cm2 = FRA_K * aa * oc2 / (om**2 * (om**2 + oc2))
    elif channel == "cross-level":
        s_cm2 = 4 * FRA_K * av * oc2 / ((om**2 + oc2) * (om**2 + os2))
    elif channel == "gauge":
        s_cm2 = 4 * FRA_K * aa * oc2 / ((om**2 + oc2) * (om**2 + os2))
    else:
        raise ValueError(f"unknown irregularity channel {channel!r}; one of {CHANNELS}")
    return s_cm2 * 1e-4


def chinese_ballastless_psd_m2_per_rad_m(omega_rad_m: np.ndarray, channel: str) -> np.ndarray:
    """One-sided TB/T 3352-2014 PSD of ``channel`` in m²/(rad/m) (S_Ω = S_f/2π)."""
    if channel not in CHINESE_BALLASTLESS:
        raise ValueError(f"unknown irregularity channel {channel!r}; one of {CHANNELS}")
    breaks, segments = CHINESE_BALLASTLESS[channel]
    f = np.asarray(omega_rad_m, dtype=float) / (2 * math.pi)
    index = np.searchsorted(np.asarray(breaks), f)
    coef_a = np.array([s[0] for s in segments])[index]
    coef_n = np.array([s[1] for s in segments])[index]
    s_mm2_per_cycle_m = coef_a / f**coef_n
    return s_mm2_per_cycle_m * 1e-6 / (2 * math.pi)


def spectrum_psd_m2_per_rad_m(
    params: IrregularityParameters, channel: str, omega_rad_m: np.ndarray
) -> np.ndarray:
    """The PSD the parameters select, for ``channel``, scaled by ``params.scale``²."""
    if params.kind == "fra":
        psd = fra_psd_m2_per_rad_m(omega_rad_m, channel, params.fra_class)
    elif params.kind == "chinese-ballastless":
        psd = chinese_ballastless_psd_m2_per_rad_m(omega_rad_m, channel)
    else:
        raise ValueError(f"irregularity kind {params.kind!r} has no spectrum")
    return psd * params.scale**2


def wavelength_band_m(params: IrregularityParameters) -> tuple[float, float]:
    """(shortest, longest) wavelength synthesised, m."""
    if params.kind == "chinese-ballastless":
        return (
            max(params.shortest_wavelength_m, CHINESE_WAVELENGTHS_M[0]),
            min(params.longest_wavelength_m, CHINESE_WAVELENGTHS_M[1]),
        )
    return params.shortest_wavelength_m, params.longest_wavelength_m


@numba.njit(cache=True, fastmath=True)
def harmonic_sum_m(omegas, amplitudes, phases, x0_m, dx_m, out):
    """out[c, i] = Σ_k amplitudes[c,k]·cos(omegas[c,k]·(x0 + i·dx) + phases[c,k]).

    Each harmonic's phasor is rotated by exp(j·Ω·dx) from one point to the next (the
    inner loop runs over the harmonics, so it vectorises) and restarted exactly every
    ``block`` points, so rounding cannot accumulate.
    """
    n_ch, n_h = omegas.shape
    n = out.shape[1]
    block = 256
    re = np.empty(n_h)
    im = np.empty(n_h)
    rot_c = np.empty(n_h)
    rot_s = np.empty(n_h)
    for c in range(n_ch):
        amp = amplitudes[c]
        for k in range(n_h):
            rot_c[k] = math.cos(omegas[c, k] * dx_m)
            rot_s[k] = math.sin(omegas[c, k] * dx_m)
        for start in range(0, n, block):
            x_start = x0_m + start * dx_m
            for k in range(n_h):
                angle = omegas[c, k] * x_start + phases[c, k]
                re[k] = math.cos(angle)
                im[k] = math.sin(angle)
            for i in range(start, min(start + block, n)):
                total = 0.0
                for k in range(n_h):
                    total += amp[k] * re[k]
                    r = re[k]
                    re[k] = r * rot_c[k] - im[k] * rot_s[k]
                    im[k] = r * rot_s[k] + im[k] * rot_c[k]
                out[c, i] = total


@dataclass(frozen=True)
class SpectralIrregularity:
    """Harmonic superposition of the four channels; a fixed function of absolute x."""

    omegas_rad_m: np.ndarray  # (4, K)
    amplitudes_m: np.ndarray  # (4, K)
    phases_rad: np.ndarray  # (4, K)

    @classmethod
    def from_parameters(cls, params: IrregularityParameters, seed: int) -> SpectralIrregularity:
        if params.harmonics < 16:
            raise ValueError(f"need at least 16 harmonics per channel, got {params.harmonics}")
        shortest, longest = wavelength_band_m(params)
        if not 0 < shortest < longest:
            raise ValueError(f"bad wavelength band {shortest}..{longest} m")
        om_min, om_max = 2 * math.pi / longest, 2 * math.pi / shortest
        rng = np.random.default_rng(seed)
        k = params.harmonics
        d_om = (om_max - om_min) / k
        edges = om_min + d_om * np.arange(k)
        omegas = np.empty((4, k))
        amplitudes = np.empty((4, k))
        phases = rng.uniform(0.0, 2 * math.pi, size=(4, k))
        for c, channel in enumerate(CHANNELS):
            omegas[c] = edges + d_om * rng.uniform(0.0, 1.0, size=k)
            psd = spectrum_psd_m2_per_rad_m(params, channel, omegas[c])
            amplitudes[c] = np.sqrt(2.0 * psd * d_om)
        return cls(omegas, amplitudes, phases)

    def channels_m(self, x0_m: float, dx_m: float, n: int) -> np.ndarray:
        """(4, n) profile, alignment, cross-level, gauge at x0 + i·dx, m."""
        out = np.empty((4, n))
        harmonic_sum_m(self.omegas_rad_m, self.amplitudes_m, self.phases_rad, x0_m, dx_m, out)
        return out

    def rails_m(self, x0_m: float, dx_m: float, n: int) -> np.ndarray:
        """(4, n) left/right vertical, left/right lateral rail irregularity, m."""
        return channels_to_rails(self.channels_m(x0_m, dx_m, n))


def channels_to_rails(channels: np.ndarray) -> np.ndarray:
    """Profile, alignment, cross-level, gauge → left/right vertical, left/right lateral."""
    v, a, c, g = channels
    return np.stack([v + 0.5 * c, v - 0.5 * c, a + 0.5 * g, a - 0.5 * g])


@dataclass(frozen=True)
class MeasuredIrregularity:
    """A measured profile from CSV, repeated with the period of its length.

    CSV columns (header required): distance_m, left_vertical_mm, right_vertical_mm,
    left_lateral_mm, right_lateral_mm; distances strictly increasing from 0.
    """

    distance_m: np.ndarray
    rails_m_table: np.ndarray  # (4, n)

    @classmethod
    def from_csv(cls, path: str | Path) -> MeasuredIrregularity:
        path = Path(path)
        if not path.is_file():
            raise ValueError(f"irregularity CSV not found: {path}")
        with path.open(newline="") as handle:
            rows = list(csv.DictReader(handle))
        names = ("distance_m", *(f"{c}_mm" for c in RAIL_CHANNELS))
        if not rows or any(name not in rows[0] for name in names):
            raise ValueError(f"{path}: need a header with the columns {', '.join(names)}")
        table = np.array([[float(row[name]) for name in names] for row in rows])
        distance = table[:, 0]
        if len(distance) < 4 or np.any(np.diff(distance) <= 0):
            raise ValueError(f"{path}: distance_m must increase strictly over >= 4 rows")
        return cls(distance - distance[0], table[:, 1:].T * 1e-3)

    def rails_m(self, x0_m: float, dx_m: float, n: int) -> np.ndarray:
        period = self.distance_m[-1]
        x = np.mod(x0_m + dx_m * np.arange(n), period)
        return np.stack([np.interp(x, self.distance_m, row) for row in self.rails_m_table])


@dataclass(frozen=True)
class NoIrregularity:
    """Perfectly smooth track."""

    def rails_m(self, x0_m: float, dx_m: float, n: int) -> np.ndarray:
        return np.zeros((4, n))


Irregularity = SpectralIrregularity | MeasuredIrregularity | NoIrregularity


def make_irregularity(params: IrregularityParameters, seed: int) -> Irregularity:
    """The irregularity field the parameters describe (random phases from ``seed``)."""
    if params.kind == "none":
        return NoIrregularity()
    if params.kind == "csv":
        return MeasuredIrregularity.from_csv(params.csv_path)
    return SpectralIrregularity.from_parameters(params, seed)
