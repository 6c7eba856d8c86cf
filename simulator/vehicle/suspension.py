"""Primary and secondary suspensions as linear spring–damper elements between body points.

Element e joins point r_a of body a (above) to point r_b of body b (below), both relative to
the bodies' nominal CGs. Small-angle kinematics of a point r on a body with DOF
(x, y, z, φ, β, ψ):  u = (x + β·r_z − ψ·r_y,  y + ψ·r_x − φ·r_z,  z + φ·r_y − β·r_x).
The force on a is F = P − K·(u_a − u_b) − C·(u̇_a − u̇_b) (diagonal K, C; P the static
preload so that the nominal position is the equilibrium), −F on b, with moments r × F; a
rotational stiffness K_r (anti-roll bar, axlebox swing-arm bush) adds the moment
−K_r·(θ_a − θ_b) on a and its opposite on b.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from simulator.parameters import GRAVITY_M_S2, VehicleParameters
from simulator.step_kernel import step_kernel
from simulator.vehicle.bodies import Body


@dataclass(frozen=True)
class SuspensionTable:
    bodies: np.ndarray  # (n, 2) int64: body a, body b
    points: np.ndarray  # (n, 6): r_a (3), r_b (3), m
    stiffness: np.ndarray  # (n, 3) N/m
    damping: np.ndarray  # (n, 3) N·s/m
    preload: np.ndarray  # (n, 3) N, on body a
    rotational: np.ndarray  # (n, 3) N·m/rad about x, y, z


def suspension_table(vehicle: VehicleParameters, bodies: list[Body]) -> SuspensionTable:
    """Secondary (air springs, lateral and anti-yaw dampers), primary (per axlebox) elements
    and the transmissions' mounts (the axlebox's housing modes are in ``forces``)."""
    names = [b.name for b in bodies]
    sec, pri = vehicle.secondary, vehicle.primary
    g = GRAVITY_M_S2
    carbody = bodies[names.index("carbody")]
    rows: list[tuple] = []
    no_rotation = (0.0, 0.0, 0.0)
    carbody_share = carbody.mass_kg * g / 4
    for i in (1, 2):
        frame_i = names.index(f"frame{i}")
        frame = bodies[frame_i]
        for side in (1.0, -1.0):
            y_air = side * sec.half_spacing_m
            za = sec.height_m - carbody.position_m[2]
            zb = sec.height_m - frame.position_m[2]
            rows.append(
                (
                    0,
                    frame_i,
                    (frame.position_m[0], y_air, za),
                    (0.0, y_air, zb),
                    (sec.stiffness_x_n_m, sec.stiffness_y_n_m, sec.stiffness_z_n_m),
                    (0.0, sec.damping_y_n_s_m, sec.damping_z_n_s_m),
                    (0.0, 0.0, carbody_share),
                    no_rotation,
                )
            )
            y_yaw = side * sec.anti_yaw_half_spacing_m
            rows.append(
                (
                    0,
                    frame_i,
                    (frame.position_m[0], y_yaw, za),
                    (0.0, y_yaw, zb),
                    (0.0, 0.0, 0.0),
                    (sec.anti_yaw_damping_n_s_m, 0.0, 0.0),
                    (0.0, 0.0, 0.0),
                    no_rotation,
                )
            )
        rows.append(
            (
                0,
                frame_i,
                (frame.position_m[0], 0.0, 0.0),
                (0.0, 0.0, 0.0),
                (0.0, 0.0, 0.0),
                (0.0, 0.0, 0.0),
                (0.0, 0.0, 0.0),
                (sec.anti_roll_stiffness_n_m_rad, 0.0, 0.0),
            )
        )
    t = vehicle.transmission
    hanger_n = hanger_load_n(vehicle)
    # per axlebox: its share of the carbody, of its frame and of the two motors and gearbox
    # hangers that the frame carries
    frame_share = {
        i: bodies[names.index(f"frame{i}")].mass_kg + 2 * (t.motor.stator_mass_kg + hanger_n / g)
        for i in (1, 2)
    }
    for k, body in enumerate(b for b in bodies if b.kind == "axlebox"):
        box_i = names.index(body.name)
        frame_no = 1 if k < 4 else 2
        frame_i = names.index(f"frame{frame_no}")
        frame = bodies[frame_i]
        load = carbody.mass_kg * g / 8 + frame_share[frame_no] * g / 4
        rows.append(
            (
                frame_i,
                box_i,
                (
                    body.position_m[0] - frame.position_m[0],
                    body.position_m[1],
                    body.position_m[2] - frame.position_m[2],
                ),
                (0.0, 0.0, 0.0),
                (pri.stiffness_x_n_m, pri.stiffness_y_n_m, pri.stiffness_z_n_m),
                (pri.damping_x_n_s_m, pri.damping_y_n_s_m, pri.damping_z_n_s_m),
                (0.0, 0.0, load),
                (0.0, vehicle.axlebox.pitch_restraint_n_m_rad, 0.0),
            )
        )
    rows += _transmission_rows(vehicle, bodies, hanger_n)
    return SuspensionTable(
        bodies=np.array([[r[0], r[1]] for r in rows], dtype=np.int64),
        points=np.array([[*r[2], *r[3]] for r in rows]),
        stiffness=np.array([r[4] for r in rows]),
        damping=np.array([r[5] for r in rows]),
        preload=np.array([r[6] for r in rows]),
        rotational=np.array([r[7] for r in rows]),
    )


def hanger_load_n(vehicle: VehicleParameters) -> float:
    """Static force in the gearbox hanger, N: the moment about the axle of the gearbox's and
    the pinion's weights over the hanger's lever, H = g·(m_g·e + m_p·a)/h."""
    t = vehicle.transmission
    moment = (
        t.gearbox.mass_kg * t.layout.gearbox_cg_from_axle_m + t.pinion.mass_kg * t.centre_distance_m
    )
    return GRAVITY_M_S2 * moment / t.layout.hanger_from_axle_m


def _transmission_rows(vehicle: VehicleParameters, bodies: list[Body], hanger_n: float) -> list:
    """Motor mounts (frame–stator), pinion bearings (gearbox–pinion), gearbox bearings
    (axle–gearbox) and the gearbox hanger (frame–gearbox), preloaded with the static loads.
    The stator's and pinion's points are their CGs, so no moment reaches their rotation DOF."""
    t = vehicle.transmission
    g = GRAVITY_M_S2
    names = [b.name for b in bodies]
    none = (0.0, 0.0, 0.0)
    rows: list[tuple] = []
    for i in range(4):
        wheelset = bodies[names.index(f"wheelset{i + 1}")]
        frame_i = names.index("frame1" if i < 2 else "frame2")
        frame = bodies[frame_i]
        motor_i, gearbox_i, pinion_i = (
            names.index(f"{kind}{i + 1}") for kind in ("motor", "gearbox", "pinion")
        )
        motor, gearbox, pinion = bodies[motor_i], bodies[gearbox_i], bodies[pinion_i]
        toward = 1.0 if pinion.position_m[0] > wheelset.position_m[0] else -1.0
        hanger_x = wheelset.position_m[0] + toward * t.layout.hanger_from_axle_m

        def relative(point, body):
            return tuple(p - q for p, q in zip(point, body.position_m, strict=True))

        gear_point = (wheelset.position_m[0], t.layout.gear_y_m, wheelset.position_m[2])
        hanger_point = (hanger_x, t.layout.gear_y_m, gearbox.position_m[2])
        weight_on_axle = (t.gearbox.mass_kg + t.pinion.mass_kg) * g - hanger_n
        for a, ra, b, rb, mount, preload in (
            (
                motor_i,
                none,
                frame_i,
                relative(motor.position_m, frame),
                t.motor.mounts,
                t.motor.stator_mass_kg * g,
            ),
            (
                pinion_i,
                none,
                gearbox_i,
                relative(pinion.position_m, gearbox),
                t.pinion.bearings,
                t.pinion.mass_kg * g,
            ),
            (
                gearbox_i,
                relative(gear_point, gearbox),
                bodies.index(wheelset),
                (0.0, t.layout.gear_y_m, 0.0),
                t.gearbox.bearings,
                weight_on_axle,
            ),
            (
                gearbox_i,
                relative(hanger_point, gearbox),
                frame_i,
                relative(hanger_point, frame),
                t.gearbox.hanger,
                hanger_n,
            ),
        ):
            rows.append(
                (a, b, ra, rb, mount.stiffness_n_m, mount.damping_n_s_m, (0.0, 0.0, preload), none)
            )
    return rows


@step_kernel(fastmath=True)
def _point(q, rx, ry, rz):
    """Small-angle motion of point r of a body with padded DOF q (6)."""
    return q[0] + q[4] * rz - q[5] * ry, q[1] + q[5] * rx - q[3] * rz, q[2] + q[3] * ry - q[4] * rx


@step_kernel(fastmath=True)
def _add_point_force(g, rx, ry, rz, fx, fy, fz):
    """g (6) += F at point r and its moment r × F."""
    g[0] += fx
    g[1] += fy
    g[2] += fz
    g[3] += ry * fz - rz * fy
    g[4] += rz * fx - rx * fz
    g[5] += rx * fy - ry * fx


@step_kernel(fastmath=True)
def add_suspension_forces(
    dof_table, el_bodies, el_points, el_k, el_c, el_pre, el_kr, x, v, forces, work
):
    """Accumulate every suspension element's forces into ``forces``.

    ``work`` is a (3, n_bodies, 6) scratch: padded body displacements, velocities, forces.
    """
    n_bodies = dof_table.shape[0]
    bx = work[0]
    bv = work[1]
    bf = work[2]
    for i in range(n_bodies):
        for c in range(6):
            d = dof_table[i, c]
            bx[i, c] = x[d] if d >= 0 else 0.0
            bv[i, c] = v[d] if d >= 0 else 0.0
            bf[i, c] = 0.0
    for e in range(el_bodies.shape[0]):
        ia = el_bodies[e, 0]
        ib = el_bodies[e, 1]
        p = el_points[e]
        ua = _point(bx[ia], p[0], p[1], p[2])
        ub = _point(bx[ib], p[3], p[4], p[5])
        va = _point(bv[ia], p[0], p[1], p[2])
        vb = _point(bv[ib], p[3], p[4], p[5])
        f0 = el_pre[e, 0] - el_k[e, 0] * (ua[0] - ub[0]) - el_c[e, 0] * (va[0] - vb[0])
        f1 = el_pre[e, 1] - el_k[e, 1] * (ua[1] - ub[1]) - el_c[e, 1] * (va[1] - vb[1])
        f2 = el_pre[e, 2] - el_k[e, 2] * (ua[2] - ub[2]) - el_c[e, 2] * (va[2] - vb[2])
        _add_point_force(bf[ia], p[0], p[1], p[2], f0, f1, f2)
        _add_point_force(bf[ib], p[3], p[4], p[5], -f0, -f1, -f2)
        for c in range(3):
            if el_kr[e, c] != 0.0:
                moment = -el_kr[e, c] * (bx[ia, 3 + c] - bx[ib, 3 + c])
                bf[ia, 3 + c] += moment
                bf[ib, 3 + c] -= moment
    for i in range(n_bodies):
        for c in range(6):
            d = dof_table[i, c]
            if d >= 0:
                forces[d] += bf[i, c]
