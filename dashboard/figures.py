"""Plotly figures of the dashboard, built from the backend's JSON (docs/api.md) as pure functions.

Figures are plain plotly.js dicts (``{"data": [...], "layout": {...}}``): building them skips
plotly's Python validation, which costs more than the backend query behind a panel. Large
arrays are rounded to what the eye can see before they are sent to the browser.

Axes carry their units: time in UTC, frequency in Hz, acceleration in m/s², the squared
envelope spectrum (SES) in (m/s²)², speed in km/h (the unit the API gives it in).
"""

from __future__ import annotations

from collections.abc import Sequence
from datetime import UTC, datetime
from typing import Any

import numpy as np

from dashboard.theme import MARKER_STYLES, SERIES_COLOURS, STATE_STYLES

Figure = dict[str, Any]

FONT = {"family": "system-ui, -apple-system, 'Segoe UI', Roboto, sans-serif", "size": 12}
TREND_FEATURES = (
    ("rms", "RMS [m/s²]"),
    ("kurtosis", "kurtosis [–]"),
    ("crest_factor", "crest factor [–]"),
)
TREND_INDICATORS = ("bpfo", "bpfi")
BASELINE_SIGMAS = 3.0
WATERFALL_SPAN = 3.5
"""The waterfall spans up to this multiple of the highest fault frequency (3 harmonics + fr)."""
WATERFALL_FLOOR_DB = -40.0
SIGNIFICANT_DIGITS = 4


def plot_time(iso: str) -> str:
    """An API time (ISO 8601 with zone) as the naive UTC string plotly parses unambiguously."""
    moment = datetime.fromisoformat(iso.replace("Z", "+00:00"))
    if moment.tzinfo is not None:
        moment = moment.astimezone(UTC).replace(tzinfo=None)
    return moment.isoformat(sep=" ")


def api_time(plotted: str) -> str:
    """A plotly axis time (naive UTC, ``2026-12-12 06:00:00.5``) as an ISO 8601 UTC time."""
    moment = datetime.fromisoformat(plotted.strip().replace(" ", "T"))
    return moment.replace(tzinfo=UTC).isoformat().replace("+00:00", "Z")


def rounded(values: Any, digits: int = SIGNIFICANT_DIGITS) -> list[float]:
    """``values`` to ``digits`` significant digits, as a list for JSON (compact to send)."""
    x = np.asarray(values, dtype=float)
    magnitude = np.floor(np.log10(np.abs(np.where(x == 0, 1.0, x))))
    scale = 10.0 ** (digits - 1 - magnitude)
    return (np.round(x * scale) / scale).tolist()


def _layout(height: int, title: str, **extra: Any) -> dict[str, Any]:
    layout: dict[str, Any] = {
        "paper_bgcolor": "#ffffff",
        "plot_bgcolor": "#ffffff",
        "colorway": list(SERIES_COLOURS),
        "font": FONT,
        "height": height,
        "title": {"text": title, "x": 0.01, "font": {"size": 14}},
        "margin": {"l": 70, "r": 20, "t": 50, "b": 50},
        "legend": {"orientation": "h", "y": 1.02, "yanchor": "bottom", "x": 1, "xanchor": "right"},
        "hovermode": "closest",
    }
    layout.update(extra)
    return layout


def _axis(title: str, **extra: Any) -> dict[str, Any]:
    return {
        "title": {"text": title},
        "showline": True,
        "linecolor": "#bbbbbb",
        "gridcolor": "#e8ebf0",
        "zeroline": False,
        "automargin": True,
        **extra,
    }


def empty_figure(message: str, height: int = 300) -> Figure:
    """A blank figure that states why there is nothing to plot."""
    annotation = {
        "text": message,
        "showarrow": False,
        "xref": "paper",
        "yref": "paper",
        "x": 0.5,
        "y": 0.5,
        "font": {"size": 14, "color": "#555555"},
    }
    return {
        "data": [],
        "layout": _layout(
            height,
            "",
            xaxis={"visible": False},
            yaxis={"visible": False},
            annotations=[annotation],
        ),
    }


