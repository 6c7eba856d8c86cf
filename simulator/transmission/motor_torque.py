"""Traction motor torque: constant, or a PI speed controller holding the set speed.

Running resistance (Davis form): R(v) = a + b·v + c·v², N, v in m/s.
Speed control acts on the rotor rate ω (rad/s) with set point ω_set = i·v_set/r_w:
    T = clip(T_ff + Kp·(ω_set − ω) + Ki·I, −T_max, T_max),  dI/dt = ω_set − ω,
the integral frozen while the torque is saturated in the direction of the error
(anti-windup). The feed-forward T_ff = R(v_set)·r_w/(n_motors·i) is the torque that holds
the set speed on level track. I is one extra state per motor in the step loop.

``params`` layout (``pack_params``): the slots named below.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from simulator.step_kernel import step_kernel

(
    MODE,
    CONSTANT_TORQUE,
    SET_RATE,
    FEED_FORWARD,
    KP,
    KI,
    MAX_TORQUE,
) = range(7)
MODE_CONSTANT, MODE_SPEED = 0.0, 1.0


@dataclass(frozen=True)
class RunningResistance:
    """Davis coefficients of the whole car, N, N/(m/s), N/(m/s)² (assumed: a 50 t car with
    0.79 + 0.0064·V + 0.000115·V² N/kN, V in km/h, about 6.4 kN at 300 km/h)."""

    constant_n: float = 390.0
    linear_n_s_m: float = 11.3
    quadratic_n_s2_m2: float = 0.73

    def __post_init__(self) -> None:
        if min(self.constant_n, self.linear_n_s_m, self.quadratic_n_s2_m2) < 0:
            raise ValueError("running-resistance coefficients must be >= 0")


@dataclass(frozen=True)
class TractionMotorControl:
    """Torque law of one traction motor. ``mode`` "constant" uses ``constant_torque_n_m``;
    "speed" holds ``set_speed_m_s`` against the running resistance shared by ``motors``."""

    mode: Literal["constant", "speed"] = "speed"
    constant_torque_n_m: float = 0.0
    set_speed_m_s: float = 300 / 3.6
    wheel_radius_m: float = 0.46
    gear_ratio: float = 81 / 29
    motors: int = 4
    proportional_n_m_s_rad: float = 40.0  # assumed
    integral_n_m_rad: float = 200.0  # assumed
    max_torque_n_m: float = 3000.0  # assumed: order of a 600 kW high-speed traction motor

    def __post_init__(self) -> None:
        if self.mode not in ("constant", "speed"):
            raise ValueError(f"mode must be 'constant' or 'speed', got {self.mode!r}")
        for name in ("wheel_radius_m", "gear_ratio", "motors", "max_torque_n_m"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        if self.set_speed_m_s < 0 or self.proportional_n_m_s_rad < 0 or self.integral_n_m_rad < 0:
            raise ValueError("set speed and controller gains must be >= 0")
        if abs(self.constant_torque_n_m) > self.max_torque_n_m:
            raise ValueError("constant torque exceeds the motor's maximum torque")

    @property
    def set_rotor_rate_rad_s(self) -> float:
        """ω_set = i·v_set/r_w."""
        return self.gear_ratio * self.set_speed_m_s / self.wheel_radius_m


def pack_params(control: TractionMotorControl, resistance: RunningResistance) -> np.ndarray:
    """Packed float64 parameters for ``motor_torque_n_m``."""
    params = np.zeros(7)
    params[MODE] = MODE_CONSTANT if control.mode == "constant" else MODE_SPEED
    params[CONSTANT_TORQUE] = control.constant_torque_n_m
    params[SET_RATE] = control.set_rotor_rate_rad_s
    params[FEED_FORWARD] = (
        running_resistance_n(
            np.array(
                [resistance.constant_n, resistance.linear_n_s_m, resistance.quadratic_n_s2_m2]
            ),
            control.set_speed_m_s,
        )
        * control.wheel_radius_m
        / (control.motors * control.gear_ratio)
    )
    params[KP] = control.proportional_n_m_s_rad
    params[KI] = control.integral_n_m_rad
    params[MAX_TORQUE] = control.max_torque_n_m
    return params


def pack_resistance(resistance: RunningResistance) -> np.ndarray:
    """[a, b, c] for ``running_resistance_n``."""
    return np.array([resistance.constant_n, resistance.linear_n_s_m, resistance.quadratic_n_s2_m2])


@step_kernel()
def running_resistance_n(coefficients: np.ndarray, speed_m_s: float) -> float:
    """R(v) = a + b·v + c·v², N, opposing the motion (sign of v)."""
    speed = abs(speed_m_s)
    magnitude = coefficients[0] + coefficients[1] * speed + coefficients[2] * speed * speed
    return magnitude if speed_m_s >= 0.0 else -magnitude


@step_kernel()
def demanded_torque_n_m(
    params: np.ndarray, feed_forward_n_m: float, rate_error_rad_s: float, integral_rad: float
) -> float:
    """T_ff + Kp·e + Ki·I, N·m at the rotor before the motor's limit (the constant torque in
    constant mode).

    In the car the error is the train's speed error and I its position error, both in rotor
    terms (no extra state, no anti-windup); a braking demand beyond the motor's limit goes to
    the friction brake (``simulator.forces``)."""
    if params[MODE] == MODE_CONSTANT:
        return params[CONSTANT_TORQUE]
    return feed_forward_n_m + params[KP] * rate_error_rad_s + params[KI] * integral_rad


@step_kernel()
def motor_limit_n_m(params: np.ndarray, torque_n_m: float) -> float:
    """The demand clipped to ±T_max."""
    return min(max(torque_n_m, -params[MAX_TORQUE]), params[MAX_TORQUE])


@step_kernel()
def motor_torque_n_m(params: np.ndarray, rotor_rate_rad_s: float, integral_rad: float) -> float:
    """Air-gap torque on the rotor, N·m, for the rotor rate and the controller's integral state
    (fixed set speed and its feed-forward)."""
    return motor_limit_n_m(
        params,
        demanded_torque_n_m(
            params, params[FEED_FORWARD], params[SET_RATE] - rotor_rate_rad_s, integral_rad
        ),
    )


@step_kernel()
def integral_rate_rad_s(params: np.ndarray, rotor_rate_rad_s: float, integral_rad: float) -> float:
    """dI/dt = ω_set − ω, zero while the torque is saturated in the error's direction."""
    if params[MODE] == MODE_CONSTANT:
        return 0.0
    error = params[SET_RATE] - rotor_rate_rad_s
    torque = params[FEED_FORWARD] + params[KP] * error + params[KI] * integral_rad
    if (torque >= params[MAX_TORQUE] and error > 0.0) or (
        torque <= -params[MAX_TORQUE] and error < 0.0
    ):
        return 0.0
    return error
