"""Figure builders: pure functions of the API's JSON, checked on dicts shaped like docs/api.md."""

from __future__ import annotations

import numpy as np
import pytest

from dashboard import figures
from dashboard.theme import STATE_STYLES

BPFO_HZ = 81.1


def trend_point(i: int, status: str = "ok", bpfo: float = 1.0) -> dict:
    return {
        "window_id": f"w{i}",
        "recorded_at": f"2026-12-12T06:{i:02d}:00Z",
        "n_windows": 1,
        "speed_kmh": 300.0 + i,
        "shaft_hz": 28.8,
        "status": status,
        "fault": "none",
        "confidence": 0.9,
        "features": {"rms": 1.0 + i, "kurtosis": 3.0, "crest_factor": 4.0, "peak": 4.0},
        "indicators": {
            "bpfo": {"score": bpfo, "threshold": 30.0},
            "bpfi": {"score": 2.0, "threshold": 40.0},
        },
        "relative": None,
    }


def markers() -> list[dict]:
    found = []
    for name, f1 in (("BPFO", BPFO_HZ), ("BPFI", 118.0)):
        found += [{"name": name, "harmonic": h, "frequency_hz": h * f1} for h in (1, 2, 3)]
    found += [
        {"name": "BPFI-fr", "harmonic": 1, "frequency_hz": 118.0 - 25.0},
        {"name": "FTF", "harmonic": 1, "frequency_hz": 10.2},
        {"name": "shaft", "harmonic": 1, "frequency_hz": 25.0},
    ]
    return found


def test_minmax_decimation_keeps_every_impact_and_bounds_the_size() -> None:
    rng = np.random.default_rng(1)
    x = rng.normal(size=100_000)
    x[12_345], x[67_890] = 40.0, -35.0
    index, values = figures.minmax_decimate(x, 2000)
    assert values.size <= 2000
    assert np.all(np.diff(index) > 0)
    assert 40.0 in values and -35.0 in values
    assert values.max() == x.max() and values.min() == x.min()
    np.testing.assert_array_equal(values, x[index])


def test_minmax_decimation_returns_a_short_signal_whole_and_rejects_bad_sizes() -> None:
    x = np.arange(10.0)
    index, values = figures.minmax_decimate(x, 100)
    np.testing.assert_array_equal(index, np.arange(10))
    np.testing.assert_array_equal(values, x)
    with pytest.raises(ValueError, match="max_points"):
        figures.minmax_decimate(x, 1)


def test_waveform_time_axis_is_in_seconds() -> None:
    fig = figures.waveform_figure(1000.0, np.sin(np.arange(5000) / 10.0), max_points=500)
    x = np.asarray(fig.data[0].x)
    assert x.max() == pytest.approx(4.999, abs=0.01)
    assert "[s]" in fig.layout.xaxis.title.text and "m/s²" in fig.layout.yaxis.title.text


def test_envelope_markers_sit_at_their_frequencies_with_labels() -> None:
    f = np.linspace(0, 2000, 4001)
    a = np.exp(-(((f - BPFO_HZ) / 0.5) ** 2)) + 0.01
    fig = figures.envelope_figure({"frequency_hz": f.tolist(), "amplitude": a.tolist()}, markers())
    by_name = {trace.name: trace for trace in fig.data}
    bpfo = by_name["BPFO"]
    lines = [x for x in bpfo.x if x is not None]
    assert sorted(set(lines)) == pytest.approx([BPFO_HZ, 2 * BPFO_HZ, 3 * BPFO_HZ])
    labels = by_name["BPFO labels"]
    assert list(labels.text) == ["BPFO", "2×BPFO", "3×BPFO"]
    assert list(labels.x) == pytest.approx([BPFO_HZ, 2 * BPFO_HZ, 3 * BPFO_HZ])
    assert labels.legendgroup == bpfo.legendgroup
    assert "BPFI−fr" in by_name and "FTF" in by_name and "shaft" in by_name
    assert max(y for y in bpfo.y if y is not None) > a.max()
    assert fig.layout.xaxis.range[1] >= 3 * 118.0
    assert fig.layout.xaxis.range[1] < 2000  # zoomed on the fault band, not the whole SES
    assert "Hz" in fig.layout.xaxis.title.text and "(m/s²)²" in fig.layout.yaxis.title.text


