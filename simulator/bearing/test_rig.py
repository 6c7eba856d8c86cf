"""Compiled single-axlebox test rig for the bearing, integrated with Zhai's explicit method.

Bodies: the journal (wheelset axle end, mass m_j, x/y/z) loaded by a prescribed force
F(t) = F_static + F_dyn(t) and spinning at a prescribed rate; the axlebox (mass m_a,
x/y/z) on the primary suspension to ground, preloaded so that it carries F_static. The
bearing (``bearing_force``) connects them. The run starts at the static solution of
``load_zone.solve_load_zone``. Zhai's method (design §7):
X(n+1) = X + V·Δt + (½ + ψ)·A·Δt² − ψ·A(n−1)·Δt², V(n+1) = V + (1 + φ)·A·Δt − φ·A(n−1)·Δt,
ψ = φ = ½ (0 on the first step). The axlebox acceleration is decimated to the sensor rate
with a zero-phase FIR anti-alias filter.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
from scipy import signal

from simulator.bearing.load_zone import solve_load_zone
from simulator.bearing.tapered_roller import N_ROLLERS, bearing_force
from simulator.parameters import AxleboxParameters, PrimarySuspension, WheelsetParameters

SENSOR_RATE_HZ = 25600.0


_PRIMARY = PrimarySuspension()


@dataclass(frozen=True)
class AxleboxRig:
    """Rig parameters, SI units; defaults from the vehicle's parameter file (design §8)."""

    journal_mass_kg: float = 0.5 * WheelsetParameters().mass_kg
    axlebox_mass_kg: float = AxleboxParameters().mass_kg
    primary_stiffness_n_m: tuple[float, float, float] = (
        _PRIMARY.stiffness_x_n_m,
        _PRIMARY.stiffness_y_n_m,
        _PRIMARY.stiffness_z_n_m,
    )
    primary_damping_n_s_m: tuple[float, float, float] = (
        _PRIMARY.damping_x_n_s_m,
        _PRIMARY.damping_y_n_s_m,
        _PRIMARY.damping_z_n_s_m,
    )
    decimation: int = 4  # integration steps per sensor sample: Δt = 1/(4·25.6 kHz)

    def __post_init__(self) -> None:
        if not (self.journal_mass_kg > 0 and self.axlebox_mass_kg > 0):
            raise ValueError("rig masses must be positive")
        if len(self.primary_stiffness_n_m) != 3 or len(self.primary_damping_n_s_m) != 3:
            raise ValueError("primary stiffness and damping need three components (x, y, z)")
        if self.decimation < 1:
            raise ValueError(f"decimation must be >= 1, got {self.decimation}")

    @property
    def time_step_s(self) -> float:
        """Integration step Δt, s."""
        return 1.0 / (SENSOR_RATE_HZ * self.decimation)


@dataclass(frozen=True)
class RigRun:
    """Rig output at the sensor rate: axlebox acceleration (m/s², [n, 3]) and bearing force."""

    sample_rate_hz: float
    axlebox_accel_m_s2: np.ndarray
    bearing_force_n: np.ndarray

    @property
    def time_s(self) -> np.ndarray:
        """Sample times, s."""
        return np.arange(self.axlebox_accel_m_s2.shape[0]) / self.sample_rate_hz


