"""Linearised eigen-analysis of the model and the stability limit of Zhai's method.

Around the static equilibrium, K = −∂F/∂x by central differences of the compiled force
evaluation, M the diagonal mass; the undamped modes solve K·φ = ω²·M·φ. The vertical-plane
subsystem (vehicle z and pitch, rail vertical modes, slab modes) is symmetric and gives the
body and track modes of design §9.3, identified by where their kinetic energy lies.

Zhai's method on ẍ = −ω²x: with state (x_n, v_n, a_{n−1}) the step is linear, z_{n+1} =
T(ωΔt)·z_n; it is stable while the spectral radius of T stays ≤ 1, i.e. for ωΔt below
``zhai_stability_limit()`` (≈ 1.0 for ψ = φ = ½: computed, not assumed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from simulator.equilibrium import force_jacobian
from simulator.run import Simulation
from simulator.track.profile import FINE_STEP_M
from simulator.vehicle.bodies import PITCH, Z


def zhai_amplification(omega_dt: float, psi: float = 0.5, phi: float = 0.5) -> np.ndarray:
    """T with (x, v·Δt, a_{n−1}·Δt²)_{n+1} = T·(x, v·Δt, a_{n−1}·Δt²)_n for ẍ = −ω²x."""
    w2 = omega_dt**2
    return np.array(
        [
            [1.0 - (0.5 + psi) * w2, 1.0, -psi],
            [-(1.0 + phi) * w2, 1.0, -phi],
            [-w2, 0.0, 0.0],
        ]
    )


def zhai_stability_limit(psi: float = 0.5, phi: float = 0.5) -> float:
    """Largest ωΔt with spectral radius ≤ 1 (bisection)."""

    def stable(w: float) -> bool:
        return max(abs(np.linalg.eigvals(zhai_amplification(w, psi, phi)))) <= 1.0 + 1e-9

    lo, hi = 0.01, 4.0
    if not stable(lo):
        raise ValueError("Zhai's method unstable even for tiny steps with these ψ, φ")
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo


@dataclass(frozen=True)
class ModalAnalysis:
    frequencies_hz: np.ndarray  # (n,) undamped, ascending
    energy_fractions: dict[str, np.ndarray]  # group → (n,) share of kinetic energy
    max_frequency_full_hz: float  # stiffest mode of the whole model (all DOF)

    def dominant(self, group: str, band_hz: tuple[float, float] = (0.0, math.inf)) -> float:
        """Frequency of the mode in ``band_hz`` with the largest energy share in ``group``."""
        lo, hi = band_hz
        mask = (self.frequencies_hz >= lo) & (self.frequencies_hz <= hi)
        if not mask.any():
            raise ValueError(f"no mode in {band_hz} Hz")
        share = np.where(mask, self.energy_fractions[group], -1.0)
        return float(self.frequencies_hz[int(np.argmax(share))])


def stiffness_matrix(sim: Simulation, columns: np.ndarray) -> np.ndarray:
    """K[:, columns] = −∂F/∂x at the simulation's current state (standstill)."""
    n = sim.assembled.n_state
    out = np.empty((n, len(columns)))
    step = np.full(len(columns), 1e-8)
    force_jacobian(
        sim.assembled.model,
        sim._scratch,
        sim.x.copy(),
        np.zeros(n),
        0.0,
        0.0,
        sim._irr,
        sim._irr_x0,
        FINE_STEP_M,
        columns,
        step,
        False,
        out,
    )
    return -out


def modal_analysis(sim: Simulation) -> ModalAnalysis:
    """Vertical-plane modes of ``sim`` at its static equilibrium, plus the stiffest mode."""
    index = sim.assembled.index
    table = index.dof_table
    groups: dict[str, list[int]] = {
        "carbody": [],
        "carbody-pitch": [],
        "frame": [],
        "frame-pitch": [],
        "wheelset": [],
        "axlebox": [],
    }
    for i, body in enumerate(index.bodies):
        groups.setdefault(body.kind, []).append(int(table[i, Z]))
        if body.kind in ("carbody", "frame"):
            groups[f"{body.kind}-pitch"].append(int(table[i, PITCH]))
    rail = [
        j
        for name, (start, length) in index.track_blocks.items()
        if name.endswith("vertical") and name.startswith("rail")
        for j in range(start, start + length)
    ]
    start, length = index.track_blocks["slab-vertical"]
    groups["rail"] = rail
    groups["slab"] = list(range(start, start + length))
    dofs = np.array(sorted(j for g in groups.values() for j in g), dtype=np.int64)
    k_full = stiffness_matrix(sim, dofs)[dofs]
    k_sym = 0.5 * (k_full + k_full.T)
    mass = 1.0 / sim.assembled.model.inv_mass[dofs]
    eigvals, vectors = scipy.linalg.eigh(k_sym, np.diag(mass))
    freqs = np.sqrt(np.clip(eigvals, 0.0, None)) / (2 * math.pi)
    energy = mass[:, None] * vectors**2
    energy /= energy.sum(axis=0, keepdims=True)
    position = {int(d): i for i, d in enumerate(dofs)}
    fractions = {
        name: energy[[position[j] for j in members]].sum(axis=0) for name, members in groups.items()
    }
    fractions["pinned-pinned"] = _harmonic_share(sim, energy, position, rail)
    return ModalAnalysis(freqs, fractions, _max_frequency_hz(sim))


def _harmonic_share(sim: Simulation, energy, position, rail) -> np.ndarray:
    """Share of kinetic energy in the rail harmonic whose wavelength is twice the spacing."""
    model = sim.assembled.model
    n_fast = model.fastening_shapes.shape[0]
    harmonic = n_fast // 2
    picks = []
    n_m = model.n_modes
    for j in rail:
        local = (j - model.rail_start) % n_m
        if local in (2 * harmonic - 1, 2 * harmonic):
            picks.append(position[j])
    return energy[picks].sum(axis=0)


def _max_frequency_hz(sim: Simulation) -> float:
    """Highest undamped frequency of the whole model (generalised eigenvalues of K, M)."""
    n = sim.assembled.n_state
    columns = np.arange(n, dtype=np.int64)
    k_full = stiffness_matrix(sim, columns)
    inv_sqrt_m = np.sqrt(sim.assembled.model.inv_mass)
    scaled = inv_sqrt_m[:, None] * k_full * inv_sqrt_m[None, :]
    eig = np.linalg.eigvals(scaled)
    return float(np.sqrt(np.max(np.abs(eig))) / (2 * math.pi))
