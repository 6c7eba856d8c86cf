"""The float32 codec of stored samples and spectra: exact round trip, real compression, and
the blobs of the first format still decode."""

from __future__ import annotations

import zlib

import numpy as np
import pytest

from backend.services.codec import PLANES, decode_float32, encode_float32


def values_of(n: int) -> np.ndarray:
    values = np.random.default_rng(n).normal(0, 3, n).astype("<f4")
    values[: min(n, 3)] = [np.float32(1e-38), np.float32(-0.0), np.float32(3.4e38)][: min(n, 3)]
    return values


@pytest.mark.parametrize("coded", [1, 2, 3, 4])
@pytest.mark.parametrize("n", [0, 1, 7, 25_600])
def test_round_trip_is_exact(n: int, coded: int) -> None:
    values = values_of(n)
    decoded = decode_float32(encode_float32(values, coded))
    assert decoded.dtype == np.dtype("<f4")
    np.testing.assert_array_equal(decoded.view(np.uint32), values.view(np.uint32))


def test_blobs_of_the_first_format_decode() -> None:
    """The first format: all four byte planes in one Huffman-coded zlib stream."""
    values = values_of(25_600)
    planes = values.view(np.uint8).reshape(-1, 4).T.tobytes()
    compressor = zlib.compressobj(1, zlib.DEFLATED, zlib.MAX_WBITS, 8, zlib.Z_HUFFMAN_ONLY)
    blob = compressor.compress(planes) + compressor.flush()
    np.testing.assert_array_equal(decode_float32(blob).view(np.uint32), values.view(np.uint32))


def test_measured_like_signals_get_smaller() -> None:
    noise = np.random.default_rng(0).normal(0, 1, 25_600).astype("<f4")
    assert len(encode_float32(noise)) < 0.86 * noise.nbytes
    grid = np.arange(2048, dtype="<f4") * 6.25
    assert len(encode_float32(grid, coded=PLANES)) < 0.75 * grid.nbytes


def test_bad_arguments_and_truncated_blobs_are_refused() -> None:
    with pytest.raises(ValueError, match="coded planes"):
        encode_float32(np.zeros(4, dtype="<f4"), coded=0)
    blob = encode_float32(values_of(1000))
    with pytest.raises((ValueError, zlib.error)):
        decode_float32(blob[:10])
