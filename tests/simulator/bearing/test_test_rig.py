"""Defect signatures on the single-axlebox rig at 300 km/h (issue #5, proofs 2 and 3).

The envelope analysis is written here (FFT band-pass, analytic signal, squared envelope),
independent of ``backend.detection``.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy import signal

from simulator.bearing.defects import N_COLUMNS, Race, RacewayDefect, pack_defects
from simulator.bearing.geometry import TaperedRollerBearing, bpfo_hz, cage_ratio
from simulator.bearing.tapered_roller import pack_params
from simulator.bearing.test_rig import AxleboxRig, RigRun, random_vertical_load_n, run_rig

BEARING = TaperedRollerBearing()
RIG = AxleboxRig()
SHAFT_RATE_RAD_S = 300 / 3.6 / 0.46
FR_HZ = SHAFT_RATE_RAD_S / (2 * math.pi)
STATIC_LOAD_N = np.array([0.0, 0.0, 60e3])
EXCITATION_RMS_N = 700.0  # stand-in for the wheel–rail excitation
DURATION_S = 0.5
SETTLE_S = 0.05
WIDTHS_M = (0.4e-3, 0.6e-3, 1.0e-3)
ENVELOPE_BAND_HZ = (1000.0, 10000.0)
RIG_FS = 25600.0


def pass_rate_hz(race: Race, slip: float) -> float:
    """Rollers passing a point of the race per second when the cage lags by ``slip``."""
    z, rho = BEARING.rollers_per_row, cage_ratio(BEARING)
    cage_hz = rho * (1.0 - slip) * FR_HZ
    return z * cage_hz if race is Race.OUTER else z * (FR_HZ - cage_hz)


def pass_rate_range_hz(race: Race) -> tuple[float, float]:
    rates = sorted(pass_rate_hz(race, s) for s in (BEARING.slip_min, BEARING.slip_max))
    return rates[0], rates[1]


def squared_envelope(x: np.ndarray, fs: float, band_hz: tuple[float, float]) -> np.ndarray:
    """|analytic signal of x band-passed to band_hz|², by one FFT mask."""
    spectrum = np.fft.fft(x - x.mean())
    freqs = np.fft.fftfreq(x.size, 1.0 / fs)
    analytic = np.where((freqs >= band_hz[0]) & (freqs <= band_hz[1]), 2.0 * spectrum, 0.0)
    return np.abs(np.fft.ifft(analytic)) ** 2


def squared_envelope_spectrum(x: np.ndarray, fs: float) -> tuple[np.ndarray, np.ndarray]:
    envelope = squared_envelope(x, fs, ENVELOPE_BAND_HZ)
    envelope -= envelope.mean()
    power = np.abs(np.fft.rfft(envelope * np.hanning(envelope.size))) ** 2
    return np.fft.rfftfreq(envelope.size, 1.0 / fs), power


def vertical(run: RigRun) -> np.ndarray:
    return run.axlebox_accel_m_s2[int(SETTLE_S * run.sample_rate_hz) :, 2]


def kurtosis(x: np.ndarray) -> float:
    centred = x - x.mean()
    return float(np.mean(centred**4) / np.mean(centred**2) ** 2)


@pytest.fixture(scope="module")
def runs() -> dict[tuple[str, float], RigRun]:
    params = pack_params(BEARING)
    n_steps = int(DURATION_S / RIG.time_step_s)
    excitation = random_vertical_load_n(n_steps, RIG.time_step_s, EXCITATION_RMS_N, seed=0)
    cases: dict[tuple[str, float], np.ndarray] = {("healthy", 0.0): np.zeros((0, N_COLUMNS))}
    for race in Race:
        for width in WIDTHS_M:
            cases[(race.name, width)] = pack_defects([RacewayDefect(race, width)])
    return {
        key: run_rig(RIG, params, defects, STATIC_LOAD_N, excitation, SHAFT_RATE_RAD_S)
        for key, defects in cases.items()
    }


def impact_period_s(run: RigRun, race: Race) -> tuple[float, np.ndarray, np.ndarray]:
    """Mean time between impacts, from a line fitted to the impact times against pass number.

    Impacts are the peaks of the squared envelope; the pass number of each one counts the
    nominal periods since the previous one, so impacts missed outside the load zone do not
    break the count. Returns (period, impact times, impact heights).
    """
    fs = run.sample_rate_hz
    envelope = squared_envelope(vertical(run), fs, ENVELOPE_BAND_HZ)
    nominal_s = 1.0 / pass_rate_hz(race, 0.015)
    peaks, props = signal.find_peaks(
        envelope, distance=int(0.6 * nominal_s * fs), height=0.2 * envelope.max()
    )
    times = peaks / fs
    passes = np.concatenate(([0], np.cumsum(np.rint(np.diff(times) / nominal_s))))
    assert np.all(np.abs(np.diff(times) / nominal_s - np.diff(passes)) < 0.15)
    period = np.polyfit(passes, times, 1)[0]
    return float(period), times + SETTLE_S, props["peak_heights"]


@pytest.mark.parametrize("race", list(Race))
@pytest.mark.parametrize("width_m", [0.6e-3, 1.0e-3])
def test_impacts_repeat_at_the_fault_period_within_the_slip(
    race: Race, width_m: float, runs
) -> None:
    period, times, _ = impact_period_s(runs[(race.name, width_m)], race)
    low_hz, high_hz = pass_rate_range_hz(race)
    assert times.size > 30
    assert 1.0 / high_hz * 0.998 < period < 1.0 / low_hz * 1.002


def test_outer_race_impacts_come_every_pass_inner_race_ones_in_the_load_zone(runs) -> None:
    _, outer_times, _ = impact_period_s(runs[("OUTER", 1.0e-3)], Race.OUTER)
    _, inner_times, _ = impact_period_s(runs[("INNER", 1.0e-3)], Race.INNER)
    span_s = DURATION_S - SETTLE_S
    assert outer_times.size > 0.95 * span_s * pass_rate_hz(Race.OUTER, 0.02)
    assert inner_times.size < 0.7 * span_s * pass_rate_hz(Race.INNER, 0.01)


def test_inner_race_bursts_peak_when_the_defect_crosses_the_load_zone(runs) -> None:
    _, times, heights = impact_period_s(runs[("INNER", 1.0e-3)], Race.INNER)
    defect_azimuth = np.angle(np.exp(1j * SHAFT_RATE_RAD_S * times))  # ψd0 = 0: top of the box
    weighted = np.sum(heights * np.cos(defect_azimuth)) / np.sum(heights)
    assert weighted > 0.7


def spectrum_peak_ratio(freqs, power, lo_hz: float, hi_hz: float) -> float:
    """Largest line in [lo, hi] over the median level of 20–1500 Hz."""
    background = np.median(power[(freqs > 20) & (freqs < 1500)])
    window = (freqs >= lo_hz) & (freqs <= hi_hz)
    return float(power[window].max() / background)


@pytest.mark.parametrize("race", list(Race))
@pytest.mark.parametrize("width_m", WIDTHS_M)
def test_envelope_spectrum_shows_the_fault_frequency_and_harmonics(
    race: Race, width_m: float, runs
) -> None:
    """Lines at 1, 2, 3 × the fault frequency stand out of the background and exceed the
    healthy bearing's (whose varying compliance alone makes a small line at BPFO)."""
    freqs, power = squared_envelope_spectrum(vertical(runs[(race.name, width_m)]), RIG_FS)
    _, healthy = squared_envelope_spectrum(vertical(runs[("healthy", 0.0)]), RIG_FS)
    background = np.median(power[(freqs > 20) & (freqs < 1500)])
    low_hz, high_hz = pass_rate_range_hz(race)
    resolution = freqs[1]
    for harmonic in (1, 2, 3):
        window = (freqs >= harmonic * low_hz - resolution) & (
            freqs <= harmonic * high_hz + resolution
        )
        line = power[window].max()
        assert line > 5 * background, f"harmonic {harmonic}"
        assert line > 2 * healthy[window].max(), f"harmonic {harmonic}"


