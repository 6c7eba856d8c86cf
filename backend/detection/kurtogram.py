"""Fast kurtogram: the band of highest spectral kurtosis (Antoni, MSSP 21 (2007) 108-124).

The bands are those of Antoni's 1/3-binary tree: level k (k = 0, 1, 2, ...) splits
[0, fs/2] into 2**k bands of width fs / 2**(k+1); the intermediate level k + 0.6 (k >= 1)
into 3 * 2**(k-1) bands of width fs / (3 * 2**k). For each band the complex envelope c is
taken, critically sampled, from the FFT bins of the band (an ideal filter bank computed in
the frequency domain instead of Antoni's quasi-analytic FIR tree; the tiling and the
statistic are his), and the kurtosis of the complex envelope

    K = <|c|^4> / <|c|^2>^2 - 2

is 0 for Gaussian noise and grows with impulsiveness. The band of largest K among the
allowed ones (wide enough and away from DC) is the kurtogram's choice; the next best are
kept as well (``ranked``), best first.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import scipy.fft as sfft

from backend.detection.envelope import simd_rows, squared_magnitude


@dataclass(frozen=True)
class Kurtogram:
    """Kurtosis of the complex envelope per level and band; ``ranked`` lists the allowed
    bands as (level, (low Hz, high Hz), kurtosis), largest kurtosis first."""

    levels: tuple[float, ...]
    kurtosis: tuple[np.ndarray, ...]
    ranked: tuple[tuple[float, tuple[float, float], float], ...]

    @property
    def band_hz(self) -> tuple[float, float]:
        """The band of largest kurtosis."""
        return self.ranked[0][1]

    @property
    def best_kurtosis(self) -> float:
        """Its kurtosis."""
        return self.ranked[0][2]


def tree_levels(max_level: float) -> list[tuple[float, int]]:
    """(level, number of bands) of the 1/3-binary tree up to ``max_level``."""
    out: list[tuple[float, int]] = [(0.0, 1)]
    k = 1
    while k <= max_level:
        out.append((float(k), 2**k))
        if k + 0.6 <= max_level:
            out.append((k + 0.6, 3 * 2 ** (k - 1)))
        k += 1
    return out


@dataclass(frozen=True, eq=False)
class KurtogramPlan:
    """What ``fast_kurtogram`` computes that does not depend on the spectrum (read-only,
    cached by ``kurtogram_plan``): the ``levels`` of the map and their ``sizes`` (bands);
    ``rows`` (first allowed band, bands, width in bins, offset of the level in the flat
    map) of each level holding allowed bands; the allowed bands in tree order, their
    ``tree`` level, ``low`` and ``high`` edges (Hz) and their index in the flat map
    (``allowed``)."""

    levels: tuple[float, ...]
    sizes: tuple[int, ...]
    rows: tuple[tuple[int, int, int, int], ...]
    tree: np.ndarray
    low: np.ndarray
    high: np.ndarray
    allowed: np.ndarray


@functools.lru_cache(maxsize=64)
def kurtogram_plan(
    fs: float, n_samples: int, min_width_hz: float, min_low_hz: float, max_level: float
) -> KurtogramPlan:
    """The ``KurtogramPlan`` of ``fast_kurtogram``'s arguments, cached: windows at one
    speed share it."""
    df = fs / n_samples
    n_pos = n_samples // 2
    levels: list[float] = []
    sizes: list[int] = []
    rows: list[tuple[int, int, int, int]] = []
    found: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []
    offset = 0
    for level, n_bands in tree_levels(max_level):
        width = n_pos // n_bands
        if width * df < min_width_hz or width < 8:
            break
        first = int(np.ceil(min_low_hz / (width * df)))
        if first < n_bands:
            rows.append((first, n_bands, width, offset))
            index = np.arange(first, n_bands)
            found.append(
                (
                    np.full(index.size, level),
                    index * width * df,
                    (index + 1) * width * df,
                    index + offset,
                )
            )
        levels.append(level)
        sizes.append(n_bands)
        offset += n_bands
    empty = np.zeros(0)
    tree, low, high, allowed = (
        (np.concatenate(parts) for parts in zip(*found, strict=True))
        if found
        else (empty, empty, empty, empty.astype(np.intp))
    )
    for a in (tree, low, high, allowed):
        a.flags.writeable = False
    return KurtogramPlan(tuple(levels), tuple(sizes), tuple(rows), tree, low, high, allowed)


def fast_kurtogram(
    spectrum: np.ndarray,
    fs: float,
    n_samples: int,
    min_width_hz: float,
    min_low_hz: float,
    max_level: float,
) -> Kurtogram | None:
    """Kurtogram of the window whose one-sided spectrum is ``spectrum``.

    Only bands at least ``min_width_hz`` wide with a lower edge at or above ``min_low_hz``
    compete (their kurtosis is NaN in the map otherwise). Returns None if no band qualifies.
    Each level's bands are one batched inverse FFT, padded with zero rows to a multiple of
    four when three are left over (``envelope.simd_rows``).
    """
    plan = kurtogram_plan(float(fs), int(n_samples), min_width_hz, min_low_hz, max_level)
    if not plan.rows:
        return None
    values = np.full(sum(plan.sizes), np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        for first, n_bands, width, offset in plan.rows:
            count = n_bands - first
            rows = spectrum[first * width : n_bands * width].reshape(count, width)
            padded = simd_rows(count, 3)
            if padded > count:  # zero rows: the FFT's vector path (``simd_rows``)
                rows = np.concatenate((rows, np.zeros((padded - count, width), rows.dtype)))
            c = sfft.ifft(rows, axis=1, overwrite_x=padded > count)[:count]
            p = squared_magnitude(c)
            m2 = _mean(p, width)
            m4 = _mean(np.multiply(p, p, out=p), width)
            values[offset + first : offset + n_bands] = np.where(m2 > 0, m4 / (m2 * m2) - 2.0, 0.0)
    ends = np.cumsum(plan.sizes)
    maps = tuple(values[end - size : end] for end, size in zip(ends, plan.sizes, strict=True))
    kurtosis = values[plan.allowed]
    order = np.argsort(-kurtosis, kind="stable")  # largest first, ties in tree order
    bands = zip(plan.low[order].tolist(), plan.high[order].tolist(), strict=True)
    ranked = tuple(zip(plan.tree[order].tolist(), bands, kurtosis[order].tolist(), strict=True))
    return Kurtogram(levels=plan.levels, kurtosis=maps, ranked=ranked)


def _mean(values: np.ndarray, count: int) -> np.ndarray:
    """The mean of each row of ``values`` (``count`` columns), as ``ndarray.mean(axis=1)``
    computes it (the pairwise sum, divided by the count as an integer), without its
    Python overhead."""
    total = np.add.reduce(values, axis=1)
    return np.true_divide(total, np.intp(count), out=total, casting="unsafe")
