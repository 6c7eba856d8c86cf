"""Compact storage of float32 arrays: byte-shuffled (one plane per byte of the float) then
zlib-compressed, which compresses measured signals far better than zlib on raw floats."""

from __future__ import annotations

import zlib

import numpy as np

FLOAT32_LE = np.dtype("<f4")


def encode_float32(values: np.ndarray) -> bytes:
    """Little-endian float32 ``values``, byte-shuffled and zlib-compressed (level 1)."""
    array = np.ascontiguousarray(values, dtype=FLOAT32_LE)
    shuffled = array.view(np.uint8).reshape(-1, 4).T.copy()
    return zlib.compress(shuffled.tobytes(), 1)


def decode_float32(data: bytes) -> np.ndarray:
    """Inverse of :func:`encode_float32`."""
    planes = np.frombuffer(zlib.decompress(data), dtype=np.uint8).reshape(4, -1)
    return planes.T.copy().view(FLOAT32_LE).ravel()
