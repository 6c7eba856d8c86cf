"""Slab modes: a free–free Kirchhoff plate by Rayleigh–Ritz on products of beam functions.

Basis: X_i(x)·Y_j(y) with X_i the free–free beam functions over the slab length (rigid
translation, rigid pitch, first two bending modes, βL = 4.7300, 7.8532) and Y_j those over
the width (translation, roll, first bending). Plate strain energy (D = E·h³/(12(1−ν²))):
    U = D/2 ∫∫ [w_xx² + w_yy² + 2ν·w_xx·w_yy + 2(1−ν)·w_xy²] dA,
kinetic energy ρh/2 ∫∫ ẇ² dA. The Ritz stiffness and mass matrices are diagonalised once:
the slab DOF are the resulting mass-normalised modes (modal mass 1 kg), elastic and rigid.
Lateral slab motion is one rigid translation per slab.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from simulator.parameters import SlabParameters

FREE_FREE_BETA_L = (4.730040744862704, 7.853204624095838)
QUADRATURE_POINTS = 200


def free_free_beam_functions(xi: np.ndarray, n_elastic: int) -> tuple[np.ndarray, np.ndarray]:
    """Values and 2nd derivatives (w.r.t. ξ ∈ [0, 1]) of [1, √3(2ξ−1), elastic modes…]."""
    values = [np.ones_like(xi), math.sqrt(3.0) * (2 * xi - 1)]
    second = [np.zeros_like(xi), np.zeros_like(xi)]
    for beta in FREE_FREE_BETA_L[:n_elastic]:
        sigma = (math.cosh(beta) - math.cos(beta)) / (math.sinh(beta) - math.sin(beta))
        b = beta * xi
        values.append(np.cosh(b) + np.cos(b) - sigma * (np.sinh(b) + np.sin(b)))
        second.append(beta**2 * (np.cosh(b) - np.cos(b) - sigma * (np.sinh(b) - np.sin(b))))
    return np.array(values), np.array(second)


def _first_derivative(values: np.ndarray, xi: np.ndarray) -> np.ndarray:
    return np.gradient(values, xi, axis=1)


@dataclass(frozen=True)
class SlabModes:
    """Mass-normalised vertical modes of one slab."""

    frequencies_hz: np.ndarray  # (n,)
    basis_x: int
    basis_y: int
    coefficients: np.ndarray  # (n_basis, n_modes): mode = Σ coefficient·X_i·Y_j
    mass_kg: float

    @property
    def n_modes(self) -> int:
        return len(self.frequencies_hz)

    @property
    def stiffness_n_m(self) -> np.ndarray:
        """Modal stiffness ω² (modal mass 1 kg)."""
        return (2 * math.pi * self.frequencies_hz) ** 2


def slab_modes(slab: SlabParameters, elastic_x: int = 2, elastic_y: int = 1) -> SlabModes:
    """Rayleigh–Ritz modes of the free–free slab (rigid modes have frequency 0)."""
    length, width, h = slab.length_m, slab.width_m, slab.thickness_m
    nu = slab.poisson_ratio
    rigidity = slab.young_modulus_pa * h**3 / (12 * (1 - nu**2))
    rho_h = slab.density_kg_m3 * h
    xi = np.linspace(0.0, 1.0, QUADRATURE_POINTS)
    fx, fx2 = free_free_beam_functions(xi, elastic_x)
    fy, fy2 = free_free_beam_functions(xi, elastic_y)
    fx1 = _first_derivative(fx, xi) / length
    fy1 = _first_derivative(fy, xi) / width
    fx2 = fx2 / length**2
    fy2 = fy2 / width**2

    def integral(a: np.ndarray, b: np.ndarray, span: float) -> np.ndarray:
        return np.trapezoid(a[:, None, :] * b[None, :, :], xi, axis=2) * span

    ix = {
        "00": integral(fx, fx, length),
        "22": integral(fx2, fx2, length),
        "02": integral(fx, fx2, length),
        "11": integral(fx1, fx1, length),
    }
    iy = {
        "00": integral(fy, fy, width),
        "22": integral(fy2, fy2, width),
        "02": integral(fy, fy2, width),
        "11": integral(fy1, fy1, width),
    }
    mass = rho_h * np.kron(ix["00"], iy["00"])
    stiff = rigidity * (
        np.kron(ix["22"], iy["00"])
        + np.kron(ix["00"], iy["22"])
        + nu * (np.kron(ix["02"], iy["02"].T) + np.kron(ix["02"].T, iy["02"]))
        + 2 * (1 - nu) * np.kron(ix["11"], iy["11"])
    )
    stiff = 0.5 * (stiff + stiff.T)
    mass = 0.5 * (mass + mass.T)
    eigvals, vectors = scipy.linalg.eigh(stiff, mass)
    eigvals = np.clip(eigvals, 0.0, None)
    return SlabModes(
        frequencies_hz=np.sqrt(eigvals) / (2 * math.pi),
        basis_x=fx.shape[0],
        basis_y=fy.shape[0],
        coefficients=vectors,
        mass_kg=slab.density_kg_m3 * length * width * h,
    )


def slab_shapes_at(
    modes: SlabModes, slab: SlabParameters, x_m: np.ndarray, y_m: np.ndarray
) -> np.ndarray:
    """(n_points, n_modes) mode values at slab-local points (x from the slab's start edge,
    y from its centre line)."""
    xi_x = np.asarray(x_m, dtype=float) / slab.length_m
    xi_y = np.asarray(y_m, dtype=float) / slab.width_m + 0.5
    if np.any((xi_x < 0) | (xi_x > 1) | (xi_y < 0) | (xi_y > 1)):
        raise ValueError("slab points must lie on the slab")
    fx, _ = free_free_beam_functions(xi_x, modes.basis_x - 2)
    fy, _ = free_free_beam_functions(xi_y, modes.basis_y - 2)
    basis = (fx[:, None, :] * fy[None, :, :]).reshape(-1, len(xi_x))
    return basis.T @ modes.coefficients
