"""Plotly figures of the dashboard, built from the backend's JSON (docs/api.md) as pure functions.

Axes carry their units: time in UTC, frequency in Hz, acceleration in m/s², the squared
envelope spectrum (SES) in (m/s²)², speed in km/h (the unit the API gives it in).
"""

from __future__ import annotations

from collections.abc import Sequence
from datetime import UTC, datetime
from typing import Any

import numpy as np
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from dashboard.theme import MARKER_STYLES, SERIES_COLOURS, STATE_STYLES

FONT = {"family": "system-ui, -apple-system, 'Segoe UI', Roboto, sans-serif", "size": 12}
TREND_FEATURES = (
    ("rms", "RMS [m/s²]"),
    ("kurtosis", "kurtosis [–]"),
    ("crest_factor", "crest factor [–]"),
)
TREND_INDICATORS = ("bpfo", "bpfi")
BASELINE_SIGMAS = 3.0
WATERFALL_SPAN = 3.5
"""The waterfall shows up to this multiple of the highest fault frequency (3 harmonics + fr)."""


def plot_time(iso: str) -> str:
    """An API time (ISO 8601 with zone) as the naive UTC string plotly parses unambiguously."""
    moment = datetime.fromisoformat(iso.replace("Z", "+00:00"))
    if moment.tzinfo is not None:
        moment = moment.astimezone(UTC).replace(tzinfo=None)
    return moment.isoformat(sep=" ")


def _base_layout(figure: go.Figure, height: int, title: str) -> go.Figure:
    figure.update_layout(
        template="plotly_white",
        font=FONT,
        height=height,
        title={"text": title, "x": 0.01, "font": {"size": 14}},
        margin={"l": 70, "r": 20, "t": 50, "b": 50},
        legend={"orientation": "h", "y": 1.02, "yanchor": "bottom", "x": 1, "xanchor": "right"},
        hovermode="closest",
    )
    return figure


def empty_figure(message: str, height: int = 300) -> go.Figure:
    """A blank figure that states why there is nothing to plot."""
    figure = _base_layout(go.Figure(), height, "")
    figure.update_layout(
        xaxis={"visible": False},
        yaxis={"visible": False},
        annotations=[
            {
                "text": message,
                "showarrow": False,
                "xref": "paper",
                "yref": "paper",
                "x": 0.5,
                "y": 0.5,
                "font": {"size": 14, "color": "#555555"},
            }
        ],
    )
    return figure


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
) -> go.Figure:
    """Acceleration over time of one window, min/max-decimated to ``max_points``."""
    index, values = minmax_decimate(np.asarray(samples_m_s2, dtype=float), max_points)
    figure = go.Figure(
        go.Scatter(
            x=index / sample_rate_hz,
            y=values,
            mode="lines",
            line={"color": SERIES_COLOURS[0], "width": 1},
            name="acceleration",
            hovertemplate="t = %{x:.4f} s<br>a = %{y:.3g} m/s²<extra></extra>",
        )
    )
    _base_layout(figure, 300, "Waveform")
    figure.update_xaxes(title_text="time in window [s]")
    figure.update_yaxes(title_text="acceleration [m/s²]")
    return figure


def marker_label(name: str, harmonic: int) -> str:
    """``BPFO``, ``2×BPFO``, ``2×BPFI−fr``: the label of a fault-frequency marker."""
    shown = name.replace("-fr", "−fr")
    return shown if harmonic == 1 else f"{harmonic}×{shown}"


def _marker_traces(markers: Sequence[dict[str, Any]], y_top: float) -> list[go.Scatter]:
    """Per marker family: vertical lines from 0 to ``y_top``, and their labels above them.

    The labels are a separate text trace in the family's legend group, so that hiding a family
    in the legend hides its labels too.
    """
    families: dict[str, list[dict[str, Any]]] = {}
    for marker in markers:
        families.setdefault(str(marker["name"]), []).append(marker)
    traces = []
    for name, members in families.items():
        style = MARKER_STYLES.get(name, MARKER_STYLES["shaft"])
        frequencies = [float(m["frequency_hz"]) for m in members]
        shown = name.replace("-fr", "−fr")
        traces.append(
            go.Scatter(
                x=[x for f in frequencies for x in (f, f, None)],
                y=[y for _ in frequencies for y in (0.0, y_top, None)],
                mode="lines",
                line={"color": style.colour, "dash": style.dash, "width": 1.2},
                name=shown,
                legendgroup=name,
                hovertemplate=f"{shown} %{{x:.2f}} Hz<extra></extra>",
            )
        )
        traces.append(
            go.Scatter(
                x=frequencies,
                y=[y_top] * len(frequencies),
                mode="text",
                text=[marker_label(name, int(m.get("harmonic", 1))) for m in members],
                textposition="top center",
                textfont={"size": 10, "color": style.colour},
                name=f"{shown} labels",
                legendgroup=name,
                showlegend=False,
                hoverinfo="skip",
            )
        )
    return traces


