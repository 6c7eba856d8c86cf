"""Helical gear mesh: geometry, time-varying stiffness, force law and the mesh-frequency line."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from simulator.transmission.gear_mesh import (
    COS_BASE_HELIX,
    GEAR_BASE_RADIUS,
    PINION_BASE_RADIUS,
    HelicalGearPair,
    mesh_deflection_m,
    mesh_force_n,
    mesh_loads,
    mesh_stiffness_n_m,
    pack_params,
)

PAIR = HelicalGearPair()


def stiffness_over_cycles(params: np.ndarray, cycles: float, samples: int) -> np.ndarray:
    angles = np.linspace(0.0, cycles * 2 * np.pi / PAIR.gear_teeth, samples, endpoint=False)
    return np.array([mesh_stiffness_n_m(params, a) for a in angles])


def contact_line_length_ratio(pair: HelicalGearPair, mesh_positions: np.ndarray) -> np.ndarray:
    """Brute force: 4000 transverse slices across the face, each with one tooth pair plus a
    second one during the fraction εα − 1 of its (staggered) mesh cycle."""
    stagger = np.linspace(0.0, pair.overlap_ratio, 4000, endpoint=False)
    double = pair.transverse_contact_ratio - 1.0
    phase = np.mod(mesh_positions[:, None] - stagger[None, :], 1.0)
    pairs = 1.0 + (phase < double)
    return pairs.mean(axis=1) / pair.transverse_contact_ratio


def test_spur_contact_ratio_of_two_20_tooth_gears_is_the_textbook_1_557() -> None:
    spur = HelicalGearPair(pinion_teeth=20, gear_teeth=20, normal_module_m=0.001, helix_angle_rad=0)
    assert spur.transverse_contact_ratio == pytest.approx(1.557, abs=0.001)
    assert spur.overlap_ratio == 0.0


def test_default_pair_geometry() -> None:
    assert PAIR.gear_ratio == pytest.approx(2.793, abs=0.001)
    centre = PAIR.pitch_radius_m(PAIR.pinion_teeth) + PAIR.pitch_radius_m(PAIR.gear_teeth)
    assert centre == pytest.approx(0.006 * 110 / (2 * math.cos(math.radians(20))))
    assert 1.2 < PAIR.transverse_contact_ratio < 1.8
    assert PAIR.overlap_ratio > 1.0


def test_stiffness_averages_to_the_mean_and_repeats_every_tooth() -> None:
    params = pack_params(PAIR)
    k = stiffness_over_cycles(params, 1.0, 4096)
    assert k.mean() == pytest.approx(PAIR.mean_mesh_stiffness_n_m, rel=1e-9)
    tooth = 2 * np.pi / PAIR.gear_teeth
    for angle in (0.01, 0.3, 2.0):
        assert mesh_stiffness_n_m(params, angle + 7 * tooth) == pytest.approx(
            mesh_stiffness_n_m(params, angle), rel=1e-9
        )


@pytest.mark.parametrize("helix_deg", [10.0, 20.0, 30.0])
def test_stiffness_follows_the_total_contact_line_length(helix_deg: float) -> None:
    pair = replace(PAIR, helix_angle_rad=math.radians(helix_deg))
    positions = np.linspace(0.0, 1.0, 200, endpoint=False)
    k = np.array(
        [mesh_stiffness_n_m(pack_params(pair), 2 * np.pi * p / pair.gear_teeth) for p in positions]
    )
    expected = contact_line_length_ratio(pair, positions) * pair.mean_mesh_stiffness_n_m
    np.testing.assert_allclose(k, expected, rtol=0.01)


def test_helical_teeth_vary_the_stiffness_far_less_than_spur_teeth() -> None:
    helical = stiffness_over_cycles(pack_params(PAIR), 1.0, 1000)
    spur = contact_line_length_ratio(replace(PAIR, helix_angle_rad=0.0), np.linspace(0, 1, 1000))
    helical_swing = (helical.max() - helical.min()) / helical.mean()
    spur_swing = (spur.max() - spur.min()) / spur.mean()
    assert 0.0 < helical_swing < 0.3 * spur_swing


def test_force_is_zero_in_the_backlash_and_elastic_beyond() -> None:
    params = pack_params(PAIR)
    half = PAIR.backlash_m / 2
    assert mesh_force_n(params, 0.1, 0.9 * half, 1.0) == 0.0
    assert mesh_force_n(params, 0.1, -0.9 * half, -1.0) == 0.0
    k = mesh_stiffness_n_m(params, 0.1)
    assert mesh_force_n(params, 0.1, half + 1e-5, 0.0) == pytest.approx(k * 1e-5)
    assert mesh_force_n(params, 0.1, -half - 1e-5, 0.0) == pytest.approx(-k * 1e-5)
    damped = mesh_force_n(params, 0.1, half + 1e-5, 0.02) - mesh_force_n(
        params, 0.1, half + 1e-5, 0
    )
    assert damped == pytest.approx(PAIR.mesh_damping_n_s_m * 0.02)


def test_mesh_loads_are_the_gradient_of_the_mesh_energy() -> None:
    params = pack_params(replace(PAIR, backlash_m=0.0, mesh_damping_n_s_m=0.0))
    gear_angle = 0.2
    q = np.array([1e-4, 2e-4 * 0.9, 3e-6, -2e-6, 1e-6, 4e-6])  # θp, θg, loa p, g, axial p, g
    k = mesh_stiffness_n_m(params, gear_angle)

    def energy(coords: np.ndarray) -> float:
        return 0.5 * k * mesh_deflection_m(params, *coords) ** 2

    deflection = mesh_deflection_m(params, *q)
    pinion, gear = np.zeros(3), np.zeros(3)
    mesh_loads(params, mesh_force_n(params, gear_angle, deflection, 0.0), pinion, gear)
    gradient = np.zeros(6)
    for i in range(6):
        step = np.zeros(6)
        step[i] = 1e-9
        gradient[i] = (energy(q + step) - energy(q - step)) / 2e-9
    # (θp, θg, loa_p, loa_g, axial_p, axial_g) ↔ (pinion[2], gear[2], pinion[0], gear[0], ...)
    loads = np.array([pinion[2], gear[2], pinion[0], gear[0], pinion[1], gear[1]])
    np.testing.assert_allclose(loads, -gradient, rtol=1e-5)


def test_unloaded_kinematics_give_no_deflection() -> None:
    params = pack_params(PAIR)
    gear_rotation = 1.7
    pinion_rotation = gear_rotation * params[GEAR_BASE_RADIUS] / params[PINION_BASE_RADIUS]
    assert pinion_rotation / gear_rotation == pytest.approx(PAIR.gear_ratio)
    assert mesh_deflection_m(params, pinion_rotation, gear_rotation, 0, 0, 0, 0) == pytest.approx(
        0.0, abs=1e-15
    )


def test_driven_pinion_shows_the_mesh_line_at_z_gear_times_the_shaft_rate() -> None:
    """Rotor – coupling – pinion – mesh – gear turning at 300 km/h; Zhai's explicit method."""
    params = pack_params(PAIR)
    rb_p, rb_g, cos_b = params[PINION_BASE_RADIUS], params[GEAR_BASE_RADIUS], params[COS_BASE_HELIX]
    k_t, j_rotor, j_pinion = 1e5, 8.0, 0.15
    torque = 250.0
    gear_rate = 300 / 3.6 / 0.46
    dt, n_steps = 1e-5, 30_000
    pinion_rate = gear_rate * rb_g / rb_p
    f0 = torque / (rb_p * cos_b)
    x = np.zeros(2)  # rotor, pinion angles
    x[1] = (f0 / PAIR.mean_mesh_stiffness_n_m + PAIR.backlash_m / 2) / (rb_p * cos_b)
    x[0] = x[1] + torque / k_t
    v = np.full(2, pinion_rate)
    a_prev = np.zeros(2)
    force = np.zeros(n_steps)
    pinion, gear = np.zeros(3), np.zeros(3)
    for n in range(n_steps):
        t = n * dt
        gear_angle = gear_rate * t
        delta = mesh_deflection_m(params, x[1], gear_angle, 0.0, 0.0, 0.0, 0.0)
        rate = mesh_deflection_m(params, v[1], gear_rate, 0.0, 0.0, 0.0, 0.0)
        force[n] = mesh_force_n(params, gear_angle, delta, rate)
        mesh_loads(params, force[n], pinion, gear)
        coupling = k_t * (x[0] - x[1]) + 50.0 * (v[0] - v[1])
        a = np.array([(torque - coupling) / j_rotor, (coupling + pinion[2]) / j_pinion])
        w = 0.0 if n == 0 else 0.5
        x += v * dt + ((0.5 + w) * a - w * a_prev) * dt * dt
        v += ((1 + w) * a - w * a_prev) * dt
        a_prev = a
    steady = force[n_steps // 3 :]
    assert steady.mean() == pytest.approx(f0, rel=0.01)
    spectrum = np.abs(np.fft.rfft((steady - steady.mean()) * np.hanning(steady.size)))
    freqs = np.fft.rfftfreq(steady.size, dt)
    line = freqs[np.argmax(spectrum * (freqs > 100))]
    mesh_hz = PAIR.gear_teeth * gear_rate / (2 * np.pi)
    assert line == pytest.approx(mesh_hz, abs=2 * freqs[1])
    assert 0.01 < (steady.max() - steady.min()) / f0 < 1.0


@pytest.mark.parametrize(
    "kwargs",
    [{"pinion_teeth": 5}, {"face_width_m": 0.0}, {"backlash_m": -1e-4}, {"helix_angle_rad": 1.0}],
)
def test_bad_gear_pairs_are_refused(kwargs: dict) -> None:
    with pytest.raises(ValueError):
        HelicalGearPair(**kwargs)