def minmax_decimate(samples: np.ndarray, max_points: int) -> tuple[np.ndarray, np.ndarray]:
    """Indices and values of the min and max of ``max_points // 2`` equal buckets, in order.

    Keeps every impact visible in a long waveform while sending at most ``max_points`` points
    to the browser; a signal already short enough is returned whole.
    """
    if max_points < 2:
        raise ValueError(f"max_points must be at least 2, got {max_points}")
    n = samples.size
    if n <= max_points:
        return np.arange(n), samples
    edges = np.linspace(0, n, max_points // 2 + 1).astype(int)
    starts, stops = edges[:-1], edges[1:]
    i_min = np.array([s + int(np.argmin(samples[s:e])) for s, e in zip(starts, stops, strict=True)])
    i_max = np.array([s + int(np.argmax(samples[s:e])) for s, e in zip(starts, stops, strict=True)])
    index = np.sort(np.concatenate([i_min, i_max]))
    return index, samples[index]


def waveform_figure(
    sample_rate_hz: float, samples_m_s2: np.ndarray, max_points: int = 4000
) -> Figure:
    """Acceleration over time of one window, min/max-decimated to ``max_points``."""
    index, values = minmax_decimate(np.asarray(samples_m_s2, dtype=float), max_points)
    trace = {
        "type": "scatter",
        "x": rounded(index / sample_rate_hz, 6),
        "y": rounded(values),
        "mode": "lines",
        "line": {"color": SERIES_COLOURS[0], "width": 1},
        "name": "acceleration",
        "hovertemplate": "t = %{x:.4f} s<br>a = %{y:.3g} m/s²<extra></extra>",
    }
    layout = _layout(
        300,
        "Waveform",
        xaxis=_axis("time in window [s]"),
        yaxis=_axis("acceleration [m/s²]"),
    )
    return {"data": [trace], "layout": layout}


def marker_label(name: str, harmonic: int) -> str:
    """``BPFO``, ``2×BPFO``, ``2×BPFI−fr``: the label of a fault-frequency marker."""
    shown = name.replace("-fr", "−fr")
    return shown if harmonic == 1 else f"{harmonic}×{shown}"


def _marker_traces(markers: Sequence[dict[str, Any]], y_top: float) -> list[dict[str, Any]]:
    """Per marker family: vertical lines from 0 to ``y_top``, and their labels above them.

    The labels are a separate text trace in the family's legend group, so that hiding a family
    in the legend hides its labels too.
    """
    families: dict[str, list[dict[str, Any]]] = {}
    for marker in markers:
        families.setdefault(str(marker["name"]), []).append(marker)
    traces: list[dict[str, Any]] = []
    for name, members in families.items():
        style = MARKER_STYLES.get(name, MARKER_STYLES["shaft"])
        frequencies = [float(m["frequency_hz"]) for m in members]
        shown = name.replace("-fr", "−fr")
        traces.append(
            {
                "type": "scatter",
                "x": [x for f in frequencies for x in (f, f, None)],
                "y": [y for _ in frequencies for y in (0.0, y_top, None)],
                "mode": "lines",
                "line": {"color": style.colour, "dash": style.dash, "width": 1.2},
                "name": shown,
                "legendgroup": name,
                "hovertemplate": f"{shown} %{{x:.2f}} Hz<extra></extra>",
            }
        )
        traces.append(
            {
                "type": "scatter",
                "x": frequencies,
                "y": [y_top] * len(frequencies),
                "mode": "text",
                "text": [marker_label(name, int(m.get("harmonic", 1))) for m in members],
                "textposition": "top center",
                "textfont": {"size": 10, "color": style.colour},
                "name": f"{shown} labels",
                "legendgroup": name,
                "showlegend": False,
                "hoverinfo": "skip",
            }
        )
    return traces


def spectrum_figure(spectrum: dict[str, Any], band_hz: Sequence[float] | None) -> Figure:
    """Amplitude spectrum of one window, with the demodulation band shaded."""
    trace = {
        "type": "scatter",
        "x": rounded(spectrum["frequency_hz"], 6),
        "y": rounded(spectrum["amplitude"]),
        "mode": "lines",
        "line": {"color": SERIES_COLOURS[0], "width": 1},
        "name": "spectrum",
        "hovertemplate": "%{x:.1f} Hz<br>%{y:.3g} m/s²<extra></extra>",
    }
    shapes, annotations = [], []
    if band_hz:
        shapes.append(
            {
                "type": "rect",
                "xref": "x",
                "yref": "paper",
                "x0": band_hz[0],
                "x1": band_hz[1],
                "y0": 0,
                "y1": 1,
                "fillcolor": SERIES_COLOURS[4],
                "opacity": 0.15,
                "line": {"width": 0},
                "layer": "below",
            }
        )
        annotations.append(
            {
                "text": "demodulation band",
                "x": band_hz[0],
                "xanchor": "left",
                "xref": "x",
                "y": 1,
                "yref": "paper",
                "yanchor": "bottom",
                "showarrow": False,
                "font": {"size": 10},
            }
        )
    layout = _layout(
        300,
        "Spectrum",
        xaxis=_axis("frequency [Hz]"),
        yaxis=_axis("amplitude [m/s²]", type="log", dtick=1, exponentformat="power"),
        shapes=shapes,
        annotations=annotations,
    )
    return {"data": [trace], "layout": layout}


def envelope_figure(envelope_spectrum: dict[str, Any], markers: Sequence[dict[str, Any]]) -> Figure:
    """Squared envelope spectrum with labelled markers at the window's fault frequencies."""
    frequency = np.asarray(envelope_spectrum["frequency_hz"], dtype=float)
    amplitude = np.asarray(envelope_spectrum["amplitude"], dtype=float)
    highest_marker_hz = max((float(m["frequency_hz"]) for m in markers), default=0.0)
    x_max = 1.15 * highest_marker_hz if highest_marker_hz > 0 else float(frequency.max())
    kept = frequency <= x_max
    shown = kept & (frequency > 0)
    y_top = 1.1 * float(amplitude[shown].max()) if shown.any() else 1.0
    ses = {
        "type": "scatter",
        "x": rounded(frequency[kept], 6),
        "y": rounded(amplitude[kept]),
        "mode": "lines",
        "line": {"color": SERIES_COLOURS[0], "width": 1.2},
        "name": "SES",
        "hovertemplate": "%{x:.2f} Hz<br>%{y:.3g} (m/s²)²<extra></extra>",
    }
    layout = _layout(
        360,
        "Squared envelope spectrum",
        xaxis=_axis("frequency [Hz]", range=[0, x_max]),
        yaxis=_axis("SES [(m/s²)²]", range=[0, 1.12 * y_top]),
    )
    return {"data": [ses, *_marker_traces(markers, y_top)], "layout": layout}


def waterfall_span_hz(fault_orders: dict[str, float], shaft_hz: float) -> float:
    """Top frequency (Hz) of the waterfall: ``WATERFALL_SPAN`` × the highest fault frequency.

    Above it the envelope spectrum holds no fault line, so it is not fetched at all.
    """
    return WATERFALL_SPAN * max(fault_orders.values(), default=1.0) * shaft_hz


def row_labels(times: Sequence[str]) -> list[str]:
    """Distinct labels (UTC, to the second) of the waterfall's rows, oldest first.

    The rows are a category axis: one row per (bucket of) window(s), evenly drawn whatever the
    gaps in time, and drawn several times faster by plotly than a date axis.
    """
    labels: list[str] = []
    for time in times:
        label = plot_time(time)[:19]
        while label in labels:
            label += "′"
        labels.append(label)
    return labels


def waterfall_figure(waterfall: dict[str, Any]) -> Figure:
    """Heat map of envelope spectra over time (dB re the largest value), with fault markers."""
    times = row_labels(waterfall["times"])
    if not times:
        return empty_figure("No envelope spectra in this time range.", 380)
    frequency = np.asarray(waterfall["frequency_hz"], dtype=float)
    amplitude = np.asarray(waterfall["amplitude"], dtype=float).reshape(len(times), frequency.size)
    above_dc = frequency > 0  # the SES at 0 Hz is the mean power, not a line: leave it out
    frequency, amplitude = frequency[above_dc], amplitude[:, above_dc]
    peak = float(amplitude.max()) if amplitude.size else 0.0
    floor = peak * 10 ** (WATERFALL_FLOOR_DB / 10)
    level_db = 10 * np.log10(np.maximum(amplitude, floor) / peak) if peak > 0 else amplitude
    heatmap = {
        "type": "heatmap",
        "x": rounded(frequency, 6),
        "y": times,
        "z": np.round(level_db, 1).tolist(),
        "zmin": WATERFALL_FLOOR_DB,
        "zmax": 0,
        "colorscale": "Viridis",
        "colorbar": {"title": {"text": "SES [dB]"}},
        "hovertemplate": "%{y}<br>%{x:.1f} Hz<br>%{z:.1f} dB<extra></extra>",
    }
    shapes, annotations = [], []
    for marker in waterfall.get("markers", []):
        name = str(marker["name"])
        style = MARKER_STYLES.get(name, MARKER_STYLES["shaft"])
        x = float(marker["frequency_hz"])
        shapes.append(
            {
                "type": "line",
                "xref": "x",
                "yref": "paper",
                "x0": x,
                "x1": x,
                "y0": 0,
                "y1": 1,
                "line": {"color": style.colour, "dash": style.dash, "width": 1.5},
            }
        )
        annotations.append(
            {
                "text": name,
                "x": x,
                "xref": "x",
                "y": 1,
                "yref": "paper",
                "yanchor": "bottom",
                "showarrow": False,
                "font": {"size": 10, "color": style.colour},
            }
        )
    layout = _layout(
        380,
        "Envelope spectra over time",
        xaxis=_axis("frequency [Hz]"),
        yaxis=_axis("time (UTC)", type="category", dtick=max(1, len(times) // 8)),
        shapes=shapes,
        annotations=annotations,
    )
    return {"data": [heatmap], "layout": layout}


def _row_axes(n_rows: int, gap: float = 0.035) -> list[list[float]]:
    """Vertical domains ``[bottom, top]`` (paper units) of ``n_rows`` stacked rows, top first."""
    height = (1 - gap * (n_rows - 1)) / n_rows
    return [[1 - (i + 1) * height - i * gap, 1 - i * height - i * gap] for i in range(n_rows)]


def _baseline_traces(
    times: list[str], statistics: dict[str, Any] | None, yaxis: str, first: bool
) -> list[dict[str, Any]]:
    """Baseline mean ± 3σ as a shaded band with its mean line, on axis ``yaxis``."""
    if not statistics or not times:
        return []
    mean, std = float(statistics["mean"]), float(statistics.get("std") or 0.0)
    low, high = mean - BASELINE_SIGMAS * std, mean + BASELINE_SIGMAS * std
    ends = [times[0], times[-1]]
    return [
        {
            "type": "scatter",
            "x": ends + ends[::-1],
            "y": [high, high, low, low],
            "fill": "toself",
            "fillcolor": "rgba(120,120,120,0.15)",
            "mode": "lines",
            "line": {"width": 0},
            "hoverinfo": "skip",
            "name": "baseline ±3σ",
            "legendgroup": "baseline",
            "showlegend": first,
            "yaxis": yaxis,
        },
        {
            "type": "scatter",
            "x": ends,
            "y": [mean, mean],
            "mode": "lines",
            "line": {"color": "#777777", "dash": "dot", "width": 1},
            "name": "baseline mean",
            "legendgroup": "baseline-mean",
            "showlegend": first,
            "hovertemplate": f"baseline mean {mean:.3g}<extra></extra>",
            "yaxis": yaxis,
        },
    ]


def trend_figure(trend: dict[str, Any]) -> Figure:
    """Features, BPFO/BPFI scores against thresholds and baseline, and speed over time.

    One shared time axis, five stacked rows. Points are the backend's (down-sampled) trend
    points; the feature traces carry each point's window id as ``customdata`` so that
    clicking a point selects that window.
    """
    points = trend["points"]
    if not points:
        return empty_figure("No windows in this time range.", 300)
    baseline = trend.get("baseline") or {}
    times = [plot_time(p["recorded_at"]) for p in points]
    window_ids = [p["window_id"] for p in points]
    labels = [f"{p['status']} · {p.get('n_windows', 1)} window(s)" for p in points]
    titles = [label for _, label in TREND_FEATURES] + ["fault indicators [–]", "speed [km/h]"]
    n_rows = len(titles)
    axes = [f"y{i}" if i > 1 else "y" for i in range(1, n_rows + 1)]
    hover = "%{x}<br>%{y:.3g}<br>%{text}<extra>%{fullData.name}</extra>"
    data: list[dict[str, Any]] = []
    status_colours = [STATE_STYLES[p["status"]].colour for p in points]
    for row, (name, _) in enumerate(TREND_FEATURES):
        data += _baseline_traces(
            times, (baseline.get("features") or {}).get(name), axes[row], row == 0
        )
        data.append(
            {
                "type": "scatter",
                "x": times,
                "y": [p["features"].get(name) for p in points],
                "yaxis": axes[row],
                # Markers (coloured by status) on the first row only: they cost drawing time.
                "mode": "lines+markers" if row == 0 else "lines",
                "line": {"color": SERIES_COLOURS[0], "width": 1},
                "marker": {"size": 5, "color": status_colours},
                "name": name.replace("_", " "),
                "customdata": window_ids,
                "text": labels,
                "hovertemplate": hover,
                "showlegend": False,
            }
        )
    indicator_axis = axes[len(TREND_FEATURES)]
    for name in TREND_INDICATORS:
        colour = MARKER_STYLES[name.upper()].colour
        data.append(
            {
                "type": "scatter",
                "x": times,
                "y": [p["indicators"][name]["score"] for p in points],
                "yaxis": indicator_axis,
                "mode": "lines",
                "line": {"color": colour, "width": 1.2},
                "name": f"{name.upper()} score",
                "customdata": window_ids,
                "text": labels,
                "hovertemplate": hover,
            }
        )
        for level, key, dash in (
            ("alarm", "threshold", "dash"),
            ("warning", "warning_threshold", "dashdot"),
        ):
            data.append(
                {
                    "type": "scatter",
                    "x": times,
                    "y": [p["indicators"][name][key] for p in points],
                    "yaxis": indicator_axis,
                    "mode": "lines",
                    "line": {"color": colour, "dash": dash, "width": 1},
                    "name": f"{name.upper()} {level} threshold",
                    "hovertemplate": f"{level} threshold %{{y:.3g}}<extra></extra>",
                }
            )
        mean = ((baseline.get("indicators") or {}).get(name) or {}).get("mean")
        if mean:
            data.append(
                {
                    "type": "scatter",
                    "x": [times[0], times[-1]],
                    "y": [mean, mean],
                    "yaxis": indicator_axis,
                    "mode": "lines",
                    "line": {"color": colour, "dash": "dot", "width": 1},
                    "name": f"{name.upper()} baseline",
                    "hovertemplate": f"baseline mean {mean:.3g}<extra></extra>",
                }
            )
    data.append(
        {
            "type": "scatter",
            "x": times,
            "y": [p.get("speed_kmh") for p in points],
            "yaxis": axes[-1],
            "mode": "lines",
            "line": {"color": SERIES_COLOURS[5], "width": 1.2},
            "name": "speed",
            "customdata": window_ids,
            "hovertemplate": "%{x}<br>%{y:.0f} km/h<extra></extra>",
            "showlegend": False,
        }
    )
    subtitle = " (down-sampled: max per bucket)" if trend.get("downsampled") else ""
    layout = _layout(
        860,
        f"Trend of {len(points)} points{subtitle}",
        margin={"l": 70, "r": 20, "t": 100, "b": 50},
        legend={"orientation": "h", "y": 1.01, "yanchor": "bottom", "x": 1, "xanchor": "right"},
        xaxis=_axis("recorded at (UTC)", anchor=axes[-1], type="date"),
    )
    for row, (domain, title) in enumerate(zip(_row_axes(n_rows), titles, strict=True)):
        key = "yaxis" if row == 0 else f"yaxis{row + 1}"
        axis = _axis(title, domain=domain, anchor="x")
        if row == len(TREND_FEATURES):
            axis.update(type="log", dtick=1, exponentformat="power")
        layout[key] = axis
    return {"data": data, "layout": layout}
