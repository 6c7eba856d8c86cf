"""Traction motor torque laws: constant, and the speed controller against running resistance."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from simulator.transmission.coupling import FlexibleCoupling, coupling_torque_n_m
from simulator.transmission.coupling import pack_params as pack_coupling
from simulator.transmission.motor_torque import (
    RunningResistance,
    TractionMotorControl,
    integral_rate_rad_s,
    motor_torque_n_m,
    pack_params,
    pack_resistance,
    running_resistance_n,
)
from simulator.transmission.parameters import TransmissionParameters

CONTROL = TractionMotorControl()
RESISTANCE = RunningResistance()
CAR_MASS_KG = 50_000.0


def run_car(
    control: TractionMotorControl,
    start_speed_m_s: float,
    duration_s: float,
    extra_resistance_n: float = 0.0,
    dt_s: float = 1e-3,
) -> tuple[np.ndarray, np.ndarray]:
    """Longitudinal car: M·dv/dt = n·i·T/r_w − R(v) − extra, rotor rate ω = i·v/r_w."""
    params = pack_params(control, RESISTANCE)
    coefficients = pack_resistance(RESISTANCE)
    ratio, radius = control.gear_ratio, control.wheel_radius_m
    speed, integral = start_speed_m_s, 0.0
    speeds, torques = [], []
    for _ in range(int(duration_s / dt_s)):
        rotor_rate = ratio * speed / radius
        torque = motor_torque_n_m(params, rotor_rate, integral)
        integral += integral_rate_rad_s(params, rotor_rate, integral) * dt_s
        tractive = control.motors * ratio * torque / radius
        speed += (
            (tractive - running_resistance_n(coefficients, speed) - extra_resistance_n)
            / CAR_MASS_KG
            * dt_s
        )
        speeds.append(speed)
        torques.append(torque)
    return np.array(speeds), np.array(torques)


def test_running_resistance_at_300_kmh_is_a_few_kilonewtons_and_opposes_motion() -> None:
    coefficients = pack_resistance(RESISTANCE)
    assert 3e3 < running_resistance_n(coefficients, 300 / 3.6) < 10e3
    assert running_resistance_n(coefficients, -10.0) == -running_resistance_n(coefficients, 10.0)


def test_speed_controller_holds_the_set_speed_from_below() -> None:
    speeds, torques = run_car(CONTROL, 0.97 * CONTROL.set_speed_m_s, 60.0)
    assert speeds[-1] == pytest.approx(CONTROL.set_speed_m_s, rel=1e-3)
    assert np.max(np.abs(torques)) <= CONTROL.max_torque_n_m
    assert torques[0] > 2 * torques[-1]  # it pulls harder while below the set speed


def test_integral_action_rejects_a_gradient_without_steady_error() -> None:
    grade_n = CAR_MASS_KG * 9.81 * 0.005  # a 5 ‰ climb
    speeds, torques = run_car(CONTROL, CONTROL.set_speed_m_s, 90.0, extra_resistance_n=grade_n)
    assert speeds[-1] == pytest.approx(CONTROL.set_speed_m_s, rel=1e-4)
    needed = (
        (running_resistance_n(pack_resistance(RESISTANCE), speeds[-1]) + grade_n)
        * CONTROL.wheel_radius_m
        / (CONTROL.motors * CONTROL.gear_ratio)
    )
    assert torques[-1] == pytest.approx(needed, rel=0.01)
    proportional_only = replace(CONTROL, integral_n_m_rad=0.0)
    speeds_p, _ = run_car(
        proportional_only, CONTROL.set_speed_m_s, 90.0, extra_resistance_n=grade_n
    )
    assert speeds_p[-1] < CONTROL.set_speed_m_s * (1 - 1e-3)


def test_feed_forward_alone_holds_the_set_speed_on_level_track() -> None:
    no_feedback = replace(CONTROL, proportional_n_m_s_rad=0.0, integral_n_m_rad=0.0)
    speeds, _ = run_car(no_feedback, CONTROL.set_speed_m_s, 20.0)
    assert speeds[-1] == pytest.approx(CONTROL.set_speed_m_s, rel=1e-6)


def test_constant_torque_ignores_speed_and_a_weak_motor_loses_speed() -> None:
    control = replace(CONTROL, mode="constant", constant_torque_n_m=100.0)
    params = pack_params(control, RESISTANCE)
    assert motor_torque_n_m(params, 10.0, 5.0) == motor_torque_n_m(params, 900.0, -5.0) == 100.0
    assert integral_rate_rad_s(params, 10.0, 0.0) == 0.0
    speeds, _ = run_car(control, CONTROL.set_speed_m_s, 20.0)
    assert speeds[-1] < speeds[0]


def test_anti_windup_freezes_the_integral_while_saturated() -> None:
    params = pack_params(CONTROL, RESISTANCE)
    far_below = 0.5 * CONTROL.set_rotor_rate_rad_s
    assert motor_torque_n_m(params, far_below, 0.0) == CONTROL.max_torque_n_m
    assert integral_rate_rad_s(params, far_below, 0.0) == 0.0
    just_below = 0.999 * CONTROL.set_rotor_rate_rad_s
    assert integral_rate_rad_s(params, just_below, 0.0) > 0.0


def test_coupling_torque_twists_the_rotor_against_the_pinion() -> None:
    coupling = FlexibleCoupling()
    params = pack_coupling(coupling)
    assert coupling_torque_n_m(params, 0.01, 0.0, 0.0, 0.0) == pytest.approx(
        coupling.torsion_stiffness_n_m_rad * 0.01
    )
    assert coupling_torque_n_m(params, 3.0, 3.0, 2.0, 1.0) == pytest.approx(
        coupling.torsion_damping_n_m_s_rad
    )


@pytest.mark.parametrize(
    "kwargs",
    [{"mode": "torque"}, {"motors": 0}, {"constant_torque_n_m": 1e5}, {"integral_n_m_rad": -1}],
)
def test_bad_controls_are_refused(kwargs: dict) -> None:
    with pytest.raises(ValueError):
        TractionMotorControl(**kwargs)


def test_transmission_refuses_a_controller_with_another_gear_ratio() -> None:
    with pytest.raises(ValueError, match="gear ratio"):
        TransmissionParameters(control=replace(CONTROL, gear_ratio=3.0))
