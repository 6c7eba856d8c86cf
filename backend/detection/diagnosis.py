"""The decision for one window: ``diagnose(x, fs, shaft_hz, bearing, config) -> Diagnosis``.

Steps (each in its own module): the rfft of the end-tapered window (``end_taper``), the
one forward transform; its cepstrum pre-whitening; the demodulation band; the squared
envelope spectrum (SES) of that band; the BPFO/BPFI/FTF/BSF indicators with thresholds
from the no-fault statistics; time features of the raw and the band-passed window; the
decision.

The band is ``config.band_hz`` if set. Otherwise the candidates are the
``config.kurtogram_bands`` bands of highest kurtosis in the fast kurtogram (at least
``min_band_factor`` times the highest tested frequency wide, above that frequency) and the
wide band from that frequency to Nyquist; the band whose BPFO or BPFI evidence is
strongest is kept, and every threshold is Bonferroni-corrected for the number of bands
tried.

Status: ``alarm`` when the BPFO or BPFI indicator exceeds its alarm threshold, i.e. noise alone
would score as high with probability below ``config.false_alarm_probability``; ``warning``
when it exceeds only the looser threshold of ``config.warning_probability``; ``ok`` otherwise.
The fault is the one of the two with the smaller corrected p-value (``none`` when ``ok``).
Confidence is 1 - p of the reported fault; for ``ok`` it is the smallest corrected p of the
two, i.e. how ordinary the window looks under the no-fault hypothesis.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field, fields, is_dataclass
from typing import Any, Literal

import numpy as np
import scipy.fft as sfft
from scipy.signal import windows

from backend.detection.config import DetectionConfig
from backend.detection.envelope import (
    band_bins,
    band_pass,
    squared_envelope_spectra,
    whiten,
)
from backend.detection.errors import DetectionError
from backend.detection.features import time_features
from backend.detection.indicators import (
    Indicator,
    LineFamily,
    build_indicators,
    evaluate,
    scan,
)
from backend.detection.kinematics import BearingGeometry, FaultOrders
from backend.detection.kurtogram import fast_kurtogram

MIN_SAMPLES = 256
BandSource = Literal["fixed", "kurtogram", "wide"]
DECISION_FAULTS = {"bpfo": "outer", "bpfi": "inner"}


@dataclass(frozen=True)
class Spectrum:
    """A down-sampled spectrum for storage and plots (peak-preserving: max per group)."""

    frequency_hz: np.ndarray
    amplitude: np.ndarray

    def to_dict(self) -> dict[str, list[float]]:
        """JSON-safe lists."""
        return {
            "frequency_hz": [float(v) for v in self.frequency_hz],
            "amplitude": [float(v) for v in self.amplitude],
        }


def peak_bins(amplitude: np.ndarray, n_points: int) -> np.ndarray:
    """Indices of at most ``n_points`` bins: the largest of each group of consecutive bins,
    so a spectrum kept at those bins keeps its peaks' height and position."""
    group = max(1, math.ceil(amplitude.size / n_points))
    n_groups = amplitude.size // group
    if group == 1 or n_groups == 0:
        return np.arange(amplitude.size)
    blocks = amplitude[: n_groups * group].reshape(n_groups, group)
    return np.argmax(blocks, axis=1) + np.arange(n_groups) * group


