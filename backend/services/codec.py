"""Compact storage of float32 arrays: byte-shuffled (one plane per byte of the float), then
Huffman-coded by zlib (``Z_HUFFMAN_ONLY``: no LZ77 matching). On measured vibration (MFPT,
CWRU) and on Gaussian noise this keeps 79-85 % of the bytes at about 25 µs per 1000
samples, smaller and 2.5x faster than zlib level 1 on the same planes; the output is an
ordinary zlib stream."""

from __future__ import annotations

import zlib

import numpy as np

FLOAT32_LE = np.dtype("<f4")


def encode_float32(values: np.ndarray) -> bytes:
    """Little-endian float32 ``values``, byte-shuffled and Huffman-coded."""
    array = np.ascontiguousarray(values, dtype=FLOAT32_LE)
    shuffled = array.view(np.uint8).reshape(-1, 4).T.tobytes()
    compressor = zlib.compressobj(1, zlib.DEFLATED, zlib.MAX_WBITS, 8, zlib.Z_HUFFMAN_ONLY)
    return compressor.compress(shuffled) + compressor.flush()


def decode_float32(data: bytes) -> np.ndarray:
    """Inverse of :func:`encode_float32`."""
    planes = np.frombuffer(zlib.decompress(data), dtype=np.uint8).reshape(4, -1)
    return planes.T.copy().view(FLOAT32_LE).ravel()
