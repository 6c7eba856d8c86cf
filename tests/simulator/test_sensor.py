"""The anti-alias filter: flat in the passband, ≥ 80 dB down from the output Nyquist up."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal

from simulator.parameters import SensorParameters
from simulator.sensor import anti_alias_taps, group_delay_s, time_step_s


def test_default_time_step_and_filter() -> None:
    sensor = SensorParameters()
    assert time_step_s(sensor) == pytest.approx(1 / 102_400)
    taps = anti_alias_taps(sensor)
    assert len(taps) % 2 == 1
    np.testing.assert_allclose(taps, taps[::-1])  # linear phase
    fs_raw = 102_400
    f, h = scipy.signal.freqz(taps, worN=2**15, fs=fs_raw)
    gain_db = 20 * np.log10(np.maximum(np.abs(h), 1e-12))
    passband = f <= 0.4 * sensor.sample_rate_hz
    stopband = f >= 0.5 * sensor.sample_rate_hz
    assert np.max(np.abs(gain_db[passband])) < 0.01
    assert np.max(gain_db[stopband]) < -79.0
    assert group_delay_s(sensor) == pytest.approx((len(taps) - 1) / 2 / fs_raw)


def test_bad_sensor_settings_are_rejected() -> None:
    with pytest.raises(ValueError, match="steps_per_sample"):
        anti_alias_taps(SensorParameters(steps_per_sample=0))
    with pytest.raises(ValueError, match="passband_fraction"):
        anti_alias_taps(SensorParameters(passband_fraction=0.6))
