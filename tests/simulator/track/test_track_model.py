"""Rails on the ring, slab plate modes, and the compiled track forces against a dense model."""

from __future__ import annotations

import math

import numpy as np
import pytest

from simulator.bearing import tapered_roller
from simulator.bearing.geometry import TaperedRollerBearing
from simulator.forces import _track_forces, make_scratch
from simulator.model import assemble
from simulator.parameters import (
    ContactParameters,
    SlabParameters,
    TrackParameters,
    VehicleParameters,
)
from simulator.track.rail_modes import harmonics_for, mode_shapes, rail_modes, shapes_at
from simulator.track.slab import slab_modes, slab_shapes_at


def test_ring_modes_are_periodic_and_reach_2_khz() -> None:
    track = TrackParameters()
    n_h = harmonics_for(track)
    s = np.array([0.1, 7.3, 29.9])
    np.testing.assert_allclose(
        mode_shapes(n_h, track.period_m, s),
        mode_shapes(n_h, track.period_m, s + track.period_m),
        atol=1e-9,
    )
    modes = rail_modes(track)
    top_hz = math.sqrt(modes.stiffness_vertical_n_m[-1] / modes.mass_vertical_kg[-1]) / (
        2 * math.pi
    )
    assert top_hz >= 2000.0


def test_compiled_shapes_equal_the_direct_formula() -> None:
    track = TrackParameters()
    n_h = harmonics_for(track)
    out = np.empty(2 * n_h + 1)
    for s in (0.0, 3.7, 17.123, 30.2):
        shapes_at(s, track.period_m, out)
        np.testing.assert_allclose(out, mode_shapes(n_h, track.period_m, [s])[0], atol=1e-12)


def test_slab_has_three_rigid_modes_and_beam_like_bending() -> None:
    slab = SlabParameters()
    modes = slab_modes(slab)
    assert np.sum(modes.frequencies_hz < 1e-3) == 3  # bounce, pitch, roll
    # first longitudinal bending ≈ free–free beam: (4.730/L)²·√(EI/ρA)
    inertia = slab.width_m * slab.thickness_m**3 / 12
    area = slab.width_m * slab.thickness_m
    beam_hz = (
        (4.730 / slab.length_m) ** 2
        * math.sqrt(slab.young_modulus_pa * inertia / (slab.density_kg_m3 * area))
        / (2 * math.pi)
    )
    elastic = modes.frequencies_hz[modes.frequencies_hz > 1e-3]
    assert np.min(np.abs(elastic - beam_hz)) / beam_hz < 0.1
    # mass normalised: Σ over a fine grid of ρh·φ² dA = 1
    nx, ny = 200, 100  # midpoint rule
    x, y = np.meshgrid(
        (np.arange(nx) + 0.5) * slab.length_m / nx,
        (np.arange(ny) + 0.5) * slab.width_m / ny - slab.width_m / 2,
    )
    phi = slab_shapes_at(modes, slab, x.ravel(), y.ravel())
    area_elem = slab.length_m * slab.width_m / phi.shape[0]
    generalised = slab.density_kg_m3 * slab.thickness_m * (phi**2).sum(axis=0) * area_elem
    np.testing.assert_allclose(generalised, 1.0, rtol=0.01)


def test_points_off_the_slab_are_rejected() -> None:
    slab = SlabParameters()
    with pytest.raises(ValueError, match="on the slab"):
        slab_shapes_at(slab_modes(slab), slab, np.array([6.0]), np.array([0.0]))


