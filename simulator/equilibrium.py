"""Static equilibrium under gravity and linearisation of the model.

Static: Newton's method on the generalised forces F(x) = 0 over the DOF that carry the
weight (every DOF except the vehicle's longitudinal, lateral, yaw and spin, which are
neutral at standstill on straight track), with the Jacobian by central differences of the
compiled force evaluation. The suspension preloads make the nominal position nearly the
equilibrium; Newton adds the Hertz, bearing and track deflections.
"""

from __future__ import annotations

import numpy as np

from simulator.bearing.load_zone import solve_load_zone
from simulator.forces import N_WHEELS, accelerations
from simulator.model import AssembledModel
from simulator.parameters import GRAVITY_M_S2
from simulator.vehicle.bodies import PITCH, ROLL, SPIN, YAW, X, Y, Z

NEWTON_TOLERANCE_N = 1e-6  # relative to the car's weight
NEWTON_ITERATIONS = 30


def force_jacobian(m, sc, x, v, x_ref, speed, irr, irr_x0, irr_dx, cols, step, of_velocity, out):
    """out[:, j] = ∂F/∂x[cols[j]] (or ∂F/∂v) by central differences, F = M·a (N/m, N·s/m).

    A Python loop over the columns through the compiled ``accelerations`` that the
    simulation compiles anyway (a compiled loop inlines a second copy of the force kernel:
    about 10 s of a cold start's compilation, for some 0.03 s more per Jacobian here)."""
    n = x.shape[0]
    a_plus = np.empty(n)
    a_minus = np.empty(n)
    wheel = np.empty(2 * N_WHEELS)
    target = v if of_velocity else x
    for j, c in enumerate(cols):
        keep = target[c]
        target[c] = keep + step[j]
        accelerations(m, x, v, x_ref, speed, 0.0, irr, irr_x0, irr_dx, sc, wheel, a_plus, True)
        target[c] = keep - step[j]
        accelerations(m, x, v, x_ref, speed, 0.0, irr, irr_x0, irr_dx, sc, wheel, a_minus, True)
        target[c] = keep
        out[:, j] = (a_plus - a_minus) / (2.0 * step[j] * m.inv_mass)


def forces_n(assembled: AssembledModel, sc, x, v, x_ref, speed, irr, irr_x0, irr_dx):
    """(generalised forces F = M·a, wheel forces) at a state."""
    m = assembled.model
    a = np.empty(assembled.n_state)
    wheel = np.empty(2 * N_WHEELS)
    accelerations(m, x, v, x_ref, speed, 0.0, irr, irr_x0, irr_dx, sc, wheel, a, True)
    return a / m.inv_mass, wheel


def weight_carrying_dofs(assembled: AssembledModel) -> np.ndarray:
    """Every state index except vehicle x, y, yaw, spin and the drive's rotations (neutral at
    standstill: the mesh sits in its backlash)."""
    table = assembled.index.dof_table
    excluded = set()
    for i, body in enumerate(assembled.index.bodies):
        for col in (X, Y, YAW):
            if table[i, col] >= 0:
                excluded.add(int(table[i, col]))
        if body.kind in ("wheelset", "motor", "pinion"):
            excluded.add(int(table[i, SPIN]))  # spin, rotor and pinion rotation
    return np.array([i for i in range(assembled.n_state) if i not in excluded], dtype=np.int64)


