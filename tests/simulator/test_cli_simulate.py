"""`axlewatch simulate`: a real run to .npz (and .png), and clear errors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from axlewatch.cli import main


def test_simulate_writes_signals_and_plot(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "run.npz"
    code = main(
        ["simulate", "healthy-300kmh-fra6", "--duration", "0.04", "--out", str(out), "--plot"]
    )
    assert code == 0
    data = np.load(out)
    n = data["time_s"].size
    assert n == 1024
    for key in ("accel_vertical", "accel_lateral", "accel_longitudinal", "wheel_rail_vertical_n"):
        assert data[key].shape == (8, n)
    assert data["speed_kmh"].shape == (n,)
    assert float(data["fs_hz"]) == 25_600.0
    assert str(data["axlebox_names"][0]) == "W1-L"
    assert 'name = "healthy-300kmh-fra6"' in str(data["scenario_toml"])
    assert np.std(data["accel_vertical"]) > 0.1
    assert out.with_suffix(".png").stat().st_size > 10_000
    assert "real time" in capsys.readouterr().err  # the progress bar


def test_bad_scenario_fails_with_a_message(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    code = main(["simulate", "no-such", "--out", str(tmp_path / "x.npz")])
    assert code == 2
    assert "healthy-300kmh-fra6" in capsys.readouterr().err


def test_bad_output_suffix_is_rejected(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    code = main(["simulate", "smooth-300kmh", "--out", str(tmp_path / "x.csv")])
    assert code == 2
    assert ".npz" in capsys.readouterr().err


def test_simulate_a_defect_scenario_records_its_truth(tmp_path: Path) -> None:
    out = tmp_path / "outer.npz"
    code = main(["simulate", "outer-1mm-300kmh-fra6", "--duration", "0.1", "--out", str(out)])
    assert code == 0
    data = np.load(out)
    truth = json.loads(str(data["truth_json"]))
    assert truth["W1-L"] == [
        {"race": "outer", "width_m": 0.001, "depth_m": 0.001, "angle_rad": 0.0, "row": 0}
    ]
    assert all(truth[name] == [] for name in truth if name != "W1-L")
