"""Modes of a rail on a ring track (periodic Euler–Bernoulli beam / torsion bar).

On a ring of length L the modes are φ_0 = 1, and cos(k_n·s), sin(k_n·s) with
k_n = 2πn/L, n = 1…N. They are exactly periodic, so a wheel crossing s = L → 0 sees no
seam. Per unit length m (bending) or ρ·Ip (torsion), the modal mass is m·L for n = 0
and m·L/2 otherwise; the free-beam modal stiffness is EI·k⁴·M_n (bending) and
GJ·k²·M_n/(ρIp)·ρIp (torsion) — the supports (fastenings) are discrete elements added in
the force evaluation. Truncation: n ≤ N = floor(L / λ_min), λ_min the shortest wavelength.

Mode order in a block: [φ_0, cos k_1 s, sin k_1 s, cos k_2 s, sin k_2 s, …].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from simulator.parameters import TrackParameters
from simulator.step_kernel import step_kernel


@dataclass(frozen=True)
class RailModes:
    """Modal properties of the rail blocks (vertical, lateral, torsion share the shapes)."""

    period_m: float
    wavenumbers_rad_m: np.ndarray  # (n_modes,), k of each mode (0 for φ_0)
    mass_vertical_kg: np.ndarray  # modal masses for vertical and lateral bending
    stiffness_vertical_n_m: np.ndarray
    stiffness_lateral_n_m: np.ndarray
    inertia_torsion_kg_m2: np.ndarray
    stiffness_torsion_n_m: np.ndarray

    @property
    def n_modes(self) -> int:
        return len(self.wavenumbers_rad_m)


def harmonics_for(track: TrackParameters) -> int:
    """Highest harmonic n kept: the shortest wavelength L/n ≥ λ_min."""
    n = math.floor(track.period_m / track.shortest_wavelength_m + 1e-9)
    if n < 1:
        raise ValueError("the track period must exceed the shortest rail wavelength")
    return n


def rail_modes(track: TrackParameters) -> RailModes:
    """The truncated modal basis of one rail on the ring of ``track``."""
    rail = track.rail
    period = track.period_m
    n_max = harmonics_for(track)
    k = np.zeros(2 * n_max + 1)
    for n in range(1, n_max + 1):
        k[2 * n - 1] = k[2 * n] = 2 * math.pi * n / period
    mass = np.full(k.shape, rail.mass_per_length_kg_m * period / 2)
    mass[0] *= 2
    polar = rail.density_kg_m3 * (rail.vertical_inertia_m4 + rail.lateral_inertia_m4)
    inertia = mass / rail.mass_per_length_kg_m * polar
    return RailModes(
        period_m=period,
        wavenumbers_rad_m=k,
        mass_vertical_kg=mass,
        stiffness_vertical_n_m=rail.young_modulus_pa
        * rail.vertical_inertia_m4
        * k**4
        * mass
        / rail.mass_per_length_kg_m,
        stiffness_lateral_n_m=rail.young_modulus_pa
        * rail.lateral_inertia_m4
        * k**4
        * mass
        / rail.mass_per_length_kg_m,
        inertia_torsion_kg_m2=inertia,
        stiffness_torsion_n_m=rail.shear_modulus_pa
        * rail.torsion_constant_m4
        * k**2
        * inertia
        / polar,
    )


def mode_shapes(n_harmonics: int, period_m: float, s_m: np.ndarray) -> np.ndarray:
    """(len(s), 2N+1) values of the ring modes at positions s (m)."""
    s = np.asarray(s_m, dtype=float)
    out = np.empty((len(s), 2 * n_harmonics + 1))
    out[:, 0] = 1.0
    for n in range(1, n_harmonics + 1):
        angle = 2 * math.pi * n * s / period_m
        out[:, 2 * n - 1] = np.cos(angle)
        out[:, 2 * n] = np.sin(angle)
    return out


@step_kernel(fastmath=True)
def shapes_at(s_m, period_m, out):
    """Fill ``out`` (2N+1) with the ring mode values at s by angle addition,
    e^{i(n+4)θ} = e^{inθ}·e^{i4θ}, in four interleaved chains (n ≡ 1, 2, 3, 4 mod 4) so that
    the products do not wait on each other (one chain of N multiplications is latency-bound)."""
    theta = 2.0 * math.pi * s_m / period_m
    c1 = math.cos(theta)
    s1 = math.sin(theta)
    out[0] = 1.0
    n_h = (out.shape[0] - 1) // 2
    c2 = c1 * c1 - s1 * s1
    s2 = 2.0 * s1 * c1
    c3 = c2 * c1 - s2 * s1
    s3 = s2 * c1 + c2 * s1
    c4 = c2 * c2 - s2 * s2
    s4 = 2.0 * s2 * c2
    ca, sa, cb, sb, cc, sc, cd, sd = c1, s1, c2, s2, c3, s3, c4, s4
    n = 1
    while n + 3 <= n_h:
        out[2 * n - 1] = ca
        out[2 * n] = sa
        out[2 * n + 1] = cb
        out[2 * n + 2] = sb
        out[2 * n + 3] = cc
        out[2 * n + 4] = sc
        out[2 * n + 5] = cd
        out[2 * n + 6] = sd
        ca, sa = ca * c4 - sa * s4, sa * c4 + ca * s4
        cb, sb = cb * c4 - sb * s4, sb * c4 + cb * s4
        cc, sc = cc * c4 - sc * s4, sc * c4 + cc * s4
        cd, sd = cd * c4 - sd * s4, sd * c4 + cd * s4
        n += 4
    if n <= n_h:
        out[2 * n - 1] = ca
        out[2 * n] = sa
    if n + 1 <= n_h:
        out[2 * n + 1] = cb
        out[2 * n + 2] = sb
    if n + 2 <= n_h:
        out[2 * n + 3] = cc
        out[2 * n + 4] = sc