@numba.njit(cache=True)
def _integrate(
    masses_kg: np.ndarray,
    primary_stiffness_n_m: np.ndarray,
    primary_damping_n_s_m: np.ndarray,
    static_load_n: np.ndarray,
    dynamic_load_n: np.ndarray,
    bearing_params: np.ndarray,
    defects: np.ndarray,
    journal_start_m: np.ndarray,
    shaft_rate_rad_s: float,
    dt_s: float,
    out_accel: np.ndarray,
    out_force: np.ndarray,
) -> None:
    """Zhai's explicit integration; state (journal x, y, z, axlebox x, y, z) from rest."""
    n_dof = 6
    x = np.zeros(n_dof)
    x[:3] = journal_start_m
    v = np.zeros(n_dof)
    a = np.zeros(n_dof)
    a_prev = np.zeros(n_dof)
    rel_disp = np.zeros(3)
    rel_vel = np.zeros(3)
    force = np.zeros(3)
    roller_loads = np.zeros((2, int(bearing_params[N_ROLLERS])))
    for n in range(dynamic_load_n.shape[0]):
        for i in range(3):
            rel_disp[i] = x[i] - x[3 + i]
            rel_vel[i] = v[i] - v[3 + i]
        shaft_angle = shaft_rate_rad_s * n * dt_s
        bearing_force(
            bearing_params,
            defects,
            rel_disp,
            rel_vel,
            shaft_angle,
            shaft_rate_rad_s,
            force,
            roller_loads,
        )
        for i in range(3):
            journal = static_load_n[i] + dynamic_load_n[n, i] - force[i]
            primary = (
                -static_load_n[i]
                - primary_stiffness_n_m[i] * x[3 + i]
                - primary_damping_n_s_m[i] * v[3 + i]
            )
            a[i] = journal / masses_kg[i]
            a[3 + i] = (force[i] + primary) / masses_kg[3 + i]
            out_accel[n, i] = a[3 + i]
            out_force[n, i] = force[i]
        weight = 0.0 if n == 0 else 0.5
        for i in range(n_dof):
            x[i] += v[i] * dt_s + ((0.5 + weight) * a[i] - weight * a_prev[i]) * dt_s * dt_s
            v[i] += ((1.0 + weight) * a[i] - weight * a_prev[i]) * dt_s
            a_prev[i] = a[i]


def run_rig(
    rig: AxleboxRig,
    bearing_params: np.ndarray,
    defects: np.ndarray,
    static_load_n: np.ndarray,
    dynamic_load_n: np.ndarray,
    shaft_rate_rad_s: float,
) -> RigRun:
    """Run the rig for len(dynamic_load_n) steps of ``rig.time_step_s``.

    static_load_n (3,): constant force on the journal, N (e.g. (0, 0, Fr): the rail pushes
    it up); dynamic_load_n (n_steps, 3): its time-varying part, N.
    """
    static = np.asarray(static_load_n, dtype=float)
    dynamic = np.ascontiguousarray(dynamic_load_n, dtype=float)
    if static.shape != (3,) or dynamic.ndim != 2 or dynamic.shape[1] != 3:
        raise ValueError("static_load_n must be (3,) and dynamic_load_n (n_steps, 3)")
    if dynamic.shape[0] < 16 * rig.decimation:
        raise ValueError(f"need at least {16 * rig.decimation} steps, got {dynamic.shape[0]}")
    start = solve_load_zone(bearing_params, defects[:0], static).rel_disp_m
    masses = np.array([rig.journal_mass_kg] * 3 + [rig.axlebox_mass_kg] * 3)
    accel = np.zeros_like(dynamic)
    force = np.zeros_like(dynamic)
    _integrate(
        masses,
        np.array(rig.primary_stiffness_n_m, dtype=float),
        np.array(rig.primary_damping_n_s_m, dtype=float),
        static,
        dynamic,
        bearing_params,
        np.ascontiguousarray(defects, dtype=float),
        start,
        float(shaft_rate_rad_s),
        rig.time_step_s,
        accel,
        force,
    )
    if rig.decimation > 1:
        accel = signal.decimate(accel, rig.decimation, ftype="fir", axis=0, zero_phase=True)
        force = force[:: rig.decimation]
    return RigRun(SENSOR_RATE_HZ, accel, force)


def random_vertical_load_n(
    n_steps: int,
    dt_s: float,
    rms_n: float,
    band_hz: tuple[float, float] = (20.0, 2000.0),
    seed: int = 0,
) -> np.ndarray:
    """Seeded band-limited Gaussian vertical force (n_steps, 3), N: a stand-in for the
    wheel–rail excitation (4th-order Butterworth band-pass of white noise, scaled to rms_n).
    """
    rng = np.random.default_rng(seed)
    sos = signal.butter(4, band_hz, btype="bandpass", fs=1.0 / dt_s, output="sos")
    vertical = signal.sosfilt(sos, rng.standard_normal(n_steps))
    load = np.zeros((n_steps, 3))
    load[:, 2] = vertical * rms_n / np.sqrt(np.mean(vertical**2))
    return load
