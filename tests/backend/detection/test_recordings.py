"""Reading one channel from .mat (with struct fields), .npy, .csv and .wav files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.io
import scipy.io.wavfile

from backend.detection import DetectionError
from backend.detection.recordings import load_recording

SIGNAL = np.sin(np.arange(1000) / 7.0)


def test_mat_variable_and_struct_field_with_its_sample_rate(tmp_path: Path) -> None:
    path = tmp_path / "r.mat"
    scipy.io.savemat(path, {"X1_DE": SIGNAL[:, None], "bearing": {"gs": SIGNAL, "sr": 48828.0}})
    assert np.allclose(load_recording(path, "X1_DE").signal, SIGNAL)
    struct = load_recording(path, "bearing.gs")
    assert np.allclose(struct.signal, SIGNAL) and struct.fs == 48828.0
    with pytest.raises(DetectionError, match="choose one"):
        load_recording(path)
    with pytest.raises(DetectionError, match="no variable 'nope'"):
        load_recording(path, "nope")


def test_npy_and_csv_columns(tmp_path: Path) -> None:
    table = np.column_stack([np.arange(1000) / 1e3, SIGNAL])
    np.save(tmp_path / "r.npy", table)
    assert np.allclose(load_recording(tmp_path / "r.npy", "1").signal, SIGNAL)
    np.savetxt(tmp_path / "r.csv", table, delimiter=",", header="time,accel", comments="")
    assert np.allclose(load_recording(tmp_path / "r.csv", "accel").signal, SIGNAL)
    with pytest.raises(DetectionError, match="--column"):
        load_recording(tmp_path / "r.csv")
    np.save(tmp_path / "one.npy", SIGNAL)
    assert load_recording(tmp_path / "one.npy").signal.size == 1000


def test_wav_gives_its_rate_and_scales_integers(tmp_path: Path) -> None:
    path = tmp_path / "r.wav"
    scipy.io.wavfile.write(path, 25600, (SIGNAL * 32767).astype(np.int16))
    recording = load_recording(path)
    assert recording.fs == 25600 and np.allclose(recording.signal, SIGNAL, atol=1e-4)


def test_unknown_type_and_missing_file(tmp_path: Path) -> None:
    (tmp_path / "r.txt").write_text("1\n2\n")
    with pytest.raises(DetectionError, match="unsupported"):
        load_recording(tmp_path / "r.txt")
    with pytest.raises(DetectionError, match="no such file"):
        load_recording(tmp_path / "absent.mat")