def spectrum_figure(spectrum: dict[str, Any], band_hz: Sequence[float] | None) -> go.Figure:
    """Amplitude spectrum of one window, with the demodulation band shaded."""
    figure = go.Figure(
        go.Scatter(
            x=spectrum["frequency_hz"],
            y=spectrum["amplitude"],
            mode="lines",
            line={"color": SERIES_COLOURS[0], "width": 1},
            name="spectrum",
            hovertemplate="%{x:.1f} Hz<br>%{y:.3g} m/s²<extra></extra>",
        )
    )
    if band_hz:
        figure.add_vrect(
            x0=band_hz[0],
            x1=band_hz[1],
            fillcolor=SERIES_COLOURS[4],
            opacity=0.15,
            line_width=0,
            annotation_text="demodulation band",
            annotation_position="top left",
        )
    _base_layout(figure, 300, "Spectrum")
    figure.update_xaxes(title_text="frequency [Hz]")
    figure.update_yaxes(title_text="amplitude [m/s²]", type="log", dtick=1, exponentformat="power")
    return figure


def envelope_figure(
    envelope_spectrum: dict[str, Any], markers: Sequence[dict[str, Any]]
) -> go.Figure:
    """Squared envelope spectrum with labelled markers at the window's fault frequencies."""
    frequency = np.asarray(envelope_spectrum["frequency_hz"], dtype=float)
    amplitude = np.asarray(envelope_spectrum["amplitude"], dtype=float)
    highest_marker_hz = max((float(m["frequency_hz"]) for m in markers), default=0.0)
    x_max = 1.15 * highest_marker_hz if highest_marker_hz > 0 else float(frequency.max())
    shown = (frequency > 0) & (frequency <= x_max)
    y_top = 1.1 * float(amplitude[shown].max()) if shown.any() else 1.0
    figure = go.Figure(
        go.Scatter(
            x=frequency[frequency <= x_max],
            y=amplitude[frequency <= x_max],
            mode="lines",
            line={"color": SERIES_COLOURS[0], "width": 1.2},
            name="SES",
            hovertemplate="%{x:.2f} Hz<br>%{y:.3g} (m/s²)²<extra></extra>",
        )
    )
    for trace in _marker_traces(markers, y_top):
        figure.add_trace(trace)
    _base_layout(figure, 360, "Squared envelope spectrum")
    figure.update_xaxes(title_text="frequency [Hz]", range=[0, x_max])
    figure.update_yaxes(title_text="SES [(m/s²)²]", range=[0, 1.12 * y_top])
    return figure


def waterfall_figure(waterfall: dict[str, Any]) -> go.Figure:
    """Heat map of envelope spectra over time (dB re the largest value), with fault markers.

    Frequencies above ``WATERFALL_SPAN`` times the highest marker are left out: they hold no
    fault line and would only add data to send to the browser.
    """
    times = [plot_time(t) for t in waterfall["times"]]
    if not times:
        return empty_figure("No envelope spectra in this time range.", 380)
    frequency = np.asarray(waterfall["frequency_hz"], dtype=float)
    amplitude = np.asarray(waterfall["amplitude"], dtype=float).reshape(len(times), frequency.size)
    fundamentals = [float(m["frequency_hz"]) for m in waterfall.get("markers", [])]
    if fundamentals:
        kept = frequency <= WATERFALL_SPAN * max(fundamentals)
        frequency, amplitude = frequency[kept], amplitude[:, kept]
    peak = float(amplitude.max()) if amplitude.size else 0.0
    level_db = 10 * np.log10(np.maximum(amplitude, peak * 1e-6) / peak) if peak > 0 else amplitude
    figure = go.Figure(
        go.Heatmap(
            x=frequency,
            y=times,
            z=level_db,
            zmin=-40,
            zmax=0,
            colorscale="Viridis",
            colorbar={"title": {"text": "SES [dB]"}},
            hovertemplate="%{y}<br>%{x:.1f} Hz<br>%{z:.1f} dB<extra></extra>",
        )
    )
    for marker in waterfall.get("markers", []):
        name = str(marker["name"])
        style = MARKER_STYLES.get(name, MARKER_STYLES["shaft"])
        figure.add_vline(
            x=float(marker["frequency_hz"]),
            line={"color": style.colour, "dash": style.dash, "width": 1.5},
            annotation_text=name,
            annotation_position="top",
            annotation_font={"size": 10},
        )
    _base_layout(figure, 380, "Envelope spectra over time")
    figure.update_xaxes(title_text="frequency [Hz]")
    figure.update_yaxes(title_text="time (UTC)")
    return figure


