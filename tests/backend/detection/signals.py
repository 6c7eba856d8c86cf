"""Synthetic test signals: the localized-defect model of McFadden & Smith / Randall & Antoni."""

from __future__ import annotations

import numpy as np


def defect_signal(
    fs: float,
    duration_s: float,
    fault_hz: float,
    shaft_hz: float,
    snr_db: float,
    inner: bool = False,
    resonance_hz: float = 4000.0,
    damping: float = 0.05,
    jitter: float = 0.01,
    mesh_hz: float = 870.0,
    mesh_to_impulse: float = 3.0,
    seed: int = 0,
) -> np.ndarray:
    """Impacts at the fault period with ``jitter`` (relative std of the period) ringing a
    resonance of ``resonance_hz`` (damping ratio ``damping``), amplitude-modulated at the shaft
    rate for an inner race, plus a gear-mesh tone (``mesh_to_impulse`` times the impulse train
    RMS) and white Gaussian noise at ``snr_db`` = 10 log10(P_impulses / P_noise)."""
    rng = np.random.default_rng(seed)
    n = int(fs * duration_s)
    t = np.arange(n) / fs
    periods = (1 + jitter * rng.standard_normal(int(duration_s * fault_hz) + 2)) / fault_hz
    times = np.cumsum(periods) - periods[0] * rng.uniform()
    times = times[(times >= 0) & (times < duration_s)]
    impulses = np.zeros(n)
    amplitude = 1 + 0.8 * np.cos(2 * np.pi * shaft_hz * times) if inner else np.ones(times.size)
    impulses[(times * fs).astype(int)] = amplitude
    k = np.arange(int(fs * 8 / (damping * 2 * np.pi * resonance_hz)))
    wn = 2 * np.pi * resonance_hz
    ring = np.exp(-damping * wn * k / fs) * np.sin(wn * np.sqrt(1 - damping**2) * k / fs)
    x = np.convolve(impulses, ring)[:n]
    power = float(np.mean(x * x))
    mesh = mesh_to_impulse * np.sqrt(2 * power) * np.sin(2 * np.pi * mesh_hz * t)
    noise = rng.standard_normal(n) * np.sqrt(power / 10 ** (snr_db / 10))
    return x + mesh + noise


def coloured_noise(fs: float, duration_s: float, seed: int) -> np.ndarray:
    """Gaussian noise shaped by two resonances and a 1/f tilt, plus shaft and mesh tones."""
    rng = np.random.default_rng(seed)
    n = int(fs * duration_s)
    spectrum = np.fft.rfft(rng.standard_normal(n))
    f = np.fft.rfftfreq(n, 1 / fs)
    shape = 1 / np.sqrt(1 + f / 200.0)
    for centre, q in ((3000.0, 8.0), (7500.0, 15.0)):
        shape = shape + 3 / (1 + (q * (f / centre - centre / np.maximum(f, 1))) ** 2)
    x = np.fft.irfft(spectrum * shape, n)
    t = np.arange(n) / fs
    tones = sum(0.5 * np.std(x) * np.sin(2 * np.pi * k * 28.8 * t + k) for k in (1, 2, 3))
    return x + tones + 2 * np.std(x) * np.sin(2 * np.pi * 29 * 28.8 / 2.8 * t)
