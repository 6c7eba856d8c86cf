"""Compact, lossless storage of float32 arrays, split into byte planes (plane ``i`` holds byte
``i`` of every little-endian float).

A blob is a zlib stream of the top ``coded`` planes, Huffman-coded (``Z_HUFFMAN_ONLY``: no
LZ77 matching), followed by the remaining low planes as they are; decoding puts the raw
planes first and the coded ones after them. Of measured vibration (MFPT, CWRU) and Gaussian
noise only the top plane (sign and the high exponent bits, ~2.6 bits of entropy) shrinks:
the three mantissa planes hold 7.5-8 bits per byte, where Huffman coding only costs time.
Coding the top plane alone keeps 83-84 % of the bytes at about 6 µs per 1000 samples, the
size of coding all four at a quarter of the time. Frequency axes (grids of few mantissa
bits) shrink in every plane, but only by 15 % more when coded whole (5.0 instead of 5.9 kB for
a stored spectrum's 1 828 frequencies) at 3.4 times the time (57 instead of 17 µs), so the
ingestion codes their top plane only too. Blobs of all four planes coded (the first format,
and frequency axes until December 2026) decode by the same rule.
"""

from __future__ import annotations

import zlib

import numpy as np

FLOAT32_LE = np.dtype("<f4")
PLANES = 4
SIGNAL_PLANES = 1  # measured signals and amplitudes: only the sign/exponent plane is coded


def encode_float32(values: np.ndarray, coded: int = SIGNAL_PLANES) -> bytes:
    """Little-endian float32 ``values``: the top ``coded`` byte planes Huffman-coded (1-4),
    the others raw."""
    if not 1 <= coded <= PLANES:
        raise ValueError(f"coded planes must be within 1..{PLANES}, got {coded}")
    array = np.ascontiguousarray(values, dtype=FLOAT32_LE).ravel()
    planes = array.view(np.uint8).reshape(-1, PLANES).T
    compressor = zlib.compressobj(1, zlib.DEFLATED, zlib.MAX_WBITS, 8, zlib.Z_HUFFMAN_ONLY)
    head = compressor.compress(planes[PLANES - coded :].tobytes()) + compressor.flush()
    return head + planes[: PLANES - coded].tobytes()


def decode_float32(data: bytes) -> np.ndarray:
    """Inverse of :func:`encode_float32` (whatever the number of coded planes)."""
    decompressor = zlib.decompressobj()
    coded = decompressor.decompress(data)
    if not decompressor.eof:
        raise ValueError("truncated float32 blob")
    planes = np.frombuffer(decompressor.unused_data + coded, dtype=np.uint8)
    return planes.reshape(PLANES, -1).T.copy().view(FLOAT32_LE).ravel()