@dataclass
class Diagnosis:
    """What ``diagnose`` found in one window (see the module docstring for the decision)."""

    status: Literal["ok", "warning", "alarm"]
    fault: Literal["none", "outer", "inner"]
    confidence: float
    indicators: dict[str, Indicator]
    features: dict[str, float]
    band_hz: tuple[float, float]
    band_source: BandSource
    band_kurtosis: float
    fault_frequencies_hz: dict[str, float]
    spectrum: Spectrum
    envelope_spectrum: Spectrum
    fs: float
    n_samples: int
    config: DetectionConfig = field(default_factory=DetectionConfig)

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe builtins only (dict, list, str, float, int, bool, None; no NaN)."""
        return _plain(self)


def _plain(value: Any) -> Any:
    if isinstance(value, DetectionConfig):
        return value.to_dict()
    if isinstance(value, Spectrum):
        return value.to_dict()
    if is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in fields(value)}
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        v = float(value)
        return v if math.isfinite(v) else None
    return value


def _validate(
    x: Any, fs: float, shaft_hz: float, bearing: Any, config: DetectionConfig
) -> tuple[np.ndarray, float, FaultOrders]:
    """The window as a 1-D float array, its mean and the bearing's fault orders, or a
    DetectionError saying what is wrong."""
    if not isinstance(bearing, BearingGeometry | FaultOrders):
        raise DetectionError(
            f"bearing must be a BearingGeometry or FaultOrders, got {type(bearing).__name__}"
        )
    for name, value in (("sample rate fs", fs), ("shaft rate", shaft_hz)):
        if not isinstance(value, int | float | np.number) or not (
            math.isfinite(value) and value > 0
        ):
            raise DetectionError(f"{name} must be a positive finite number of Hz, got {value!r}")
    try:
        signal = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise DetectionError(f"the window must be an array of numbers: {exc}") from exc
    if signal.ndim == 2 and 1 in signal.shape:
        signal = signal.ravel()
    if signal.ndim != 1:
        raise DetectionError(f"the window must be one-dimensional, got shape {signal.shape}")
    if signal.size == 0:
        raise DetectionError("the window is empty")
    # einsum sums without floating-point warnings; a NaN or infinite sample makes the mean
    # non-finite: one pass, not two
    mean = float(np.einsum("i->", signal)) / signal.size
    if not math.isfinite(mean):
        bad = int(np.count_nonzero(~np.isfinite(signal)))
        if bad:
            raise DetectionError(f"the window holds {bad} NaN or infinite sample(s)")
        raise DetectionError("the window's samples are too large: their sum overflows")
    revolutions = signal.size / fs * shaft_hz
    needed = max(MIN_SAMPLES, math.ceil(config.min_revolutions * fs / shaft_hz))
    if signal.size < needed:
        raise DetectionError(
            f"the window is too short: {signal.size} samples ({revolutions:.3f} shaft "
            f"revolutions); at least {needed} samples ({config.min_revolutions:g} revolutions "
            f"and {MIN_SAMPLES} samples) are needed"
        )
    orders = bearing.orders()
    nyquist = fs / 2
    too_high = {
        k: v for k, v in orders.frequencies_hz(shaft_hz).items() if k != "shaft" and v >= nyquist
    }
    if too_high:
        names = ", ".join(f"{k.upper()} {v:.1f} Hz" for k, v in too_high.items())
        raise DetectionError(
            f"fault frequencies above the Nyquist frequency {nyquist:g} Hz: {names}; "
            "check the sample rate and the shaft rate"
        )
    if config.band_hz is not None and config.band_hz[1] > nyquist:
        raise DetectionError(
            f"band_hz {config.band_hz} reaches above the Nyquist frequency {nyquist:g} Hz"
        )
    return signal, mean, orders


TAPER_FRACTION = 0.25


@functools.lru_cache(maxsize=16)
def end_taper(n: int) -> np.ndarray:
    """Tukey window tapering the first and last 12.5 % of ``n`` samples (read-only).

    Whitening sets every bin to unit magnitude, so the 1/k leakage of a strong tone (gear
    mesh) would spread over the whole band with the tone's phase and mask the impulses;
    tapered ends make leakage fall as 1/k^3 beyond a few bins, while the flat 75 % keeps
    the squared envelope nearly stationary, as the SES statistics assume.
    """
    taper = windows.tukey(n, TAPER_FRACTION)
    taper.flags.writeable = False
    return taper


@functools.lru_cache(maxsize=16)
def taper_gain(n: int) -> float:
    """Coherent gain of ``end_taper`` (its mean, 1 − TAPER_FRACTION/2): the stored amplitude
    spectrum is divided by it, so a tone of amplitude A reads A."""
    return float(np.mean(end_taper(n)))


def band_passed_interior(tapered: np.ndarray, k1: int, k2: int, n: int) -> np.ndarray:
    """The band-passed window over the flat middle of ``end_taper`` (75 % of the samples).

    An FFT band-pass treats the window as periodic: where its ends do not meet (a 34 Hz
    wheelset bounce of 25 m/s² rarely ends where it began) the wrap-around is a step whose
    high-frequency content rings in the band, and in a quiet band it dominates the peak and
    the kurtosis (a sine plus white noise read a band kurtosis of 822). Band-passing the
    tapered window removes the step; in its flat middle the tapered window is the window.
    """
    edge = math.ceil(0.5 * TAPER_FRACTION * n)
    return band_pass(tapered, k1, k2, n)[edge : n - edge]


def highest_tested_hz(orders: FaultOrders, shaft_hz: float, n_harmonics: int) -> float:
    """Highest frequency the BPFO/BPFI tests look at: last BPFI harmonic plus a shaft sideband."""
    return n_harmonics * max(orders.bpfo, orders.bpfi + 1 / n_harmonics) * shaft_hz


def wide_band_hz(f_top: float, fs: float) -> tuple[float, float]:
    """The wide band, from the highest tested frequency ``f_top`` (at most fs/4) to Nyquist;
    it holds every band the kurtogram may choose."""
    return (min(f_top, fs / 4), fs / 2)


def diagnose(
    x: Any,
    fs: float,
    shaft_hz: float,
    bearing: BearingGeometry | FaultOrders,
    config: DetectionConfig | None = None,
) -> Diagnosis:
    """Diagnose one window ``x`` (any unit, e.g. m/s^2) sampled at ``fs`` Hz, shaft at ``shaft_hz``.

    Features are those of the window with its mean removed. Raises DetectionError for empty,
    too short (fewer than ``config.min_revolutions`` shaft revolutions) or non-finite windows,
    non-positive rates, and defect frequencies at or above the Nyquist frequency.
    """
    config = config or DetectionConfig()
    signal, mean, orders = _validate(x, fs, shaft_hz, bearing, config)
    fs, shaft_hz = float(fs), float(shaft_hz)
    n = signal.size
    duration = n / fs
    signal = signal - mean  # a copy of the caller's window, tapered in place below
    features = time_features(signal, centred=True)
    signal *= end_taper(n)
    tapered = sfft.rfft(signal)
    f_top = highest_tested_hz(orders, shaft_hz, config.n_harmonics)
    if config.prewhiten:
        searched = band_bins(config.band_hz or wide_band_hz(f_top, fs), n, fs)
        envelope_input = whiten(tapered, *searched)
    else:
        envelope_input = tapered

    candidates = _candidate_bands(envelope_input, fs, n, f_top, config)
    bins = [band_bins(band, n, fs) for band, _, _ in candidates]
    ses_top_hz = 1.25 * f_top + shaft_hz
    ses = squared_envelope_spectra(envelope_input, bins, duration, 1.3 * ses_top_hz)
    evidence = scan(
        ses, _families(orders, shaft_hz, config.n_harmonics), shaft_hz, config.slip_fraction
    )
    evaluation = evaluate(evidence, competitors={"bpfo": "bpfi", "bpfi": "bpfo"})
    decision = evaluation.log_p[:, : len(DECISION_FAULTS)].min(axis=1)
    chosen = int(np.argmin(decision))
    n_tests = len(DECISION_FAULTS) * len(candidates)
    indicators = build_indicators(
        evidence,
        evaluation,
        chosen,
        config.false_alarm_probability,
        config.warning_probability,
        n_tests,
    )
    k1, k2 = bins[chosen]
    _, source, band_kurtosis = candidates[chosen]
    status, fault, confidence = _decide(indicators)

    features.update(time_features(band_passed_interior(tapered, k1, k2, n), prefix="band_"))

    magnitude = np.abs(tapered)
    kept = peak_bins(magnitude, config.spectrum_points)
    length = min(int(ses.lengths[chosen]), int(np.searchsorted(ses.frequency_hz, ses_top_hz)))
    dc = float(ses.dc[chosen])
    ses_amplitude = np.sqrt(ses.power[chosen, :length]) / dc if dc > 0 else np.zeros(length)
    ses_kept = peak_bins(ses_amplitude, config.spectrum_points)
    return Diagnosis(
        status=status,
        fault=fault,
        confidence=confidence,
        indicators=indicators,
        features=features,
        band_hz=(k1 * fs / n, k2 * fs / n),
        band_source=source,
        band_kurtosis=band_kurtosis,
        fault_frequencies_hz=orders.frequencies_hz(shaft_hz),
        spectrum=Spectrum(kept * (fs / n), magnitude[kept] * (2.0 / (n * taper_gain(n)))),
        envelope_spectrum=Spectrum(ses.frequency_hz[ses_kept], ses_amplitude[ses_kept]),
        fs=fs,
        n_samples=n,
        config=config,
    )


def _candidate_bands(
    envelope_input: np.ndarray, fs: float, n: int, f_top: float, config: DetectionConfig
) -> list[tuple[tuple[float, float], BandSource, float]]:
    """(band, source, kurtosis) of the demodulation bands to try, as ``diagnose`` describes."""
    if config.band_hz is not None:
        return [(config.band_hz, "fixed", math.nan)]
    wide: tuple[tuple[float, float], BandSource, float]
    wide = (wide_band_hz(f_top, fs), "wide", math.nan)
    kurtogram = fast_kurtogram(
        envelope_input,
        fs,
        n,
        min_width_hz=config.min_band_factor * f_top,
        min_low_hz=f_top,
        max_level=config.max_kurtogram_level,
    )
    if kurtogram is None:
        return [wide]
    ranked = kurtogram.ranked[: config.kurtogram_bands]
    return [(band, "kurtogram", kurt) for _, band, kurt in ranked] + [wide]


@functools.lru_cache(maxsize=64)
def _families(orders: FaultOrders, shaft_hz: float, n_harmonics: int) -> tuple[LineFamily, ...]:
    """Lines tested: harmonics of BPFO, FTF, BSF (to 2H: ball faults show 2 x BSF) and of
    BPFI with its +- shaft-rate sidebands (cached: windows at one speed share them)."""
    h = tuple(range(1, n_harmonics + 1))
    return (
        LineFamily("bpfo", orders.bpfo * shaft_hz, h, (0,)),
        LineFamily("bpfi", orders.bpfi * shaft_hz, h, (-1, 0, 1)),
        LineFamily("ftf", orders.ftf * shaft_hz, h, (0,)),
        LineFamily("bsf", orders.bsf * shaft_hz, tuple(range(1, 2 * len(h) + 1)), (0,)),
    )


def _decide(
    indicators: dict[str, Indicator],
) -> tuple[Literal["ok", "warning", "alarm"], Literal["none", "outer", "inner"], float]:
    # both thresholds carry the same corrections, so the larger score is the smaller p
    # (compared in the log domain: p itself underflows for very strong faults)
    name = max(DECISION_FAULTS, key=lambda k: indicators[k].score - indicators[k].threshold)
    best = indicators[name]
    fault: Literal["outer", "inner"] = "outer" if name == "bpfo" else "inner"
    if best.score > best.threshold:
        return "alarm", fault, 1.0 - best.p_value
    if best.score > best.warning_threshold:
        return "warning", fault, 1.0 - best.p_value
    return "ok", "none", best.p_value
