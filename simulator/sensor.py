"""The virtual accelerometer's anti-alias filter: a linear-phase FIR, decimating.

The model is integrated at fs·D (D = ``steps_per_sample``); before keeping every D-th
sample the channels pass a Kaiser-window low-pass FIR (scipy ``kaiserord``/``firwin``) with
its passband edge at ``passband_fraction``·fs (the sensor's bandwidth) and
≥ ``stopband_attenuation_db`` from 1.25 × that edge or fs/2 (the output Nyquist frequency),
whichever is lower, up. Linear phase keeps the shape of impacts; the group delay
(n_taps − 1)/2 raw steps is subtracted from the window time stamps.
"""

from __future__ import annotations

import numpy as np
import scipy.signal

from simulator.parameters import SensorParameters

STOP_EDGE_PER_BANDWIDTH = 1.25


def time_step_s(sensor: SensorParameters) -> float:
    """Δt of the integration: 1/(fs·D)."""
    return 1.0 / (sensor.sample_rate_hz * sensor.steps_per_sample)


def anti_alias_taps(sensor: SensorParameters) -> np.ndarray:
    """FIR taps at the integration rate: odd length, symmetric (the integrator folds them),
    unit DC gain."""
    if sensor.steps_per_sample < 1:
        raise ValueError(f"steps_per_sample must be >= 1, got {sensor.steps_per_sample}")
    if not 0.05 <= sensor.passband_fraction < 0.5:
        raise ValueError(
            f"passband_fraction must lie in [0.05, 0.5), got {sensor.passband_fraction}"
        )
    fs_raw = sensor.sample_rate_hz * sensor.steps_per_sample
    if sensor.steps_per_sample == 1:
        return np.ones(1)
    edge_pass = sensor.passband_fraction * sensor.sample_rate_hz
    edge_stop = min(0.5 * sensor.sample_rate_hz, STOP_EDGE_PER_BANDWIDTH * edge_pass)
    width = (edge_stop - edge_pass) / (0.5 * fs_raw)
    n_taps, beta = scipy.signal.kaiserord(sensor.stopband_attenuation_db, width)
    n_taps |= 1
    taps = scipy.signal.firwin(
        n_taps, 0.5 * (edge_pass + edge_stop), window=("kaiser", beta), fs=fs_raw
    )
    return taps / taps.sum()


def group_delay_s(sensor: SensorParameters) -> float:
    """Delay of the FIR output behind its input, s."""
    return (len(anti_alias_taps(sensor)) - 1) / 2 * time_step_s(sensor)