def initial_guess(
    assembled: AssembledModel, wheel_load_n: float, x_ref: float, irr, irr_x0: float, irr_dx: float
) -> np.ndarray:
    """Bodies placed on the rails as the vertical irregularity has them, every wheel pressed
    in by its static Hertz deflection, so that all contacts are closed and Newton starts
    where the contact stiffness is defined."""
    m = assembled.model
    x = np.zeros(assembled.n_state)
    table = assembled.index.dof_table
    lowering = m.hertz_g * wheel_load_n ** (2.0 / 3.0)
    grid_x = irr_x0 + irr_dx * np.arange(irr.shape[1])
    no_defects = np.zeros((0, m.defects.shape[2]))
    load = np.array([0.0, 0.0, wheel_load_n])
    drop = [
        solve_load_zone(m.bearing_params[k], no_defects, load).rel_disp_m[2]
        for k in range(N_WHEELS)
    ]
    wheelset_z = []
    for w in range(4):
        row = table[m.ws_body[w]]
        x_abs = x_ref + m.ws_x_nominal[w]
        # each wheel's tread below the axle's mean round radius at spin angle 0 (true
        # radius, out-of-roundness, flats): the contact closes that much lower
        r_axle = 0.5 * (m.wheel_radii[2 * w] + m.wheel_radii[2 * w + 1])
        tread = [m.wheel_radii[2 * w + s] - r_axle + m.wheel_oor[2 * w + s, 1] for s in (0, 1)]
        left = np.interp(x_abs, grid_x, irr[0]) + tread[0]
        right = np.interp(x_abs, grid_x, irr[1]) + tread[1]
        x[row[Z]] = 0.5 * (left + right) - lowering
        x[row[ROLL]] = (left - right) / (2 * m.contact_half)
        wheelset_z.append(x[row[Z]])
        for side, sign in ((0, 1.0), (1, -1.0)):
            box = table[m.ab_body[2 * w + side]]
            x[box[Z]] = x[row[Z]] + sign * m.journal_half * x[row[ROLL]]
            x[box[Z]] -= drop[2 * w + side]
    half_base = assembled.vehicle.half_wheelbase_m
    frame_z = []
    for i, body in enumerate(assembled.index.bodies):
        if body.kind != "frame":
            continue
        front = 0 if body.position_m[0] > 0 else 2
        z_front, z_rear = wheelset_z[front], wheelset_z[front + 1]
        x[table[i, Z]] = 0.5 * (z_front + z_rear)
        x[table[i, PITCH]] = -(z_front - z_rear) / (2 * half_base)
        frame_z.append(x[table[i, Z]])
    for w in range(4):
        x[table[m.pinion_body[w], Z]] = wheelset_z[w]
        x[table[m.motor_body[w], Z]] = frame_z[w // 2]
        gearbox = next(
            i for i, b in enumerate(assembled.index.bodies) if b.name == f"gearbox{w + 1}"
        )
        x[table[gearbox, Z]] = wheelset_z[w]
    half_spacing = assembled.vehicle.half_bogie_spacing_m
    x[table[0, Z]] = 0.5 * (frame_z[0] + frame_z[1])
    x[table[0, PITCH]] = -(frame_z[0] - frame_z[1]) / (2 * half_spacing)
    return x


def static_equilibrium(
    assembled: AssembledModel, sc, x_ref: float, irr, irr_x0: float, irr_dx: float
) -> np.ndarray:
    """The static state x (no speed) at reference position x_ref; raises if Newton fails."""
    weight = assembled.vehicle.total_mass_kg * GRAVITY_M_S2
    x = initial_guess(assembled, weight / 8, x_ref, irr, irr_x0, irr_dx)
    v = np.zeros_like(x)
    free = weight_carrying_dofs(assembled)
    step = np.full(len(free), 1e-7)
    jac = np.empty((assembled.n_state, len(free)))
    for _ in range(NEWTON_ITERATIONS):
        f, _ = forces_n(assembled, sc, x, v, x_ref, 0.0, irr, irr_x0, irr_dx)
        residual = f[free]
        if np.max(np.abs(residual)) < NEWTON_TOLERANCE_N * weight:
            return x
        force_jacobian(
            assembled.model, sc, x, v, x_ref, 0.0, irr, irr_x0, irr_dx, free, step, False, jac
        )
        dx = np.linalg.solve(jac[free], -residual)
        scale = 1.0
        norm = np.max(np.abs(residual))
        for _ in range(20):
            trial = x.copy()
            trial[free] += scale * dx
            f_trial, _ = forces_n(assembled, sc, trial, v, x_ref, 0.0, irr, irr_x0, irr_dx)
            if np.max(np.abs(f_trial[free])) < norm:
                break
            scale *= 0.5
        x = trial
    raise RuntimeError(
        f"static equilibrium: Newton did not converge in {NEWTON_ITERATIONS} iterations"
    )
