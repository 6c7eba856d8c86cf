"""The rail profile on the kernel's fine grid: the long-wave irregularity upsampled with the
kernel's own interpolant, plus the roughness on the vertical rows."""

from __future__ import annotations

import numpy as np

from simulator.forces import _irregularity
from simulator.parameters import IrregularityParameters
from simulator.track.irregularity import make_irregularity
from simulator.track.profile import (
    COARSE_STEP_M,
    FINE_STEP_M,
    catmull_rom_upsample,
    rail_profiles_m,
)
from simulator.track.roughness import make_roughness


def test_upsampling_passes_the_nodes_and_matches_the_kernel_interpolant() -> None:
    rng = np.random.default_rng(0)
    coarse = rng.normal(size=(2, 40))
    ratio = 20
    fine = catmull_rom_upsample(coarse, ratio)
    assert fine.shape == (2, 37 * ratio)
    assert np.allclose(fine[:, ::ratio], coarse[:, 1:38])
    for j in rng.integers(0, fine.shape[1], 50):
        x = 1.0 + j / ratio  # in coarse steps, grid origin at 0
        value, _ = _irregularity(coarse, 0, 0.0, 1.0, x)
        assert abs(value - fine[0, j]) < 1e-12


def test_profile_is_irregularity_plus_roughness_on_the_vertical_rows() -> None:
    params = IrregularityParameters(kind="fra", fra_class=6)
    irregularity = make_irregularity(params, seed=2)
    roughness = make_roughness("iso3095-limit", 16, seed=2)
    x0, n = 37.0, 4000
    plain = rail_profiles_m(irregularity, None, x0, n)
    rough = rail_profiles_m(irregularity, roughness, x0, n)
    assert roughness is not None
    assert np.allclose(rough[:2] - plain[:2], roughness.rails_m(x0, FINE_STEP_M, n), atol=1e-15)
    assert np.array_equal(rough[2:], plain[2:])  # lateral rows: no roughness
    nodes = irregularity.rails_m(x0, COARSE_STEP_M, n // 20)
    assert np.allclose(plain[:, ::20], nodes, atol=1e-15)
