"""Pre-whitening, band selection in the frequency domain and the squared envelope spectrum.

Everything works on the one-sided spectrum ``X = rfft(x)`` of an N-sample window, so one
forward FFT of the window serves every step:

- pre-whitening to the local spectral level, X_w = X / max(|X|, m) (``whiten``): a bin above
  its local level m gets unit magnitude as in cepstrum pre-whitening (Sawalhi & Randall
  2007; Borghesani et al., MSSP 36 (2013) 370-384: setting the real cepstrum to zero except
  at quefrency 0 is X / |X|), a bin below it keeps its relative magnitude (Bensen et al.
  2007); the whitened signal keeps the phase, hence the impulses, and loses every discrete
  line (the caller tapers the window ends first, see ``diagnosis.end_taper``);
- the analytic band-pass signal of band [f1, f2): keep bins k1..k2 of X, shift them to
  baseband and invert with an FFT of length M (see ``squared_envelope_spectra``), giving
  the complex envelope z sampled at M / T (T = N / fs, the window length);
- the squared envelope spectrum SES(alpha) = |FFT(|z|^2 - mean |z|^2)|^2 at alpha = j / T
  (Randall & Antoni, MSSP 25 (2011) 485-520, section 3.3). No window of its own (the caller's
  end taper leaves most of the window flat): bins are then nearly uncorrelated for
  stationary noise, which the statistical threshold relies on. The
  envelope FFTs run in single precision (ample for a spectrum read against its local floor).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import scipy.fft as sfft

from backend.detection.robust import median

GATE_STRIDE = 4
WHITEN_SPAN = 64  # bins of the local spectral level of ``whiten``


def whiten(spectrum: np.ndarray, k1: int, k2: int) -> np.ndarray:
    """Pre-whitening of bins [k1, k2) of a one-sided spectrum: X_w = X / max(|X|, m), m the
    mean of |X| over the ``WHITEN_SPAN`` bins around each bin (the local spectral level), in
    single precision (the bins are rounded to complex64 first); the other bins, and zero
    bins, are zero.

    A bin above its local level (a discrete component: gear mesh, shaft harmonics,
    electrical lines, and their leakage) gets unit magnitude, as in cepstrum pre-whitening
    X / |X| (Sawalhi & Randall 2007); a bin below it keeps its magnitude relative to that
    level (spectral whitening by the running mean of the amplitude spectrum, Bensen et al.
    2007), so the fine structure a fault's bursts give the band (the sidebands of a
    load-zone modulation) is not flattened with the tones. Only the bins the envelope path
    reads are whitened (the demodulation band, or every band the kurtogram may choose)."""
    out = np.zeros(spectrum.size, dtype=np.complex64)
    part = out[k1:k2]
    part[...] = spectrum[k1:k2]
    scale = np.abs(part)
    level = _running_sum(scale)
    level /= _span_counts(scale.size)
    np.maximum(scale, level.astype(np.float32), out=scale)
    np.divide(1.0, scale, out=scale, where=scale > 0)
    part *= scale
    return out


def _running_sum(values: np.ndarray) -> np.ndarray:
    """The sums of ``values`` over the ``WHITEN_SPAN`` + 1 bins around each (fewer at the
    ends), in double precision, as differences of the cumulative sum c (c[0] = 0): the
    cumulative sum is written padded with half a span of c[0] before and of c[-1] after,
    so every difference is one of two shifted slices."""
    half = WHITEN_SPAN // 2
    size = values.size
    padded = np.empty(size + 2 * half + 1)
    padded[: half + 1] = 0.0
    np.cumsum(values, out=padded[half + 1 : half + 1 + size])
    padded[half + 1 + size :] = padded[half + size]
    return padded[2 * half + 1 :] - padded[:size]


@functools.lru_cache(maxsize=8)  # at most 8 x 100 kB (12 800 bins)
def _span_counts(size: int) -> np.ndarray:
    """How many bins the running sum of ``_running_sum`` adds for each of ``size`` bins
    (``WHITEN_SPAN`` + 1, fewer within half a span of the ends), as floats (read-only)."""
    index = np.arange(size)
    low = np.maximum(index - WHITEN_SPAN // 2, 0)
    high = np.minimum(index + WHITEN_SPAN // 2 + 1, size)
    counts = (high - low).astype(float)
    counts.flags.writeable = False
    return counts


def band_bins(band_hz: tuple[float, float], n_samples: int, fs: float) -> tuple[int, int]:
    """Bin range [k1, k2) of an ``n_samples``-point rfft covering ``band_hz`` (Hz), DC excluded."""
    df = fs / n_samples
    top = n_samples // 2
    k1 = max(1, math.ceil(band_hz[0] / df))
    k2 = min(top, math.floor(band_hz[1] / df) + 1)
    return k1, max(k2, k1 + 1)


def band_pass(spectrum: np.ndarray, k1: int, k2: int, n_samples: int) -> np.ndarray:
    """Real band-passed signal in single precision: inverse rfft of the spectrum with bins
    outside [k1, k2) zeroed (float32 is ample for the band's statistics)."""
    masked = np.zeros(spectrum.size, dtype=np.complex64)
    masked[k1:k2] = spectrum[k1:k2]
    return sfft.irfft(masked, n_samples, overwrite_x=True)


def squared_magnitude(z: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """re^2 + im^2 of the complex array ``z`` (its last axis contiguous), in its precision
    (into ``out`` if given): the squares taken in place on ``z`` (it is overwritten), then
    one sum of each pair."""
    parts = z.view(z.real.dtype)
    np.multiply(parts, parts, out=parts)
    return np.add(parts[..., 0::2], parts[..., 1::2], out=out)


SIMD_ROWS = 4  # complex64 transforms pocketfft computes side by side (SSE: 4 floats)


def simd_rows(count: int, min_remainder: int) -> int:
    """The rows of a batched single-precision FFT of ``count`` transforms: padded to a
    multiple of ``SIMD_ROWS`` when at least ``min_remainder`` are left over. pocketfft
    transforms ``SIMD_ROWS`` rows at once in its vector path and each row left over alone,
    at about the cost of four (measured: 4 rows of 3 234 points take 99 us, 3 rows 220 us);
    every row gets the same result either way (the same operations, lane by lane)."""
    remainder = count % SIMD_ROWS
    return count + (SIMD_ROWS - remainder) % SIMD_ROWS if remainder >= min_remainder else count


@dataclass(frozen=True)
class EnvelopeSpectra:
    """Squared envelope spectra of B bands of one window, on one frequency grid (step 1/T).

    ``power[b, j] = |sum_n (|z_n|^2 - mean) exp(-2 pi i j n / M)|^2`` for j < ``lengths[b]``
    and +inf beyond (a band of width W has no SES above W); ``dc[b]`` is mean |z|^2 times M,
    so ``sqrt(power) / dc`` is the SES amplitude relative to its DC value.
    """

    frequency_hz: np.ndarray
    power: np.ndarray
    lengths: np.ndarray
    dc: np.ndarray


def squared_envelope_spectra(
    spectrum: np.ndarray,
    bands: list[tuple[int, int]],
    duration_s: float,
    top_hz: float,
    gate: float | None = None,
) -> EnvelopeSpectra:
    """SES of each band [k1, k2) of the one-sided spectrum of a ``duration_s`` s window, exact
    from 0 to ``top_hz`` (or to the band width if narrower).

    |z|^2 has spectral support |alpha| < W (W = k2 - k1 bins); sampling it at M >= W + A
    points per window leaves alpha <= A free of aliases, so M = W + A + 1 (rounded up to a
    fast FFT length) with A = min(W, top_hz * T) suffices. Bands of equal M share one
    batched FFT (padded with zero rows, ``simd_rows``).

    ``gate``: impulse gating, |z|^2 clipped at ``gate`` times its median (of every
    ``GATE_STRIDE``-th sample) before its spectrum, a Huber-type clipping (P. J. Huber,
    "Robust estimation of a location parameter", Ann. Math. Stat. 35 (1964) 73-101): a few
    random impacts (rail joints, welds) many times the noise carry most of the envelope's
    energy and would raise the SES floor everywhere, burying a periodic defect; clipped,
    each adds no more than a short plateau, while a periodic train stays periodic. For
    Gaussian noise |z|^2 is exponential, so P(|z|^2 > g median) = 2^-g (g = 12: 2.4e-4 of
    the samples): the gate leaves noise as it is and the no-fault statistics hold (a
    clipped stationary process is stationary). The clipped signal is not band-limited as
    |z|^2 is, so gated spectra are close to, not equal to, the full-rate computation.
    """
    size = math.ceil(top_hz * duration_s) + 1
    power = np.full((len(bands), size), np.inf)
    lengths = np.zeros(len(bands), dtype=int)
    dc = np.zeros(len(bands))
    widths = [k2 - k1 for k1, k2 in bands]
    tops = [min(width, size - 1) for width in widths]
    lengths_m = [sfft.next_fast_len(w + t + 1) for w, t in zip(widths, tops, strict=True)]
    for m in sorted(set(lengths_m)):
        rows = [b for b, length in enumerate(lengths_m) if length == m]
        count = len(rows)
        shifted = np.zeros((simd_rows(count, 2), m), dtype=np.complex64)
        for r, b in enumerate(rows):
            shifted[r, : widths[b]] = spectrum[bands[b][0] : bands[b][1]]
        z = sfft.ifft(shifted, axis=1, overwrite_x=True)
        squared = np.zeros((shifted.shape[0], m), dtype=np.float32)  # the padding rows 0
        band_squared = squared_magnitude(z[:count], out=squared[:count])
        if gate is not None:
            level = median(band_squared[:, ::GATE_STRIDE], axis=1) * gate
            np.minimum(band_squared, level[:, None], out=band_squared)
        mean = band_squared.sum(axis=1) / m  # pairwise sum: float32 is ample
        band_squared -= mean[:, None]
        top = max(tops[b] for b in rows)
        ses = sfft.rfft(squared, axis=1, overwrite_x=True)[:count, : top + 1]
        ses_power = squared_magnitude(ses)
        for r, b in enumerate(rows):
            power[b, : tops[b] + 1] = ses_power[r, : tops[b] + 1]
            lengths[b] = tops[b] + 1
        dc[rows] = mean.astype(float) * m
    return EnvelopeSpectra(
        frequency_hz=np.arange(size) / duration_s, power=power, lengths=lengths, dc=dc
    )
