"""Static equilibrium under gravity and linearisation of the model.

Static: Newton's method on the generalised forces F(x) = 0 over the DOF that carry the
weight (every DOF except the vehicle's longitudinal, lateral, yaw and spin, which are
neutral at standstill on straight track), with the Jacobian by central differences of the
compiled force evaluation. The suspension preloads make the nominal position nearly the
equilibrium; Newton adds the Hertz, bearing and track deflections.
"""

from __future__ import annotations

import numba
import numpy as np

from simulator.forces import N_WHEELS, accelerations
from simulator.model import AssembledModel
from simulator.vehicle.bodies import SPIN, YAW, X, Y

NEWTON_TOLERANCE_N = 1e-6  # relative to the car's weight


@numba.njit(cache=True)
def force_jacobian(m, sc, x, v, x_ref, speed, irr, irr_x0, irr_dx, cols, step, of_velocity, out):
    """out[:, j] = ∂F/∂x[cols[j]] (or ∂F/∂v) by central differences, F = M·a."""
    n = x.shape[0]
    a_plus = np.empty(n)
    a_minus = np.empty(n)
    wheel = np.empty(2 * N_WHEELS)
    target = v if of_velocity else x
    for j in range(cols.shape[0]):
        c = cols[j]
        keep = target[c]
        target[c] = keep + step[j]
        accelerations(m, x, v, x_ref, speed, 0.0, irr, irr_x0, irr_dx, sc, wheel, a_plus)
        target[c] = keep - step[j]
        accelerations(m, x, v, x_ref, speed, 0.0, irr, irr_x0, irr_dx, sc, wheel, a_minus)
        target[c] = keep
        for i in range(n):
            out[i, j] = (a_plus[i] - a_minus[i]) / (2.0 * step[j] * m.inv_mass[i])


def forces_n(assembled: AssembledModel, sc, x, v, x_ref, speed, irr, irr_x0, irr_dx):
    """(generalised forces F = M·a, wheel forces) at a state."""
    m = assembled.model
    a = np.empty(assembled.n_state)
    wheel = np.empty(2 * N_WHEELS)
    accelerations(m, x, v, x_ref, speed, 0.0, irr, irr_x0, irr_dx, sc, wheel, a)
    return a / m.inv_mass, wheel


def weight_carrying_dofs(assembled: AssembledModel) -> np.ndarray:
    """Every state index except vehicle x, y, yaw and spin (neutral at standstill)."""
    table = assembled.index.dof_table
    excluded = set()
    for i, body in enumerate(assembled.index.bodies):
        for col in (X, Y, YAW):
            if table[i, col] >= 0:
                excluded.add(int(table[i, col]))
        if body.kind == "wheelset":
            excluded.add(int(table[i, SPIN]))
    return np.array([i for i in range(assembled.n_state) if i not in excluded], dtype=np.int64)


def initial_guess(assembled: AssembledModel, wheel_load_n: float) -> np.ndarray:
    """Every vehicle body lowered by the Hertz, connection and a rough track deflection."""
    m = assembled.model
    x = np.zeros(assembled.n_state)
    k_radial = assembled.vehicle.connection.stiffness_radial_n_m
    hertz = m.hertz_g * wheel_load_n ** (2.0 / 3.0)
    rough_track = wheel_load_n / 1.0e8
    lowering = hertz + rough_track
    table = assembled.index.dof_table
    for i, body in enumerate(assembled.index.bodies):
        drop = lowering if body.kind == "wheelset" else lowering + wheel_load_n / k_radial
        x[table[i, 2]] = -drop
    return x


def static_equilibrium(
    assembled: AssembledModel, sc, x_ref: float, irr, irr_x0: float, irr_dx: float
) -> np.ndarray:
    """The static state x (no speed) at reference position x_ref; raises if Newton fails."""
    from simulator.parameters import GRAVITY_M_S2

    weight = assembled.vehicle.total_mass_kg * GRAVITY_M_S2
    x = initial_guess(assembled, weight / 8)
    v = np.zeros_like(x)
    free = weight_carrying_dofs(assembled)
    step = np.full(len(free), 1e-7)
    jac = np.empty((assembled.n_state, len(free)))
    for _ in range(30):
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
    raise RuntimeError("static equilibrium: Newton did not converge in 30 iterations")