def test_inner_race_spectrum_is_modulated_at_the_shaft_rate_and_the_outer_is_not(runs) -> None:
    ratios = {}
    for race in Race:
        freqs, power = squared_envelope_spectrum(vertical(runs[(race.name, 1.0e-3)]), RIG_FS)
        low_hz, high_hz = pass_rate_range_hz(race)
        shaft = spectrum_peak_ratio(freqs, power, FR_HZ - 3, FR_HZ + 3)
        fault = spectrum_peak_ratio(freqs, power, low_hz - 3, high_hz + 3)
        lower = spectrum_peak_ratio(freqs, power, low_hz - FR_HZ - 3, high_hz - FR_HZ + 3)
        upper = spectrum_peak_ratio(freqs, power, low_hz + FR_HZ - 3, high_hz + FR_HZ + 3)
        ratios[race] = (shaft / fault, lower, upper)
    inner_shaft, inner_lower, inner_upper = ratios[Race.INNER]
    assert inner_shaft > 0.1 and inner_lower > 30 and inner_upper > 30
    assert ratios[Race.OUTER][0] < 0.01 * inner_shaft


@pytest.mark.parametrize("race", list(Race))
def test_rms_and_kurtosis_grow_with_defect_size(race: Race, runs) -> None:
    keys = [("healthy", 0.0)] + [(race.name, w) for w in WIDTHS_M]
    rms = [float(np.sqrt(np.mean(vertical(runs[k]) ** 2))) for k in keys]
    kurt = [kurtosis(vertical(runs[k])) for k in keys]
    assert all(a < b for a, b in itertools.pairwise(rms)), rms
    assert all(a < b for a, b in itertools.pairwise(kurt)), kurt
    assert 1.0 < rms[0] < 5.0  # same order as the excitation alone gives


def test_static_rig_carries_the_load_through_the_bearing() -> None:
    params = pack_params(BEARING)
    n_steps = int(0.2 / RIG.time_step_s)
    run = run_rig(
        RIG,
        params,
        np.zeros((0, N_COLUMNS)),
        STATIC_LOAD_N,
        np.zeros((n_steps, 3)),
        SHAFT_RATE_RAD_S,
    )
    mean_force = run.bearing_force_n.mean(axis=0)
    assert mean_force[2] == pytest.approx(STATIC_LOAD_N[2], rel=0.005)
    # without excitation a healthy bearing only vibrates at the roller-passing rate: the
    # stiffness varies as the rollers pass the load zone (the two rows half a pitch apart)
    accel = run.axlebox_accel_m_s2[1000:, 2]
    spectrum = np.abs(np.fft.rfft(accel - accel.mean()))
    line_hz = np.fft.rfftfreq(accel.size, 1 / RIG_FS)[np.argmax(spectrum)]
    harmonic = line_hz / bpfo_hz(BEARING, FR_HZ)
    assert round(harmonic) >= 1
    assert harmonic == pytest.approx(round(harmonic), rel=0.03)


def test_bad_load_arrays_are_refused() -> None:
    params = pack_params(BEARING)
    with pytest.raises(ValueError):
        run_rig(RIG, params, np.zeros((0, N_COLUMNS)), np.zeros(2), np.zeros((100, 3)), 1.0)
    with pytest.raises(ValueError):
        run_rig(RIG, params, np.zeros((0, N_COLUMNS)), STATIC_LOAD_N, np.zeros((10, 3)), 1.0)
