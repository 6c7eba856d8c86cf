"""Wheel profile geometry: a conical tread of equivalent conicity λ with a flange.

With Δy the lateral displacement of the wheelset relative to a rail (y left), the rolling
radius is r = r0 + s·λ·Δy (s = +1 left wheel, −1 right: moving left brings the left wheel's
contact towards its flange), the contact angle is γ = λ on both wheels, and the normal force
leans towards the track centre, lateral component −s·P·tan γ. Past the flange clearance e
the flange touches the gauge face: a stiff spring −s·k_f·(s·Δy − e) (design §4).
"""

from __future__ import annotations

from simulator.step_kernel import step_kernel


@step_kernel()
def rolling_radius_m(nominal_radius_m, conicity, side_sign, lateral_offset_m):
    """r = r0 + s·λ·Δy."""
    return nominal_radius_m + side_sign * conicity * lateral_offset_m


@step_kernel()
def flange_force_n(side_sign, lateral_offset_m, clearance_m, stiffness_n_m):
    """Lateral force on the wheel from flange contact (0 inside the clearance)."""
    gap = side_sign * lateral_offset_m - clearance_m
    if gap <= 0.0:
        return 0.0
    return -side_sign * stiffness_n_m * gap