def test_marker_labels() -> None:
    assert figures.marker_label("BPFO", 1) == "BPFO"
    assert figures.marker_label("BPFI+fr", 2) == "2×BPFI+fr"
    assert figures.marker_label("BPFI-fr", 3) == "3×BPFI−fr"


def test_trend_has_features_indicators_and_speed_with_window_ids_for_clicks() -> None:
    points = [trend_point(i) for i in range(5)] + [trend_point(5, "alarm", 500.0)]
    baseline = {
        "state": "ready",
        "features": {"rms": {"mean": 2.0, "std": 0.5}},
        "indicators": {"bpfo": {"mean": 1.5, "std": 0.3}},
    }
    fig = figures.trend_figure({"points": points, "baseline": baseline, "downsampled": False})
    rms = next(t for t in fig.data if t.name == "rms")
    assert list(rms.customdata) == [f"w{i}" for i in range(6)]
    assert list(rms.marker.color)[-1] == STATE_STYLES["alarm"].colour
    band = next(t for t in fig.data if t.name == "baseline ±3σ")
    assert max(band.y) == pytest.approx(3.5) and min(band.y) == pytest.approx(0.5)
    threshold = next(t for t in fig.data if t.name == "BPFO threshold")
    assert list(threshold.y) == [30.0] * 6
    score = next(t for t in fig.data if t.name == "BPFO score")
    assert list(score.y)[-1] == 500.0
    assert next(t for t in fig.data if t.name == "BPFO baseline").y[0] == 1.5
    speed = next(t for t in fig.data if t.name == "speed")
    assert list(speed.y) == [300.0 + i for i in range(6)]
    titles = [fig.layout[f"yaxis{i if i > 1 else ''}"].title.text for i in range(1, 6)]
    assert titles == [
        "RMS [m/s²]",
        "kurtosis [–]",
        "crest factor [–]",
        "fault indicators [–]",
        "speed [km/h]",
    ]
    assert fig.layout.yaxis4.type == "log"


def test_trend_of_no_points_says_so() -> None:
    fig = figures.trend_figure({"points": [], "baseline": None})
    assert "No windows" in fig.layout.annotations[0].text


def test_waterfall_is_in_db_below_the_peak_with_markers() -> None:
    amplitude = [[1.0, 2.0, 4.0], [0.5, 8.0, 1.0]]
    waterfall = {
        "times": ["2026-12-12T06:00:00Z", "2026-12-12T07:00:00Z"],
        "window_ids": ["a", "b"],
        "frequency_hz": [0.0, 80.0, 160.0],
        "amplitude": amplitude,
        "markers": [{"name": "BPFO", "order": 3.245, "frequency_hz": 81.1}],
    }
    fig = figures.waterfall_figure(waterfall)
    z = np.asarray(fig.data[0].z)
    assert z.shape == (2, 3)
    assert z.max() == pytest.approx(0.0) and z[0, 0] == pytest.approx(10 * np.log10(1 / 8))
    assert list(fig.data[0].y) == ["2026-12-12 06:00:00", "2026-12-12 07:00:00"]
    assert fig.layout.shapes[0].x0 == 81.1
    waterfall["frequency_hz"] = [0.0, 80.0, 400.0]
    assert list(figures.waterfall_figure(waterfall).data[0].x) == [0.0, 80.0]
    assert fig.layout.annotations[0].text == "BPFO"


def test_times_convert_between_the_api_and_plotly() -> None:
    assert figures.plot_time("2026-12-12T06:00:00Z") == "2026-12-12 06:00:00"
    assert figures.plot_time("2026-12-12T08:00:00+02:00") == "2026-12-12 06:00:00"
    assert figures.api_time("2026-12-12 06:00:00.5") == "2026-12-12T06:00:00.500000Z"
