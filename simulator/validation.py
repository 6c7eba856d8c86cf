"""The validation runs behind docs/validation.md: figures and the numbers quoted there.

    .venv/bin/python -m simulator.validation --out docs/images [--stability-s 60]

Each check of design §9 that concerns the vehicle–track model is one function returning its
figures; ``main`` writes ``validation_*.png`` and prints a JSON summary.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import time
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import scipy.signal
import scipy.stats

from simulator.modes import modal_analysis, zhai_stability_limit
from simulator.parameters import (
    GRAVITY_M_S2,
    BackgroundParameters,
    IrregularityParameters,
    SensorParameters,
    SpeedProfile,
    TrackParameters,
)
from simulator.run import Simulation
from simulator.scenario import Scenario, load_scenario
from simulator.track.irregularity import (
    CHANNELS,
    SpectralIrregularity,
    spectrum_psd_m2_per_rad_m,
    wavelength_band_m,
)

PAPER_HEALTHY_RMS_M_S2 = 23.34


def _rms(x: np.ndarray) -> np.ndarray:
    return np.sqrt(np.mean(x**2, axis=-1))


def _at_speed(name: str, speed_kmh: float, **changes: Any) -> Scenario:
    return dataclasses.replace(
        load_scenario(name), speed=SpeedProfile.constant(speed_kmh), **changes
    )


def static_and_modes() -> dict[str, Any]:
    sim = Simulation(load_scenario("smooth-300kmh"))
    weight = sim.scenario.vehicle.total_mass_kg * GRAVITY_M_S2
    modes = modal_analysis(sim)
    return {
        "weight_n": weight,
        "wheel_loads_sum_n": float(sim._wheel[:8].sum()),
        "static_error_percent": float((sim._wheel[:8].sum() / weight - 1) * 100),
        "carbody_bounce_hz": modes.dominant("carbody"),
        "carbody_pitch_hz": modes.dominant("carbody-pitch"),
        "frame_bounce_hz": modes.dominant("frame"),
        "frame_pitch_hz": modes.dominant("frame-pitch"),
        "p2_hz": modes.dominant("wheelset", (20.0, 200.0)),
        "axlebox_hz": modes.dominant("axlebox"),
        "pinned_pinned_hz": modes.dominant("pinned-pinned"),
        "stiffest_mode_hz": modes.max_frequency_full_hz,
        "omega_dt": 2 * math.pi * modes.max_frequency_full_hz * sim.dt_s,
        "zhai_limit_omega_dt": zhai_stability_limit(),
        "dt_s": sim.dt_s,
    }


def irregularity_psd(out: Path) -> dict[str, Any]:
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    worst: dict[str, float] = {}
    for ax, params in zip(
        axes,
        (
            IrregularityParameters(kind="fra", fra_class=6, harmonics=2000),
            IrregularityParameters(kind="chinese-ballastless", harmonics=2000),
        ),
        strict=True,
    ):
        field = SpectralIrregularity.from_parameters(params, seed=1)
        dx = 0.25
        profiles = field.channels_m(0.0, dx, 2**16)
        shortest, longest = wavelength_band_m(params)
        for c, channel in enumerate(CHANNELS):
            f, p = scipy.signal.welch(profiles[c], fs=1 / dx, nperseg=2**11)
            omega = 2 * math.pi * f
            band = (omega > 4 * math.pi / longest) & (omega < 0.9 * 2 * math.pi / shortest)
            psd = p[band] / (2 * math.pi)
            formula = spectrum_psd_m2_per_rad_m(params, channel, omega[band])
            smooth = np.convolve(10 * np.log10(psd / formula), np.ones(8) / 8, mode="valid")
            worst[f"{params.kind}-{channel}"] = float(np.max(np.abs(smooth)))
            (line,) = ax.loglog(omega[band], psd * 1e6, lw=0.6, alpha=0.7)
            ax.loglog(omega[band], formula * 1e6, "--", color=line.get_color(), label=channel)
        title = "FRA class 6" if params.kind == "fra" else "Chinese ballastless (TB/T 3352)"
        ax.set(title=title, xlabel="Ω (rad/m)", ylabel="PSD (mm²/(rad/m))")
        ax.legend(fontsize=8)
    fig.suptitle("Synthesised irregularity (Welch, solid) against the formula (dashed), 16 km")
    fig.tight_layout()
    fig.savefig(out / "validation_irregularity.png", dpi=110)
    plt.close(fig)
    return {"worst_band_error_db": worst}


def seam(out: Path) -> dict[str, Any]:
    short = load_scenario("smooth-300kmh")
    long = dataclasses.replace(short, track=TrackParameters(slabs=12))
    w_short = Simulation(short).advance(0.3)
    w_long = Simulation(long).advance(0.3)
    t = w_short.time_s
    around = (t > 0.20) & (t < 0.29)
    diff = w_short.wheel_rail_forces[0, around] - w_long.wheel_rail_forces[0, around]
    dyn = w_long.wheel_rail_forces[0, around] - w_long.wheel_rail_forces[0, around].mean()
    fig, ax = plt.subplots(figsize=(9, 4))
    ax.plot(t[around], w_short.wheel_rail_forces[0, around] / 1e3, label="ring 30.24 m (seam)")
    ax.plot(t[around], w_long.wheel_rail_forces[0, around] / 1e3, "--", label="ring 60.48 m")
    seam_t = (TrackParameters().period_m - 10.0) / (300 / 3.6)
    ax.axvline(seam_t, color="k", lw=0.8, label="W1 crosses the 30.24 m closure")
    ax.set(
        xlabel="time (s)",
        ylabel="W1-L wheel–rail force (kN)",
        title="No seam: smooth track, 300 km/h",
    )
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "validation_seam.png", dpi=110)
    plt.close(fig)
    return {
        "seam_max_difference_n": float(np.max(np.abs(diff))),
        "fastening_passing_amplitude_n": float(np.max(np.abs(dyn))),
    }


def convergence(out: Path) -> dict[str, Any]:
    base = _at_speed("healthy-300kmh-fra6", 300.0)
    fine = dataclasses.replace(base, sensor=SensorParameters(steps_per_sample=8))
    w_c = Simulation(base).advance(0.5)
    w_f = Simulation(fine).advance(0.5)
    r_c, r_f = _rms(w_c.accel_vertical), _rms(w_f.accel_vertical)
    fig, ax = plt.subplots(figsize=(9, 4))
    sl = slice(6400, 7680)
    ax.plot(w_c.time_s[sl], w_c.accel_vertical[0, sl], label="Δt = 9.77 µs")
    ax.plot(w_f.time_s[sl], w_f.accel_vertical[0, sl], "--", label="Δt = 4.88 µs")
    ax.set(xlabel="time (s)", ylabel="W1-L vertical acceleration (m/s²)", title="Δt convergence")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "validation_convergence.png", dpi=110)
    plt.close(fig)
    return {
        "rms_dt": r_c.tolist(),
        "rms_dt_half": r_f.tolist(),
        "max_rms_change_percent": float(np.max(np.abs(r_c / r_f - 1)) * 100),
    }


def stability(out: Path, seconds: float) -> dict[str, Any]:
    sim = Simulation(_at_speed("healthy-350kmh-fra4", 350.0))
    carbody_x = sim.assembled.index.dof_table[0, 0]
    rows = []
    started = time.perf_counter()
    for window in sim.windows(1.0):
        rows.append(
            (
                sim.time_s,
                float(_rms(window.accel_vertical).mean()),
                float(window.wheel_rail_forces.mean()),
                float(np.max(window.wheel_rail_forces)),
                float(sim.x[carbody_x]),
            )
        )
        if sim.time_s >= seconds - 1e-9:
            break
    wall = time.perf_counter() - started
    data = np.array(rows)
    fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    axes[0].plot(data[:, 0], data[:, 1], "o-")
    axes[0].set(ylabel="axlebox vertical RMS (m/s²)", title=f"{seconds:.0f} s at 350 km/h, FRA 4")
    axes[1].plot(data[:, 0], data[:, 2] / 1e3, "o-", label="mean")
    axes[1].plot(data[:, 0], data[:, 3] / 1e3, "s-", label="max")
    axes[1].set(ylabel="wheel–rail force (kN)")
    axes[1].legend(fontsize=8)
    axes[2].plot(data[:, 0], data[:, 4] * 1e3, "o-")
    axes[2].set(xlabel="time (s)", ylabel="carbody x vs reference (mm)")
    fig.tight_layout()
    fig.savefig(out / "validation_stability.png", dpi=110)
    plt.close(fig)
    return {
        "seconds": seconds,
        "wall_s": wall,
        "rms_first_last": [float(data[0, 1]), float(data[-1, 1])],
        "rms_min_max": [float(data[:, 1].min()), float(data[:, 1].max())],
        "mean_load_min_max_n": [float(data[:, 2].min()), float(data[:, 2].max())],
        "carbody_x_max_mm": float(np.max(np.abs(data[:, 4])) * 1e3),
    }


def healthy(out: Path, seconds: float) -> dict[str, Any]:
    results: dict[str, Any] = {}
    fig, axes = plt.subplots(2, 1, figsize=(10, 7))
    for name in ("healthy-300kmh-fra6", "healthy-chinese-250kmh", "smooth-300kmh"):
        scenario = load_scenario(name)
        sim = Simulation(scenario)
        windows = [sim.advance(1.0) for _ in range(int(seconds))]
        accel = np.concatenate([w.accel_vertical for w in windows], axis=1)
        rms = _rms(accel)
        results[name] = {
            "vertical_rms_per_axlebox": rms.round(2).tolist(),
            "vertical_rms_mean": float(rms.mean()),
            "lateral_rms_mean": float(
                _rms(np.concatenate([w.accel_lateral for w in windows], axis=1)).mean()
            ),
        }
        f, p = scipy.signal.welch(accel[0], fs=sim.fs_hz, nperseg=8192)
        axes[1].semilogy(f, p, lw=0.7, label=name)
        if name == "healthy-300kmh-fra6":
            t = np.concatenate([w.time_s for w in windows])
            axes[0].plot(t, accel[0], lw=0.4, label="W1-L")
            axes[0].plot(t, accel[7], lw=0.4, label="W4-R", alpha=0.7)
    axes[0].set(
        xlabel="time (s)",
        ylabel="vertical acceleration (m/s²)",
        title="healthy-300kmh-fra6",
    )
    axes[0].legend(fontsize=8)
    axes[1].set(xlabel="frequency (Hz)", ylabel="W1-L PSD ((m/s²)²/Hz)", xlim=(0, 12_800))
    axes[1].axvline(300 / 3.6 / 0.63, color="k", lw=0.5, ls=":")
    axes[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "validation_healthy_300kmh.png", dpi=110)
    plt.close(fig)
    results["paper_healthy_rms"] = PAPER_HEALTHY_RMS_M_S2
    return results


DEFECT_WIDTHS_M = (0.4e-3, 0.6e-3, 1.0e-3)
BEARING_BAND_HZ = (2_000.0, 10_000.0)  # above the track-excited content, below the sensor's edge
PAPER_INNER_RMS_M_S2 = (23.34, 24.9, 25.08, 26.37)  # healthy, inner 0.4, 0.6, 1 mm
ENVELOPE_BAND_HZ = (2000.0, 8000.0)


def _squared_envelope_spectrum(x: np.ndarray, fs: float) -> tuple[np.ndarray, np.ndarray]:
    """Band-pass (FFT mask), |analytic signal|², its amplitude spectrum."""
    spectrum = np.fft.rfft(x - x.mean())
    f = np.fft.rfftfreq(x.size, 1 / fs)
    spectrum[(f < ENVELOPE_BAND_HZ[0]) | (f > ENVELOPE_BAND_HZ[1])] = 0.0
    envelope = np.abs(scipy.signal.hilbert(np.fft.irfft(spectrum, x.size))) ** 2
    return f, np.abs(np.fft.rfft(envelope - envelope.mean())) / x.size


def bearings_in_the_car(out: Path, seconds: float) -> dict[str, Any]:
    """Healthy, inner- and outer-race defects of 0.4, 0.6, 1 mm on W1-L at 300 km/h, FRA 6:
    indicators of W1-L and its bogie neighbours, time signals, envelope spectra, the gear
    mesh line, and ``backend.detection`` on 1 s windows."""
    from backend.detection import diagnose, get_bearing
    from simulator.bearing.defects import Race, RacewayDefect
    from simulator.bearing.geometry import bpfi_hz, bpfo_hz

    base = load_scenario("healthy-300kmh-fra6")
    cases: dict[str, dict[str, tuple[RacewayDefect, ...]]] = {"healthy": {}}
    for race in (Race.INNER, Race.OUTER):
        for width in DEFECT_WIDTHS_M:
            name = f"{race.name.lower()} {width * 1e3:.1f} mm"
            cases[name] = {"W1-L": (RacewayDefect(race, width),)}
    signals: dict[str, np.ndarray] = {}
    table: dict[str, Any] = {}
    catalogue = get_bearing("axlebox-trb-130x240")
    bearing_band = scipy.signal.butter(
        4, BEARING_BAND_HZ, "bandpass", fs=base.sensor.sample_rate_hz, output="sos"
    )
    for name, defects in cases.items():
        sim = Simulation(dataclasses.replace(base, defects=defects))
        sim.advance(0.1)
        windows = [sim.advance(1.0) for _ in range(int(seconds))]
        accel = np.concatenate([w.accel_vertical for w in windows], axis=1)
        signals[name] = accel
        shaft_hz = float(np.mean([w.shaft_hz[0] for w in windows]))
        verdicts = [
            diagnose(w.accel_vertical[0], w.fs_hz, float(w.shaft_hz[0]), catalogue).fault
            for w in windows
        ]
        table[name] = {
            "rms": _rms(accel[:4]).round(2).tolist(),
            "kurtosis": scipy.stats.kurtosis(accel[:4], axis=1, fisher=False).round(3).tolist(),
            "band_kurtosis": scipy.stats.kurtosis(
                scipy.signal.sosfiltfilt(bearing_band, accel[:4], axis=1), axis=1, fisher=False
            )
            .round(3)
            .tolist(),
            "detection_w1l": verdicts,
            "shaft_hz": shaft_hz,
        }
    fs = base.sensor.sample_rate_hz
    bearing = base.bearing
    shown = ("healthy", "inner 0.4 mm", "inner 1.0 mm", "outer 0.4 mm", "outer 1.0 mm")
    fig, axes = plt.subplots(len(shown), 1, figsize=(9, 10), sharex=True, sharey=True)
    for ax, name in zip(axes, shown, strict=True):
        t = np.arange(signals[name].shape[1]) / fs
        keep = t < 0.1
        ax.plot(t[keep] * 1e3, signals[name][0, keep], lw=0.5)
        ax.set_title(f"W1-L, {name}", fontsize=9)
        ax.set_ylabel("m/s²")
    axes[-1].set_xlabel("time (ms)")
    fig.suptitle("Vertical axlebox acceleration in the car, 300 km/h, FRA 6")
    fig.tight_layout()
    fig.savefig(out / "validation_bearing_time_signals.png", dpi=110)
    plt.close(fig)
    fig, axes = plt.subplots(len(shown), 1, figsize=(9, 10), sharex=True)
    fr = table["healthy"]["shaft_hz"]
    for ax, name in zip(axes, shown, strict=True):
        f, env = _squared_envelope_spectrum(signals[name][0], fs)
        keep = (f > 5) & (f < 1200)
        ax.semilogy(f[keep], env[keep], lw=0.6)
        fault = bpfi_hz(bearing, fr) if name.startswith("inner") else bpfo_hz(bearing, fr)
        label = "BPFI" if name.startswith("inner") else "BPFO"
        for k in (1, 2, 3):
            ax.axvline(k * fault, color="r", ls=":", lw=0.8)
        ax.set_title(f"W1-L, {name} (dotted: kinematic {label} × k)", fontsize=9)
    axes[-1].set_xlabel("frequency (Hz)")
    fig.suptitle(f"Squared envelope spectra, {ENVELOPE_BAND_HZ[0]:g}–{ENVELOPE_BAND_HZ[1]:g} Hz")
    fig.tight_layout()
    fig.savefig(out / "validation_bearing_envelope_spectra.png", dpi=110)
    plt.close(fig)
    z_gear = base.vehicle.transmission.gears.gear_teeth
    f, p = scipy.signal.welch(signals["healthy"][1], fs=fs, nperseg=16384)  # W1-R: gear side
    fig, ax = plt.subplots(figsize=(9, 3.5))
    keep = (f > 1500) & (f < 3200)
    ax.semilogy(f[keep], p[keep], lw=0.6)
    ax.axvline(z_gear * fr, color="r", ls=":", lw=0.8)
    ax.set(xlabel="frequency (Hz)", ylabel="PSD ((m/s²)²/Hz)")
    ax.set_title(f"W1-R healthy: gear mesh line at z_gear·fr = {z_gear}·{fr:.2f} Hz (dotted)")
    fig.tight_layout()
    fig.savefig(out / "validation_gear_mesh.png", dpi=110)
    plt.close(fig)
    near = (np.abs(f - z_gear * fr) < 300) & (np.abs(f - z_gear * fr) > 20)
    at = np.abs(f - z_gear * fr) <= 2 * (f[1] - f[0])
    return {
        "seconds": seconds,
        "cases": table,
        "paper_inner_rms": PAPER_INNER_RMS_M_S2,
        "gear_mesh_hz": z_gear * fr,
        "gear_mesh_line_over_local_median": float(p[at].max() / np.median(p[near])),
    }


def defect_convergence(seconds: float = 0.3) -> dict[str, Any]:
    """W1-L RMS and kurtosis with a 1 mm outer defect at Δt and Δt/2 (no sensor noise, no
    background: only what the integration computes)."""
    results: dict[str, Any] = {}
    for steps in (4, 8):
        scenario = dataclasses.replace(
            load_scenario("outer-1mm-300kmh-fra6"),
            sensor=SensorParameters(steps_per_sample=steps, noise_rms_m_s2=0.0),
            background=BackgroundParameters(rms_m_s2=0.0),
        )
        x = Simulation(scenario).advance(seconds).accel_vertical[0]
        results[f"steps_{steps}"] = {
            "rms": float(_rms(x)),
            "kurtosis": float(scipy.stats.kurtosis(x, fisher=False)),
        }
    results["rms_change_percent"] = (
        results["steps_8"]["rms"] / results["steps_4"]["rms"] - 1
    ) * 100
    return results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("docs/images"))
    parser.add_argument("--stability-s", type=float, default=60.0)
    parser.add_argument("--healthy-s", type=float, default=10.0)
    parser.add_argument("--bearings-s", type=float, default=4.0)
    parser.add_argument("--only", choices=["bearings"], help="run only this part")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    if args.only == "bearings":
        summary = {
            "bearings": bearings_in_the_car(args.out, args.bearings_s),
            "defect_convergence": defect_convergence(),
        }
    else:
        summary = {
            "static_and_modes": static_and_modes(),
            "irregularity": irregularity_psd(args.out),
            "seam": seam(args.out),
            "convergence": convergence(args.out),
            "healthy": healthy(args.out, args.healthy_s),
            "stability": stability(args.out, args.stability_s),
            "bearings": bearings_in_the_car(args.out, args.bearings_s),
            "defect_convergence": defect_convergence(),
        }
    print(json.dumps(summary, indent=2))


if __name__ == "__main__":
    main()
