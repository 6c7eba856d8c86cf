"""Read one vibration channel from a recording file: .mat (v5), .npy, .csv or .wav."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import scipy.io
import scipy.io.wavfile

from backend.detection.errors import DetectionError

SUFFIXES = (".mat", ".npy", ".csv", ".wav")
SAMPLE_RATE_FIELDS = ("sr", "fs", "sample_rate", "sampling_rate")


@dataclass(frozen=True)
class Recording:
    """One channel: samples, the sample rate if the file states it (Hz), and what was read."""

    signal: np.ndarray
    fs: float | None
    channel: str


def load_recording(path: str | Path, channel: str | None = None) -> Recording:
    """Read ``channel`` of the file at ``path``.

    ``channel`` is a variable name for .mat (``struct.field`` reaches into structs, e.g.
    ``bearing.gs``), a column name or 0-based index for .csv and .npy, a channel index for
    .wav. Without it the file must hold exactly one candidate signal.
    """
    path = Path(path)
    if not path.is_file():
        raise DetectionError(f"no such file: {path}")
    suffix = path.suffix.lower()
    if suffix == ".mat":
        return _load_mat(path, channel)
    if suffix == ".npy":
        return _from_table(np.load(path, allow_pickle=False), None, channel, None)
    if suffix == ".csv":
        return _load_csv(path, channel)
    if suffix == ".wav":
        fs, data = scipy.io.wavfile.read(path)
        if np.issubdtype(data.dtype, np.integer):
            data = data / float(np.iinfo(data.dtype).max)
        return _from_table(data, None, channel, float(fs))
    raise DetectionError(f"unsupported file type {suffix!r}; use one of {', '.join(SUFFIXES)}")


def _signal(value: Any, name: str) -> np.ndarray:
    array = np.asarray(value)
    if array.dtype.kind not in "iuf" or array.size < 2 or array.squeeze().ndim != 1:
        raise DetectionError(f"{name} is not a one-dimensional numeric signal")
    return array.astype(float).ravel()


def _candidates(mat: dict[str, Any]) -> list[str]:
    out = []
    for key, value in mat.items():
        if key.startswith("__"):
            continue
        array = np.asarray(value)
        if array.dtype.kind in "iuf" and array.size > 1 and array.squeeze().ndim == 1:
            out.append(key)
        elif array.dtype.names:
            out.extend(f"{key}.{field}" for field in array.dtype.names)
    return out


def _load_mat(path: Path, channel: str | None) -> Recording:
    try:
        mat = scipy.io.loadmat(path)
    except (ValueError, NotImplementedError, OSError) as exc:
        raise DetectionError(f"cannot read {path} as a MATLAB v5 file: {exc}") from exc
    names = _candidates(mat)
    if channel is None:
        signals = [n for n in names if _is_signal(mat, n)]
        if len(signals) != 1:
            raise DetectionError(
                f"{path.name} holds {len(signals)} candidate signals ({', '.join(signals)}); "
                "choose one with --variable"
            )
        channel = signals[0]
    head, _, field = channel.partition(".")
    if head not in mat:
        raise DetectionError(f"no variable {head!r} in {path.name}; it holds {', '.join(names)}")
    fs = None
    value = mat[head]
    if field:
        if not value.dtype.names or field not in value.dtype.names:
            raise DetectionError(f"{head!r} in {path.name} has no field {field!r}")
        struct = value[0, 0]
        for name in SAMPLE_RATE_FIELDS:
            if name in value.dtype.names and np.asarray(struct[name]).size == 1:
                fs = float(np.asarray(struct[name]).ravel()[0])
        value = struct[field]
    return Recording(_signal(value, f"{channel!r} in {path.name}"), fs, channel)


def _is_signal(mat: dict[str, Any], name: str) -> bool:
    head, _, field = name.partition(".")
    value = mat[head][0, 0][field] if field else mat[head]
    array = np.asarray(value)
    return array.dtype.kind in "iuf" and array.size >= 256 and array.squeeze().ndim == 1


def _load_csv(path: Path, channel: str | None) -> Recording:
    with path.open() as handle:
        first = handle.readline()
    delimiter = ";" if first.count(";") > first.count(",") else ","
    cells = [c.strip() for c in first.split(delimiter)]
    header = None
    try:
        [float(c) for c in cells]
    except ValueError:
        header = cells
    try:
        data = np.loadtxt(path, delimiter=delimiter, skiprows=1 if header else 0, ndmin=2)
    except ValueError as exc:
        raise DetectionError(f"cannot read {path.name} as numeric CSV: {exc}") from exc
    return _from_table(data, header, channel, None)


def _from_table(
    data: np.ndarray, header: list[str] | None, channel: str | None, fs: float | None
) -> Recording:
    data = np.asarray(data)
    if data.ndim == 1 or (data.ndim == 2 and data.shape[1] == 1):
        if channel not in (None, "0") and not (header and channel in header):
            raise DetectionError(f"the file has a single column; no column {channel!r}")
        return Recording(_signal(data, "the data"), fs, header[0] if header else "0")
    if data.ndim != 2:
        raise DetectionError(f"expected a 1-D or 2-D array, got shape {data.shape}")
    if channel is None:
        raise DetectionError(
            f"the file has {data.shape[1]} columns"
            + (f" ({', '.join(header)})" if header else "")
            + "; choose one with --column"
        )
    if header and channel in header:
        index = header.index(channel)
    else:
        try:
            index = int(channel)
        except ValueError:
            raise DetectionError(
                f"no column {channel!r}; columns: {header or data.shape[1]}"
            ) from None
        if not 0 <= index < data.shape[1]:
            raise DetectionError(f"column {index} out of range (0..{data.shape[1] - 1})")
    name = header[index] if header else str(index)
    return Recording(_signal(data[:, index], f"column {name}"), fs, name)