def dense_track_matrices(assembled) -> tuple[np.ndarray, np.ndarray]:
    """K and C of the track assembled independently, from the parameters and the mode
    shapes at the fastenings: modal terms, every pad and mortar point, lateral supports."""
    m = assembled.model
    track = assembled.track
    rails = assembled.rails
    n = assembled.n_state
    k_mat = np.zeros((n, n))
    c_mat = np.zeros((n, n))
    n_m = m.n_modes
    phi = m.fastening_shapes
    fps = track.slab.fastenings_per_slab
    n_sm = assembled.slab.n_modes
    zeta = track.rail.modal_damping_ratio
    modal = [
        (rails.mass_vertical_kg, rails.stiffness_vertical_n_m),
        (rails.mass_vertical_kg, rails.stiffness_lateral_n_m),
        (rails.inertia_torsion_kg_m2, rails.stiffness_torsion_n_m),
    ]
    for b in range(6):
        mass, stiff = modal[b % 3]
        idx = m.rail_start + b * n_m + np.arange(n_m)
        k_mat[idx, idx] += stiff
        c_mat[idx, idx] += 2 * zeta * np.sqrt(stiff * mass)
    omega = 2 * math.pi * assembled.slab.frequencies_hz
    for i in range(track.slabs):
        idx = m.slab_start + i * n_sm + np.arange(n_sm)
        k_mat[idx, idx] += omega**2
        c_mat[idx, idx] += 2 * track.slab.modal_damping_ratio * omega
    fast = track.fastening
    pad_k = (
        fast.stiffness_vertical_n_m,
        fast.stiffness_lateral_n_m,
        fast.stiffness_torsion_n_m_rad,
    )
    pad_c = (
        fast.damping_vertical_n_s_m,
        fast.damping_lateral_n_s_m,
        fast.damping_torsion_n_m_s_rad,
    )
    for j in range(phi.shape[0]):
        slab_i = j // fps
        for r in range(2):
            for d in range(3):
                rail = m.rail_start + (r * 3 + d) * n_m + np.arange(n_m)
                g = np.zeros(n)
                g[rail] = phi[j]
                if d == 0:
                    g[m.slab_start + slab_i * n_sm + np.arange(n_sm)] = -m.slab_shapes[j, r]
                elif d == 1:
                    g[m.slab_lat_start + slab_i] = -1.0
                k_mat += pad_k[d] * np.outer(g, g)
                c_mat += pad_c[d] * np.outer(g, g)
            s = np.zeros(n)
            s[m.slab_start + slab_i * n_sm + np.arange(n_sm)] = m.slab_shapes[j, r]
            k_mat += track.slab.mortar_stiffness_n_m * np.outer(s, s)
            c_mat += track.slab.mortar_damping_n_s_m * np.outer(s, s)
            lat = m.slab_lat_start + slab_i
            k_mat[lat, lat] += track.slab.lateral_stiffness_n_m
            c_mat[lat, lat] += track.slab.lateral_damping_n_s_m
    return k_mat, c_mat


@pytest.mark.parametrize(
    "track",
    [
        TrackParameters(),
        TrackParameters(slabs=5, slab=SlabParameters(length_m=5.6, fastenings_per_slab=9)),
    ],
    ids=["48-fastenings", "45-fastenings"],
)
def test_compiled_track_forces_equal_the_dense_model(track: TrackParameters) -> None:
    """The fast path (folded, mirrored and sparse products, per-slab sums and the mortar's
    modal matrix) is exactly −K·x − C·v of the independently assembled track."""
    assembled = assemble(
        VehicleParameters(),
        track,
        ContactParameters(),
        np.tile(tapered_roller.pack_params(TaperedRollerBearing()), (8, 1)),
        [np.zeros((0, 5))] * 8,
    )
    rng = np.random.default_rng(5)
    x = np.zeros(assembled.n_state)
    v = np.zeros(assembled.n_state)
    track = slice(assembled.index.n_vehicle, assembled.n_state)
    x[track] = rng.normal(0, 1e-4, assembled.n_state - assembled.index.n_vehicle)
    v[track] = rng.normal(0, 1e-2, assembled.n_state - assembled.index.n_vehicle)
    f = np.zeros(assembled.n_state)
    _track_forces(assembled.model, x, v, f, make_scratch(assembled.model))
    k_mat, c_mat = dense_track_matrices(assembled)
    expected = -(k_mat @ x + c_mat @ v)
    np.testing.assert_allclose(f, expected, rtol=1e-8, atol=1e-6 * np.max(np.abs(expected)))
