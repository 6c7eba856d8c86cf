"""High-frequency background at the axlebox that the dynamic model does not resolve.

Above about 2 kHz the model is nearly silent: the wheelset is rigid, the rail modes stop
at 2.09 kHz, the contact filter removes the shorter roughness wavelengths and the raceways
are smooth. A real axlebox there carries rolling noise (wheel and axle flexural modes,
rail vibration above the pinned–pinned band) and the bearing's own surface noise, which
set the floor a small defect must rise above. This term stands in for it: Gaussian noise,
band-passed (4th-order Butterworth) from ``low_hz`` to the sensor's bandwidth, with RMS

    σ(v) = σ_ref·(v / v_ref)^p,  p = 1.5

(rolling noise's sound power grows with v³, i.e. 30·log10 v), independent per channel,
continuous from window to window (the filter state is kept), seeded. It is additive and
carries no information about the defects.
"""

from __future__ import annotations

import numpy as np
import scipy.signal

from simulator.parameters import BackgroundParameters, SensorParameters

FILTER_ORDER = 4
NYQUIST_MARGIN = 0.98


class Background:
    """Streaming generator of the background for ``n_channels`` channels."""

    def __init__(
        self,
        params: BackgroundParameters,
        sensor: SensorParameters,
        n_channels: int,
        rng: np.random.Generator,
    ) -> None:
        fs = sensor.sample_rate_hz
        high = min(sensor.passband_fraction * fs, NYQUIST_MARGIN * 0.5 * fs)
        if not params.low_hz < high:
            raise ValueError(
                f"background low_hz {params.low_hz} Hz must lie below the sensor bandwidth "
                f"{high:.0f} Hz"
            )
        self.params = params
        self._rng = rng
        self._sos = scipy.signal.butter(
            FILTER_ORDER, [params.low_hz, high], "bandpass", fs=fs, output="sos"
        )
        impulse = np.zeros(int(fs))
        impulse[0] = 1.0
        noise_gain = float(np.sqrt(np.sum(scipy.signal.sosfilt(self._sos, impulse) ** 2)))
        self._unit = 1.0 / noise_gain  # white-noise std giving a unit-RMS output
        self._state = np.zeros((self._sos.shape[0], n_channels, 2))
        self._n_channels = n_channels

    def samples_m_s2(self, speed_kmh: np.ndarray) -> np.ndarray:
        """(n_channels, n) background for samples at ``speed_kmh`` (n,), m/s²."""
        p = self.params
        # drawn time-major, so the stream does not depend on how it is cut into windows
        white = self._rng.normal(0.0, self._unit, (speed_kmh.size, self._n_channels)).T
        shaped, self._state = scipy.signal.sosfilt(self._sos, white, axis=1, zi=self._state)
        ratio = np.clip(speed_kmh, 0.0, None) / p.reference_speed_kmh
        return shaped * (p.rms_m_s2 * ratio**p.speed_exponent)