def _baseline_band(
    figure: go.Figure, times: list[str], statistics: dict[str, Any] | None, row: int
) -> None:
    """Draw baseline mean ± 3σ as a shaded band with its mean line on ``row``."""
    if not statistics or not times:
        return
    mean, std = float(statistics["mean"]), float(statistics.get("std") or 0.0)
    low, high = mean - BASELINE_SIGMAS * std, mean + BASELINE_SIGMAS * std
    ends = [times[0], times[-1]]
    figure.add_trace(
        go.Scatter(
            x=ends + ends[::-1],
            y=[high, high, low, low],
            fill="toself",
            fillcolor="rgba(120,120,120,0.15)",
            mode="lines",
            line={"width": 0},
            hoverinfo="skip",
            name="baseline ±3σ",
            legendgroup="baseline",
            showlegend=row == 1,
        ),
        row=row,
        col=1,
    )
    figure.add_trace(
        go.Scatter(
            x=ends,
            y=[mean, mean],
            mode="lines",
            line={"color": "#777777", "dash": "dot", "width": 1},
            name="baseline mean",
            legendgroup="baseline-mean",
            showlegend=row == 1,
            hovertemplate=f"baseline mean {mean:.3g}<extra></extra>",
        ),
        row=row,
        col=1,
    )


def trend_figure(trend: dict[str, Any]) -> go.Figure:
    """Features, BPFO/BPFI scores against thresholds and baseline, and speed over time.

    Points are the backend's (down-sampled) trend points; each carries its window id as
    ``customdata`` so that clicking a point selects that window.
    """
    points = trend["points"]
    if not points:
        return empty_figure("No windows in this time range.", 300)
    baseline = trend.get("baseline") or {}
    times = [plot_time(p["recorded_at"]) for p in points]
    window_ids = [p["window_id"] for p in points]
    rows = len(TREND_FEATURES) + 2
    titles = [label for _, label in TREND_FEATURES] + ["fault indicators [–]", "speed [km/h]"]
    figure = make_subplots(
        rows=rows, cols=1, shared_xaxes=True, vertical_spacing=0.035, row_titles=None
    )
    hover = "%{x}<br>%{y:.3g}<br>%{text}<extra>%{fullData.name}</extra>"
    labels = [f"{p['status']} · {p.get('n_windows', 1)} window(s)" for p in points]
    for row, (name, _) in enumerate(TREND_FEATURES, start=1):
        _baseline_band(figure, times, (baseline.get("features") or {}).get(name), row)
        figure.add_trace(
            go.Scatter(
                x=times,
                y=[p["features"].get(name) for p in points],
                mode="lines+markers",
                line={"color": SERIES_COLOURS[0], "width": 1},
                marker={
                    "size": 5,
                    "color": [STATE_STYLES[p["status"]].colour for p in points],
                },
                name=name.replace("_", " "),
                customdata=window_ids,
                text=labels,
                hovertemplate=hover,
                showlegend=False,
            ),
            row=row,
            col=1,
        )
    row = len(TREND_FEATURES) + 1
    for name in TREND_INDICATORS:
        colour = MARKER_STYLES[name.upper()].colour
        figure.add_trace(
            go.Scatter(
                x=times,
                y=[p["indicators"][name]["score"] for p in points],
                mode="lines+markers",
                line={"color": colour, "width": 1.2},
                marker={"size": 4},
                name=f"{name.upper()} score",
                customdata=window_ids,
                text=labels,
                hovertemplate=hover,
            ),
            row=row,
            col=1,
        )
        figure.add_trace(
            go.Scatter(
                x=times,
                y=[p["indicators"][name]["threshold"] for p in points],
                mode="lines",
                line={"color": colour, "dash": "dash", "width": 1},
                name=f"{name.upper()} threshold",
                hovertemplate="threshold %{y:.3g}<extra></extra>",
            ),
            row=row,
            col=1,
        )
        mean = ((baseline.get("indicators") or {}).get(name) or {}).get("mean")
        if mean:
            figure.add_trace(
                go.Scatter(
                    x=[times[0], times[-1]],
                    y=[mean, mean],
                    mode="lines",
                    line={"color": colour, "dash": "dot", "width": 1},
                    name=f"{name.upper()} baseline",
                    hovertemplate=f"baseline mean {mean:.3g}<extra></extra>",
                ),
                row=row,
                col=1,
            )
    figure.add_trace(
        go.Scatter(
            x=times,
            y=[p.get("speed_kmh") for p in points],
            mode="lines",
            line={"color": SERIES_COLOURS[5], "width": 1.2},
            name="speed",
            customdata=window_ids,
            hovertemplate="%{x}<br>%{y:.0f} km/h<extra></extra>",
            showlegend=False,
        ),
        row=rows,
        col=1,
    )
    subtitle = " (down-sampled: max per bucket)" if trend.get("downsampled") else ""
    _base_layout(figure, 860, f"Trend of {len(points)} points{subtitle}")
    for row, title in enumerate(titles, start=1):
        figure.update_yaxes(title_text=title, row=row, col=1)
    figure.update_yaxes(
        type="log", dtick=1, exponentformat="power", row=len(TREND_FEATURES) + 1, col=1
    )
    figure.update_layout(margin={"t": 100}, legend={"y": 1.01})
    figure.update_xaxes(title_text="recorded at (UTC)", row=rows, col=1)
    return figure


def api_time(plotted: str) -> str:
    """A plotly axis time (naive UTC, ``2026-12-12 06:00:00.5``) as an ISO 8601 UTC time."""
    moment = datetime.fromisoformat(plotted.strip().replace(" ", "T"))
    return moment.replace(tzinfo=UTC).isoformat().replace("+00:00", "Z")
