"""Figures and indicator table of ``docs/validation.md`` (part 2), from the single-axlebox rig.

Run: ``.venv/bin/python -m simulator.bearing.validation docs/images`` (about 10 s).
Writes bearing_load_zone.png, bearing_time_signals.png, bearing_envelope_spectra.png,
bearing_indicators.png and bearing_mesh_stiffness.png, and prints the RMS/kurtosis table.
"""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from simulator.bearing.defects import N_COLUMNS, Race, RacewayDefect, pack_defects
from simulator.bearing.geometry import TaperedRollerBearing, bpfi_hz, bpfo_hz
from simulator.bearing.load_zone import solve_load_zone, stribeck_max_roller_load_n
from simulator.bearing.tapered_roller import pack_params
from simulator.bearing.test_rig import AxleboxRig, RigRun, random_vertical_load_n, run_rig
from simulator.transmission.gear_mesh import HelicalGearPair, mesh_stiffness_n_m
from simulator.transmission.gear_mesh import pack_params as pack_gear_params

SPEED_M_S = 300 / 3.6
WHEEL_RADIUS_M = 0.46
SHAFT_RATE_RAD_S = SPEED_M_S / WHEEL_RADIUS_M
STATIC_LOAD_N = np.array([0.0, 0.0, 60e3])
EXCITATION_RMS_N = 700.0
DURATION_S = 1.0
SETTLE_S = 0.05
WIDTHS_M = (0.4e-3, 0.6e-3, 1.0e-3)
ENVELOPE_BAND_HZ = (1000.0, 10000.0)


def squared_envelope_spectrum(x: np.ndarray, fs: float) -> tuple[np.ndarray, np.ndarray]:
    """Squared envelope spectrum: FFT band-pass to ENVELOPE_BAND_HZ, |analytic|², its spectrum."""
    spectrum = np.fft.fft(x - x.mean())
    freqs = np.fft.fftfreq(x.size, 1.0 / fs)
    band = (freqs >= ENVELOPE_BAND_HZ[0]) & (freqs <= ENVELOPE_BAND_HZ[1])
    envelope = np.abs(np.fft.ifft(np.where(band, 2.0 * spectrum, 0.0))) ** 2
    envelope -= envelope.mean()
    power = np.abs(np.fft.rfft(envelope * np.hanning(envelope.size))) ** 2
    return np.fft.rfftfreq(envelope.size, 1.0 / fs), power


def rig_cases() -> dict[str, RigRun]:
    """Healthy and 0.4/0.6/1.0 mm inner and outer defects, same seeded excitation."""
    rig = AxleboxRig()
    params = pack_params(TaperedRollerBearing())
    excitation = random_vertical_load_n(
        int(DURATION_S / rig.time_step_s), rig.time_step_s, EXCITATION_RMS_N, seed=0
    )
    cases = {"healthy": np.zeros((0, N_COLUMNS))}
    for race in Race:
        for width in WIDTHS_M:
            cases[f"{race.name.lower()} {width * 1e3:.1f} mm"] = pack_defects(
                [RacewayDefect(race, width)]
            )
    return {
        name: run_rig(rig, params, defects, STATIC_LOAD_N, excitation, SHAFT_RATE_RAD_S)
        for name, defects in cases.items()
    }


def vertical(run: RigRun) -> np.ndarray:
    return run.axlebox_accel_m_s2[int(SETTLE_S * run.sample_rate_hz) :, 2]


def indicator_table(runs: dict[str, RigRun]) -> list[tuple[str, float, float]]:
    """(case, RMS m/s², kurtosis) of the vertical axlebox acceleration."""
    rows = []
    for name, run in runs.items():
        x = vertical(run)
        centred = x - x.mean()
        kurtosis = float(np.mean(centred**4) / np.mean(centred**2) ** 2)
        rows.append((name, float(np.sqrt(np.mean(x**2))), kurtosis))
    return rows


def plot_load_zone(path: Path) -> None:
    bearing = TaperedRollerBearing()
    fig, ax = plt.subplots(figsize=(7, 4))
    for clearance in (0.0, 0.02e-3, 0.05e-3, 0.1e-3):
        params = pack_params(replace(bearing, clearance_m=clearance))
        zone = solve_load_zone(params, np.zeros((0, N_COLUMNS)), STATIC_LOAD_N)
        psi = np.degrees(np.angle(np.exp(1j * zone.roller_azimuth_rad[0])))
        order = np.argsort(psi)
        ax.plot(
            psi[order],
            zone.roller_loads_n[0][order] / 1e3,
            "o-",
            ms=3,
            label=f"g = {clearance * 1e3:.2f} mm",
        )
    q_max = stribeck_max_roller_load_n(STATIC_LOAD_N[2] / 2, 21, bearing.contact_angle_outer_rad)
    ax.axhline(q_max / 1e3, color="k", ls=":", label="4.08·Fr/(Z·cos α)")
    ax.set(
        xlabel="roller azimuth ψ from +z (deg)",
        ylabel="roller load Q (kN)",
        title="Load zone, row 1, Fr = 60 kN per bearing",
    )
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


