"""The compiled force evaluation: state → accelerations of every DOF (diagonal mass).

Force elements, in order: gravity and the d'Alembert force −m·a_ref of the moving reference
frame; suspensions (with the transmission's mounts, bearings and hanger); the 8 axlebox
tapered roller bearings, driving the axlebox housing modes at the bore; the running
resistance and the 4 traction–gear transmissions (motor torque, coupling, helical mesh); rail
and slab modal forces; rail pads and CA mortar; wheel–rail contact (each wheel's true radius
and its tread's out-of-roundness at the spin angle, Hertz normal force,
Kalker/Shen–Hedrick–Elkins creep forces, conical tread with flange). All loops run over
preallocated arrays; nothing allocates.

The step's kernels (here, in ``integrator`` and the force laws they call) compile without
numba's reference counting (``step_kernel``): nothing in them may allocate.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from simulator.bearing.tapered_roller import bearing_force
from simulator.contact.creep import saturated_creep_forces_n
from simulator.contact.hertz import hertz_normal_force_n
from simulator.contact.wheel_profile import flange_force_n, rolling_radius_m
from simulator.step_kernel import step_kernel
from simulator.track.rail_modes import shapes_at
from simulator.transmission.coupling import coupling_torque_n_m
from simulator.transmission.gear_mesh import mesh_deflection_m, mesh_force_n, mesh_loads
from simulator.transmission.motor_torque import (
    demanded_torque_n_m,
    motor_limit_n_m,
    running_resistance_n,
)
from simulator.vehicle.suspension import add_suspension_forces
from simulator.vehicle.wheels import wheel_profile_m

N_WHEELS = 8
BRAKE_FADE_RATE_RAD_S = 0.2  # braking torques fade out below this wheel spin rate
# raw channels recorded per step: axlebox z, y, x acceleration; wheel normal, lateral force
N_CHANNELS = 40

Scratch = namedtuple(
    "Scratch",
    [
        "forces",
        "phi",
        "work",
        "pad",
        "bases",
        "folded",
        "support",
        "slab_work",
        "slab_pad",
        "points",
        "vec",
        "rollers",
        "creep",
        "mesh",
        "held",
    ],
)


def make_scratch(model) -> Scratch:
    """Work arrays of the force evaluation, allocated once."""
    n_fast = model.fastening_shapes.shape[0]
    return Scratch(
        forces=np.zeros(model.inv_mass.shape[0]),
        phi=np.zeros(model.n_modes),
        work=np.zeros((2, model.n_modes)),
        pad=np.zeros((2, n_fast)),
        bases=np.zeros(2, dtype=np.int64),
        folded=np.zeros((2, model.n_modes)),
        support=np.zeros((n_fast, 2)),
        slab_work=np.zeros((2, model.slab_n_modes * n_fast // model.fastenings_per_slab)),
        slab_pad=np.zeros(2 * model.fastenings_per_slab),
        points=np.zeros((3, model.dof.shape[0], 6)),
        vec=np.zeros((3, 3)),
        rollers=np.zeros((2, 21)),
        creep=np.zeros(2),
        mesh=np.zeros((2, 3)),
        held=np.zeros(model.inv_mass.shape[0]),
    )


@step_kernel(fastmath=True)
def _irregularity(grid, row, x0, dx, x):
    """Catmull–Rom interpolation of grid[row] at x: (value, d/dx)."""
    u = (x - x0) / dx
    i = math.floor(u)
    n = grid.shape[1]
    if i < 1:
        i = 1
    elif i > n - 3:
        i = n - 3
    t = u - i
    p0 = grid[row, i - 1]
    p1 = grid[row, i]
    p2 = grid[row, i + 1]
    p3 = grid[row, i + 2]
    a = -0.5 * p0 + 1.5 * p1 - 1.5 * p2 + 0.5 * p3
    b = p0 - 2.5 * p1 + 2.0 * p2 - 0.5 * p3
    c = -0.5 * p0 + 0.5 * p2
    value = ((a * t + b) * t + c) * t + p1
    slope = ((3.0 * a * t + 2.0 * b) * t + c) / dx
    return value, slope


@step_kernel(fastmath=True)
def _vertical_pads(m, x, v, f, bases, support, work, folded, pad):
    """Vertical pad forces of both rails at every fastening, rail r's modes at bases[r]:
    p_rj = Φ_j·(k·q_r + c·q̇_r) − support_jr (support = k·z_s + c·ż_s of the slab below),
    and f_r −= Φᵀ·p_r.

    On the equally spaced fastenings the ring harmonics n and N_f − n take the same values
    (up to sign), so Φ = Ψ·Fold with Ψ the distinct columns: the products run over Ψ, and
    both rails share each row read. (Also splitting the rows by their mirror symmetry
    j ↔ N−1−j was measured slower: the loops get too short to vectorise.)
    """
    psi = m.fastening_basis
    n_fast, n_u = psi.shape
    n_m = m.n_modes
    kp = m.pad_k[0]
    cp = m.pad_c[0]
    for r in range(2):
        for u in range(n_u):
            work[r, u] = 0.0
            folded[r, u] = 0.0
        q = x[bases[r] : bases[r] + n_m]
        qd = v[bases[r] : bases[r] + n_m]
        for k in range(n_m):
            u = m.fold_index[k]
            if u >= 0:
                work[r, u] += m.fold_sign[k] * (kp * q[k] + cp * qd[k])
    wl = work[0]
    wr = work[1]
    for j in range(n_fast):
        row = psi[j]
        acc_l = 0.0
        acc_r = 0.0
        for u in range(n_u):
            acc_l += row[u] * wl[u]
            acc_r += row[u] * wr[u]
        pad[0, j] = acc_l - support[j, 0]
        pad[1, j] = acc_r - support[j, 1]
    gl = folded[0]
    gr = folded[1]
    for j in range(n_fast):
        row = psi[j]
        pl = pad[0, j]
        pr = pad[1, j]
        for u in range(n_u):
            gl[u] += row[u] * pl
            gr[u] += row[u] * pr
    for r in range(2):
        fr = f[bases[r] : bases[r] + n_m]
        for k in range(n_m):
            u = m.fold_index[k]
            if u >= 0:
                fr[k] -= m.fold_sign[k] * folded[r, u]


@step_kernel(fastmath=True)
def _track_forces(m, x, v, f, sc):
    """Rail and slab modal forces, rail pads, CA mortar and slab lateral supports."""
    n_m = m.n_modes
    phi_f = m.fastening_shapes
    n_fast = phi_f.shape[0]
    fps = m.fastenings_per_slab
    n_sm = m.slab_n_modes
    n_slabs = n_fast // fps
    shapes = m.slab_shapes
    # diagonal terms: rail and slab modal stiffness and damping, slab lateral supports
    n_track = m.track_k.shape[0]
    t0 = m.rail_start
    qt = x[t0 : t0 + n_track]
    qtd = v[t0 : t0 + n_track]
    ft = f[t0 : t0 + n_track]
    for k in range(n_track):
        ft[k] -= m.track_k[k] * qt[k] + m.track_c[k] * qtd[k]
    n_slab_dof = m.slab_n_modes * n_slabs
    qs = x[m.slab_start : m.slab_start + n_slab_dof]
    qsd = v[m.slab_start : m.slab_start + n_slab_dof]
    fs = f[m.slab_start : m.slab_start + n_slab_dof]
    ql = x[m.slab_lat_start : m.slab_lat_start + n_slabs]
    qld = v[m.slab_lat_start : m.slab_lat_start + n_slabs]
    fl = f[m.slab_lat_start : m.slab_lat_start + n_slabs]
    # CA mortar: the same support points under every slab, so its modal matrix
    # Σ_points Sᵀ·S is one (n_sm × n_sm) matrix; pads see k·z_s + c·ż_s of the slab
    kp = m.pad_k[0]
    cp = m.pad_c[0]
    w_mortar = sc.slab_work[0]
    w_pad = sc.slab_work[1]
    for k in range(n_slab_dof):
        w_mortar[k] = m.mortar_k * qs[k] + m.mortar_c * qsd[k]
        w_pad[k] = kp * qs[k] + cp * qsd[k]
    gram = m.slab_gram
    for i in range(n_slabs):
        s0 = i * n_sm
        wm = w_mortar[s0 : s0 + n_sm]
        fsi = fs[s0 : s0 + n_sm]
        for a in range(n_sm):
            g_row = gram[a]
            acc = 0.0
            for b in range(n_sm):
                acc += g_row[b] * wm[b]
            fsi[a] -= acc
    for j in range(n_fast):
        s0 = (j // fps) * n_sm
        wp = w_pad[s0 : s0 + n_sm]
        for r in range(2):
            row = shapes[j, r]
            acc = 0.0
            for k in range(n_sm):
                acc += row[k] * wp[k]
            sc.support[j, r] = acc
    # vertical: pads between each rail and the slab's elastic surface
    sc.bases[0] = m.rail_start
    sc.bases[1] = m.rail_start + 3 * n_m
    _vertical_pads(m, x, v, f, sc.bases, sc.support, sc.work, sc.folded, sc.pad)
    # pads push the slab: per slab, f_s += Sᵀ·p over its 2·fps support points
    shapes_t = m.slab_shapes_t
    p_local = sc.slab_pad
    for i in range(n_slabs):
        for l in range(fps):
            p_local[2 * l] = sc.pad[0, i * fps + l]
            p_local[2 * l + 1] = sc.pad[1, i * fps + l]
        fsi = fs[i * n_sm : (i + 1) * n_sm]
        for a in range(n_sm):
            row = shapes_t[a]
            acc = 0.0
            for c in range(2 * fps):
                acc += row[c] * p_local[c]
            fsi[a] += acc
    work = sc.work[0]
    for r in range(2):
        base = m.rail_start + (r * 3 + 1) * n_m
        # lateral: pads to the rigid slab; Φᵀ·Φ is sparse on the uniform fastening grid
        q = x[base : base + n_m]
        qd = v[base : base + n_m]
        fr = f[base : base + n_m]
        kp = m.pad_k[1]
        cp = m.pad_c[1]
        for k in range(n_m):
            work[k] = kp * q[k] + cp * qd[k]
        _sparse_subtract(m.gram_rows, m.gram_cols, m.gram_vals, work, fr)
        for i in range(n_slabs):
            row = m.slab_sum_shapes[i]
            support = kp * ql[i] + cp * qld[i]
            acc = 0.0
            for k in range(n_m):
                fr[k] += row[k] * support
                acc += row[k] * work[k]
            fl[i] += acc - fps * support
        # torsion: pads to ground
        base += n_m
        q = x[base : base + n_m]
        qd = v[base : base + n_m]
        fr = f[base : base + n_m]
        kp = m.pad_k[2]
        cp = m.pad_c[2]
        for k in range(n_m):
            work[k] = kp * q[k] + cp * qd[k]
        _sparse_subtract(m.gram_rows, m.gram_cols, m.gram_vals, work, fr)


@step_kernel()
def _sparse_subtract(rows, cols, vals, w, out):
    """out −= G·w for the sparse G given as (rows, cols, vals)."""
    for e in range(rows.shape[0]):
        out[rows[e]] -= vals[e] * w[cols[e]]


@step_kernel(fastmath=True)
def _axlebox_forces(m, x, v, f, sc):
    """The 8 axlebox tapered roller bearings (force on the axlebox at the bore, its virtual
    work on the housing modes, reaction on the journal) and the housing modes' own
    stiffness and damping (simulator/axlebox/housing_modes.py).

    State indices are read from the tables in place: an array view (a row, a slice) costs
    a reference count increment and decrement, more than the arithmetic around it."""
    d = sc.vec[0]  # the views once, not per bearing
    u = sc.vec[1]
    out = sc.vec[2]
    dof = m.dof
    hm = m.housing_modes
    n_h = m.housing_dof.shape[1]
    for k in range(N_WHEELS):
        w = m.ws_body[k // 2]
        b = m.ab_body[k]
        wx = dof[w, 0]
        wy = dof[w, 1]
        wz = dof[w, 2]
        w_roll = dof[w, 3]
        w_spin = dof[w, 4]
        w_yaw = dof[w, 5]
        bx = dof[b, 0]
        by = dof[b, 1]
        bz = dof[b, 2]
        sgn = 1.0 if k % 2 == 0 else -1.0
        bj = sgn * m.journal_half
        # the bore moves with the box and its flexible modes: z_bore = z + Σ φ_b·q
        z_bore = x[bz]
        vz_bore = v[bz]
        for i in range(n_h):
            j = m.housing_dof[k, i]
            z_bore += hm[i, 2] * x[j]
            vz_bore += hm[i, 2] * v[j]
        d[0] = x[wx] - bj * x[w_yaw] - x[bx]
        d[1] = x[wy] - x[by]
        d[2] = x[wz] + bj * x[w_roll] - z_bore
        u[0] = v[wx] - bj * v[w_yaw] - v[bx]
        u[1] = v[wy] - v[by]
        u[2] = v[wz] + bj * v[w_roll] - vz_bore
        bearing_force(
            m.bearing_params[k],
            m.defects[k, : m.n_defects[k]],
            d,
            u,
            x[w_spin],
            v[w_spin],
            out,
            sc.rollers,
        )
        f[bx] += out[0]
        f[by] += out[1]
        f[bz] += out[2]
        # modal force: the virtual work of the bearing force at the bore, φ_b·F; modal
        # stiffness and damping
        for i in range(n_h):
            j = m.housing_dof[k, i]
            f[j] += hm[i, 2] * out[2] - hm[i, 0] * x[j] - hm[i, 1] * v[j]
        f[wx] -= out[0]
        f[wy] -= out[1]
        f[wz] -= out[2]
        f[w_roll] -= bj * out[2]
        f[w_yaw] += bj * out[0]


@step_kernel(fastmath=True)
def _transmission_forces(m, x, v, f, sc, x_ref, speed, acc_ref):
    """Running resistance on the carbody and, per wheelset, the traction motor (torque on the
    rotor, reaction on the frame; a braking demand beyond its limit is applied by the axle's
    friction brake), the flexible coupling (rotor–pinion) and the helical mesh
    (pinion–gearwheel on the axle, along the line of action n in the x–z plane).

    The speed controller acts on the train's speed error in rotor terms, i·(v_ref − v)/r0,
    with its integral i·(x_ref − x)/r0 (the car's lag behind the reference); the
    feed-forward is (R(v_ref)·r0/4 + J·a_ref)/i with J the car's inertia per motor.
    """
    ratio = m.gear_ratio
    r0 = m.wheel_radius
    car = m.dof[0]
    f[car[0]] -= running_resistance_n(m.resistance, speed + v[car[0]])
    feed_forward = (
        running_resistance_n(m.resistance, speed) * r0 / (4.0 * ratio)
        + m.drive_inertia_per_acc * acc_ref
    )
    # the controller measures the train's speed (radar), not the wheels' (which creep): its
    # error in rotor terms is i·(v_ref − v)/r0, its integral i·(x_ref − x)/r0
    rate_error = -ratio * v[car[0]] / r0
    angle_error = -ratio * x[car[0]] / r0
    gy = m.gear_y
    out_p = sc.mesh[0]
    out_g = sc.mesh[1]
    for w in range(4):
        ws = m.dof[m.ws_body[w]]
        mo = m.dof[m.motor_body[w]]
        pn = m.dof[m.pinion_body[w]]
        rotor = mo[4]
        pin = pn[4]
        demand = demanded_torque_n_m(m.motor_params, feed_forward, rate_error, angle_error)
        torque = motor_limit_n_m(m.motor_params, demand)
        # blended braking: what the motor cannot brake, the axle's friction brake does (up to
        # its limit); both
        # fade out as the wheel stops (below BRAKE_FADE_RATE): braking never reverses it
        brake = max(ratio * min(demand - torque, 0.0), -m.brake_max_torque)
        if demand < 0.0:
            fade = min(max(v[ws[4]], 0.0) / BRAKE_FADE_RATE_RAD_S, 1.0)
            torque *= fade
            brake *= fade
        f[rotor] += torque
        f[ws[4]] += brake
        # the rotor turns about −y: the stator's reaction on the frame is +T about +y
        f[m.dof[m.frame_of_ws[w], 4]] += torque
        t_c = coupling_torque_n_m(m.coupling_params, x[rotor], x[pin], v[rotor], v[pin])
        f[pin] += t_c
        f[rotor] -= t_c
        nx = m.mesh_direction[w, 0]
        nz = m.mesh_direction[w, 1]
        loa_g = nx * (x[ws[0]] - gy * x[ws[5]]) + nz * (x[ws[2]] + gy * x[ws[3]])
        loa_g_rate = nx * (v[ws[0]] - gy * v[ws[5]]) + nz * (v[ws[2]] + gy * v[ws[3]])
        loa_p = nx * x[pn[0]] + nz * x[pn[2]]
        loa_p_rate = nx * v[pn[0]] + nz * v[pn[2]]
        gp = m.gear_params
        delta = mesh_deflection_m(gp, x[pin], x[ws[4]], loa_p, loa_g, x[pn[1]], x[ws[1]])
        delta_rate = mesh_deflection_m(
            gp, v[pin], v[ws[4]], loa_p_rate, loa_g_rate, v[pn[1]], v[ws[1]]
        )
        mesh_loads(gp, mesh_force_n(gp, x[ws[4]], delta, delta_rate), out_p, out_g)
        f[pn[0]] += out_p[0] * nx
        f[pn[1]] += out_p[1]
        f[pn[2]] += out_p[0] * nz
        f[pin] += out_p[2]
        fx = out_g[0] * nx
        fz = out_g[0] * nz
        f[ws[0]] += fx
        f[ws[1]] += out_g[1]
        f[ws[2]] += fz
        f[ws[3]] += gy * fz
        f[ws[4]] += out_g[2]
        f[ws[5]] -= gy * fx


@step_kernel(fastmath=True)
def _contact_forces(m, x, v, f, sc, x_ref, speed, irr, irr_x0, irr_dx, wheel_forces, with_track):
    """Wheel–rail contact of the 8 wheels; writes normal and lateral force per wheel. The
    contact forces' modal loads on the rails only ``with_track`` (``accelerations``).

    Per wheelset both rails' modal sums (z, y, ẏ, θ, θ̇ under each wheel: Σ φ_k·q_k) run in
    one pass over the mode values φ, and both rails' modal loads in another."""
    n_m = m.n_modes
    b0 = m.contact_half
    h = m.head_height
    v_reg = max(speed, m.min_creep_speed)
    phi = sc.phi
    for w in range(4):
        ws = m.dof[m.ws_body[w]]
        x_abs = x_ref + m.ws_x_nominal[w] + x[ws[0]]
        s_ring = x_abs - m.period * math.floor(x_abs / m.period)
        shapes_at(s_ring, m.period, phi)
        # the rails' blocks: left vertical, lateral, torsion, then the right's
        b_l = m.rail_start
        b_r = b_l + 3 * n_m
        qv_l = x[b_l : b_l + n_m]
        ql_l = x[b_l + n_m : b_l + 2 * n_m]
        qld_l = v[b_l + n_m : b_l + 2 * n_m]
        qt_l = x[b_l + 2 * n_m : b_l + 3 * n_m]
        qtd_l = v[b_l + 2 * n_m : b_l + 3 * n_m]
        qv_r = x[b_r : b_r + n_m]
        ql_r = x[b_r + n_m : b_r + 2 * n_m]
        qld_r = v[b_r + n_m : b_r + 2 * n_m]
        qt_r = x[b_r + 2 * n_m : b_r + 3 * n_m]
        qtd_r = v[b_r + 2 * n_m : b_r + 3 * n_m]
        zl = 0.0
        yl = 0.0
        vyl = 0.0
        tl = 0.0
        vtl = 0.0
        zr = 0.0
        yr = 0.0
        vyr = 0.0
        tr = 0.0
        vtr = 0.0
        for k in range(n_m):
            p = phi[k]
            zl += p * qv_l[k]
            yl += p * ql_l[k]
            vyl += p * qld_l[k]
            tl += p * qt_l[k]
            vtl += p * qtd_l[k]
            zr += p * qv_r[k]
            yr += p * ql_r[k]
            vyr += p * qld_r[k]
            tr += p * qt_r[k]
            vtr += p * qtd_r[k]
        # each wheel's loads on its rail: normal, lateral (no new scratch arrays: every
        # kernel taking the Scratch passes each of its arrays)
        n_l = 0.0
        y_l = 0.0
        n_r = 0.0
        y_r = 0.0
        # the wheelset's z is its centre's rise above the height it has on round wheels of
        # the axle's mean true radius r_axle
        r_axle = 0.5 * (m.wheel_radii[2 * w] + m.wheel_radii[2 * w + 1])
        for side in range(2):
            sgn = 1.0 if side == 0 else -1.0
            r0 = m.wheel_radii[2 * w + side]
            iz, _ = _irregularity(irr, side, irr_x0, irr_dx, x_abs)
            iy, diy = _irregularity(irr, 2 + side, irr_x0, irr_dx, x_abs)
            if side == 0:
                z_rail, y_rail, vy_rail, th, vth = zl, yl, vyl, tl, vtl
            else:
                z_rail, y_rail, vy_rail, th, vth = zr, yr, vyr, tr, vtr
            y_head = y_rail - h * th + iy
            vy_head = vy_rail - h * vth + diy * speed
            dy = x[ws[1]] - y_head
            rr = rolling_radius_m(r0, m.conicity, sgn, dy)
            # the tread under the contact: out-of-roundness and flats at the spin angle
            dr = wheel_profile_m(m.wheel_oor, 2 * w + side, x[ws[4]])
            z_wheel = x[ws[2]] + sgn * b0 * x[ws[3]] - (rr - r_axle) - dr
            penetration = z_rail + iz - z_wheel
            normal = hertz_normal_force_n(penetration, m.hertz_g)
            slip_x = speed + v[ws[0]] - sgn * b0 * v[ws[5]] - rr * v[ws[4]]
            slip_y = v[ws[1]] + rr * v[ws[3]] - speed * x[ws[5]] - vy_head
            # a·b ∝ N^(2/3) = δ/G (Hertz), without a fractional power
            ab = m.ellipse_ab_per_n23 * max(penetration, 0.0) / m.hertz_g
            saturated_creep_forces_n(
                slip_x / v_reg,
                slip_y / v_reg,
                m.f11_per_ab * ab,
                m.f22_per_ab * ab,
                m.friction * normal,
                sc.creep,
            )
            fx = sc.creep[0]
            fy = sc.creep[1] - sgn * m.conicity * normal
            fy += flange_force_n(sgn, dy, m.flange_clearance, m.flange_stiffness)
            f[ws[0]] += fx
            f[ws[1]] += fy
            f[ws[2]] += normal
            f[ws[3]] += sgn * b0 * normal + rr * fy
            f[ws[4]] -= rr * fx
            f[ws[5]] -= sgn * b0 * fx
            if side == 0:
                n_l = normal
                y_l = fy
            else:
                n_r = normal
                y_r = fy
            wheel_forces[2 * w + side] = normal
            wheel_forces[N_WHEELS + 2 * w + side] = fy
        if with_track:
            fv_l = f[b_l : b_l + n_m]
            fl_l = f[b_l + n_m : b_l + 2 * n_m]
            ft_l = f[b_l + 2 * n_m : b_l + 3 * n_m]
            fv_r = f[b_r : b_r + n_m]
            fl_r = f[b_r + n_m : b_r + 2 * n_m]
            ft_r = f[b_r + 2 * n_m : b_r + 3 * n_m]
            hy_l = h * y_l
            hy_r = h * y_r
            for k in range(n_m):
                p = phi[k]
                fv_l[k] -= p * n_l
                fl_l[k] -= p * y_l
                ft_l[k] += p * hy_l
                fv_r[k] -= p * n_r
                fl_r[k] -= p * y_r
                ft_r[k] += p * hy_r


@step_kernel(fastmath=True)
def accelerations(
    m, x, v, x_ref, speed, acc_ref, irr, irr_x0, irr_dx, sc, wheel_forces, out, with_track
):
    """out = M⁻¹·F(x, v) at reference position x_ref (m), speed (m/s), acceleration (m/s²).

    Also keeps in ``sc.held`` the forces on the fast DOF (``Model.fast_dof``: axleboxes,
    housing modes) other than the bearings': gravity, d'Alembert and suspensions.

    With ``with_track`` False the track's forces (its own: modal, pads, mortar; and the
    wheels' on the rails) are left out: the track DOF's entries are then not its
    accelerations (the multirate integrator does not read them between the track's
    steps)."""
    f = sc.forces
    # without the track's forces only the vehicle's accelerations are computed
    n = f.shape[0] if with_track else m.rail_start
    const_force = m.const_force
    long_mass = m.long_mass
    for i in range(n):
        f[i] = const_force[i] - long_mass[i] * acc_ref
    add_suspension_forces(
        m.dof, m.el_bodies, m.el_points, m.el_k, m.el_c, m.el_pre, m.el_kr, x, v, f, sc.points
    )
    # what acts on the bearings' fast DOF besides the bearings (``bearing_accelerations``)
    held = sc.held
    for i in m.fast_dof:
        held[i] = f[i]
    _axlebox_forces(m, x, v, f, sc)
    _transmission_forces(m, x, v, f, sc, x_ref, speed, acc_ref)
    if with_track:
        _track_forces(m, x, v, f, sc)
    _contact_forces(m, x, v, f, sc, x_ref, speed, irr, irr_x0, irr_dx, wheel_forces, with_track)
    inv_mass = m.inv_mass
    for i in range(n):
        out[i] = f[i] * inv_mass[i]


@step_kernel(fastmath=True)
def bearing_accelerations(m, x, v, sc, out):
    """out[fast DOF] = M⁻¹·F for the axleboxes and their housing modes (``Model.fast_dof``)
    between the vehicle's steps: the bearings' forces at (x, v) plus ``sc.held``, the
    other forces on them at the last ``accelerations`` (primary suspension, gravity: soft
    or constant). Other entries of ``out`` are left as they are."""
    f = sc.forces
    held = sc.held
    for i in m.fast_dof:
        f[i] = held[i]
    _axlebox_forces(m, x, v, f, sc)
    inv_mass = m.inv_mass
    for i in m.fast_dof:
        out[i] = f[i] * inv_mass[i]
