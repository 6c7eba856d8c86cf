"""The float32 codec of stored samples and spectra: exact round trip, real compression."""

from __future__ import annotations

import numpy as np
import pytest

from backend.services.codec import decode_float32, encode_float32


@pytest.mark.parametrize("n", [0, 1, 7, 25_600])
def test_round_trip_is_exact(n: int) -> None:
    values = np.random.default_rng(n).normal(0, 3, n).astype("<f4")
    values[: min(n, 3)] = [np.float32(1e-38), np.float32(-0.0), np.float32(3.4e38)][: min(n, 3)]
    decoded = decode_float32(encode_float32(values))
    assert decoded.dtype == np.dtype("<f4")
    np.testing.assert_array_equal(decoded.view(np.uint32), values.view(np.uint32))


def test_measured_like_signals_get_smaller() -> None:
    noise = np.random.default_rng(0).normal(0, 1, 25_600).astype("<f4")
    assert len(encode_float32(noise)) < 0.9 * noise.nbytes
    grid = np.arange(2048, dtype="<f4") * 6.25
    assert len(encode_float32(grid)) < 0.8 * grid.nbytes