SHOWN = ("healthy", "outer 0.4 mm", "outer 1.0 mm", "inner 0.4 mm", "inner 1.0 mm")


def plot_time_signals(runs: dict[str, RigRun], path: Path) -> None:
    fig, axes = plt.subplots(len(SHOWN), 1, figsize=(8, 9), sharex=True)
    for ax, name in zip(axes, SHOWN, strict=True):
        x = vertical(runs[name])
        t = np.arange(x.size) / runs[name].sample_rate_hz + SETTLE_S
        shown = t < SETTLE_S + 0.1
        ax.plot(t[shown] * 1e3, x[shown], lw=0.6)
        ax.set_ylabel("m/s²")
        ax.set_title(name, fontsize=9)
    axes[-1].set_xlabel("time (ms)")
    fig.suptitle("Vertical axlebox acceleration, rig at 300 km/h, 60 kN")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_envelope_spectra(runs: dict[str, RigRun], path: Path) -> None:
    bearing = TaperedRollerBearing()
    fr = SHAFT_RATE_RAD_S / (2 * np.pi)
    fig, axes = plt.subplots(len(SHOWN), 1, figsize=(8, 9), sharex=True)
    for ax, name in zip(axes, SHOWN, strict=True):
        freqs, power = squared_envelope_spectrum(vertical(runs[name]), runs[name].sample_rate_hz)
        shown = freqs < 1200
        ax.semilogy(freqs[shown], power[shown], lw=0.6)
        fault = bpfi_hz(bearing, fr) if name.startswith("inner") else bpfo_hz(bearing, fr)
        for k in (1, 2, 3):
            ax.axvline(k * fault, color="r", ls=":", lw=0.8)
        ax.set_title(
            f"{name} (dotted: kinematic {'BPFI' if 'inner' in name else 'BPFO'} × k)", fontsize=9
        )
    axes[-1].set_xlabel("frequency (Hz)")
    fig.suptitle(
        f"Squared envelope spectra ({ENVELOPE_BAND_HZ[0]:g}–{ENVELOPE_BAND_HZ[1]:g} Hz band)"
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_indicators(rows: list[tuple[str, float, float]], path: Path) -> None:
    table = {name: (rms, kurt) for name, rms, kurt in rows}
    sizes = [0.0, *[w * 1e3 for w in WIDTHS_M]]
    fig, (ax_rms, ax_kurt) = plt.subplots(1, 2, figsize=(9, 3.5))
    for race in ("inner", "outer"):
        names = ["healthy"] + [f"{race} {s:.1f} mm" for s in sizes[1:]]
        ax_rms.plot(sizes, [table[n][0] for n in names], "o-", label=race)
        ax_kurt.plot(sizes, [table[n][1] for n in names], "o-", label=race)
    ax_rms.set(xlabel="defect width (mm)", ylabel="RMS (m/s²)")
    ax_kurt.set(xlabel="defect width (mm)", ylabel="kurtosis")
    ax_rms.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_mesh_stiffness(path: Path) -> None:
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for helix_deg in (0.0, 10.0, 20.0):
        pair = HelicalGearPair(helix_angle_rad=np.radians(helix_deg), harmonics=40)
        params = pack_gear_params(pair)
        cycles = np.linspace(0.0, 3.0, 900)
        k = [mesh_stiffness_n_m(params, 2 * np.pi * c / pair.gear_teeth) for c in cycles]
        ax.plot(cycles, np.array(k) / 1e9, label=f"β = {helix_deg:g}°")
    ax.set(
        xlabel="mesh cycles",
        ylabel="mesh stiffness (GN/m)",
        title="Time-varying mesh stiffness, 29:81 pair (Fourier series, 40 harmonics)",
    )
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(out_dir: str) -> None:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    runs = rig_cases()
    rows = indicator_table(runs)
    plot_load_zone(out / "bearing_load_zone.png")
    plot_time_signals(runs, out / "bearing_time_signals.png")
    plot_envelope_spectra(runs, out / "bearing_envelope_spectra.png")
    plot_indicators(rows, out / "bearing_indicators.png")
    plot_mesh_stiffness(out / "bearing_mesh_stiffness.png")
    print("| case | RMS (m/s²) | kurtosis |\n|---|---|---|")
    for name, rms, kurt in rows:
        print(f"| {name} | {rms:.2f} | {kurt:.2f} |")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "docs/images")
