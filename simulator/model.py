"""Assembly of the compiled model: parameters → the arrays the numba kernels read.

The state vector (``IndexMap``): vehicle DOF (carbody, frames, wheelsets, axleboxes), then
the track blocks: for each rail (left, right) and direction (vertical, lateral, torsion) the
ring modes, then the slabs' vertical modes (mass-normalised) and their lateral rigid
translations. Track coordinates are measured from the track's own static state under its
weight; the vehicle's weight is applied as gravity.
"""

from __future__ import annotations

import math
from collections import namedtuple
from dataclasses import dataclass

import numpy as np

from simulator.axlebox.housing_modes import pack_modes
from simulator.bearing.defects import MAX_DEFECTS_PER_AXLEBOX
from simulator.contact.creep import kalker_coefficients
from simulator.contact.hertz import ellipse_coefficients, hertz_constant_m_per_n23
from simulator.parameters import (
    GRAVITY_M_S2,
    ContactParameters,
    TrackParameters,
    VehicleParameters,
)
from simulator.track.rail_modes import RailModes, harmonics_for, mode_shapes, rail_modes
from simulator.track.slab import SlabModes, slab_modes, slab_shapes_at
from simulator.transmission import coupling, gear_mesh, motor_torque
from simulator.vehicle.bodies import (
    PITCH,
    ROLL,
    YAW,
    IndexMap,
    X,
    Y,
    Z,
    build_index_map,
    car_bodies,
    towards_bogie_centre,
    wheelset_positions_m,
)
from simulator.vehicle.suspension import suspension_table
from simulator.vehicle.wheels import N_ANGLES

RAILS = ("left", "right")
DIRECTIONS = ("vertical", "lateral", "torsion")

Model = namedtuple(
    "Model",
    [
        # vehicle
        "dof",  # (n_bodies, 6) int64
        "inv_mass",  # (n,) 1/kg or 1/(kg·m²)
        "const_force",  # (n,) gravity, N
        "long_mass",  # (n,) kg on longitudinal DOF: d'Alembert −m·a_ref
        "el_bodies",
        "el_points",
        "el_k",
        "el_c",
        "el_pre",
        "el_kr",
        "ws_body",  # (4,) body index of the wheelsets
        "ws_x_nominal",  # (4,) m from the car centre
        "ab_body",  # (8,) body index of the axleboxes
        "housing_dof",  # (8, n_h) state index of each axlebox's housing modal coordinates
        "housing_modes",  # (n_h, 4): k, c, bore and sensor participation (housing_modes.py)
        "fast_dof",  # state index of what the bearings push: axlebox x, y, z, housing modes
        "slow_dof",  # the other vehicle DOF (integrator: the vehicle's longer step)
        "bearing_slow_dof",  # the slow DOF the bearings read: the wheelsets' 6
        "bearing_params",  # (8, n_params): packed tapered-roller parameters of each axlebox
        "defects",  # (8, n_max, n_cols)
        "n_defects",  # (8,) int64
        # transmission, per wheelset (every one motored)
        "motor_body",  # (4,) body index of the traction motors (pitch column: rotor angle)
        "pinion_body",  # (4,) body index of the pinions (pitch column: rotation)
        "frame_of_ws",  # (4,) body index of the frame carrying each motor
        "mesh_direction",  # (4, 2): x, z of the line of action (the pinion pushes the gear)
        "gear_y",  # lateral position of the gearwheels on the axles, m
        "gear_params",  # packed ``gear_mesh`` parameters
        "coupling_params",  # packed ``coupling`` parameters
        "motor_params",  # packed ``motor_torque`` parameters
        "resistance",  # [a, b, c] of the car's running resistance
        "gear_ratio",
        "brake_max_torque",  # N·m per axle, friction brake
        "drive_inertia_per_acc",  # N·m at the rotor per m/s² of reference acceleration
        "wheel_radius",  # nominal (the controller's)
        "wheel_radii",  # (8,) true rolling radius of each wheel
        "wheel_oor",  # (8, N_ANGLES + 3) radius deviation by wheel angle (vehicle/wheels.py)
        "contact_half",
        "journal_half",
        # contact
        "hertz_g",
        "conicity",
        "flange_clearance",
        "flange_stiffness",
        "friction",
        "ellipse_ab_per_n23",  # a·b = this · N^(2/3), m²
        "f11_per_ab",  # G·C11, N/m²
        "f22_per_ab",
        "min_creep_speed",
        "head_height",
        # track
        "period",
        "n_modes",
        "rail_start",  # index of the first rail mode
        "track_k",  # (n_track,) diagonal stiffness of the track DOF: rail and slab modes,
        "track_c",  # slab lateral supports; and damping
        "pad_k",  # (3,)
        "pad_c",  # (3,)
        "fastening_shapes",  # (n_fastenings, n_modes)
        "fastening_basis",  # (n_fastenings, n_distinct): the distinct columns Ψ of Φ
        "fold_index",  # (n_modes,) column of Ψ equal to ± this mode's column (−1: zero)
        "fold_sign",  # (n_modes,) that sign
        "gram_rows",  # sparse Φᵀ·Φ over the fastenings: rows, cols, values
        "gram_cols",
        "gram_vals",
        "slab_sum_shapes",  # (n_slabs, n_modes): Σ of Φ over each slab's fastenings
        "fastenings_per_slab",
        "slab_start",
        "slab_n_modes",
        "slab_shapes",  # (n_fastenings, 2, n_slab_modes) under the left and right rail
        "slab_shapes_t",  # (n_slab_modes, 2·fps): one slab's shapes, column 2l + rail
        "slab_gram",  # (n_slab_modes, n_slab_modes): Σ over one slab's support points of Sᵀ·S
        "slab_lat_start",
        "mortar_k",
        "mortar_c",
    ],
)


@dataclass(frozen=True)
class AssembledModel:
    """The compiled model's arrays plus what Python needs to read its state."""

    model: Model
    index: IndexMap
    rails: RailModes
    slab: SlabModes
    vehicle: VehicleParameters
    track: TrackParameters
    contact: ContactParameters

    @property
    def n_state(self) -> int:
        return self.index.size


def assemble(
    vehicle: VehicleParameters,
    track: TrackParameters,
    contact: ContactParameters,
    bearing_params: np.ndarray,
    defects: list[np.ndarray],
    wheel_radii: np.ndarray | None = None,
    wheel_oor: np.ndarray | None = None,
) -> AssembledModel:
    """Build the model arrays; ``bearing_params`` holds one packed parameter row per axlebox
    (so that each bearing can have its own seeded slip table), ``defects`` one (n_i, n_cols)
    table per axlebox; ``wheel_radii`` (8,) the true rolling radii (default: nominal) and
    ``wheel_oor`` (8, N_ANGLES + 3) their radius deviation tables (default: round)."""
    if bearing_params.ndim != 2 or bearing_params.shape[0] != 8:
        raise ValueError(f"need one parameter row per axlebox (8, n), got {bearing_params.shape}")
    if len(defects) != 8:
        raise ValueError(f"need one defect table per axlebox (8), got {len(defects)}")
    rails = rail_modes(track)
    n_modes = rails.n_modes
    n_h = harmonics_for(track)
    slab = slab_modes(track.slab)
    n_sm = slab.n_modes
    fps = track.slab.fastenings_per_slab
    n_fast = track.slabs * fps
    bodies = car_bodies(vehicle)
    blocks = [(f"rail-{r}-{d}", n_modes) for r in RAILS for d in DIRECTIONS]
    blocks += [("slab-vertical", track.slabs * n_sm), ("slab-lateral", track.slabs)]
    index = build_index_map(bodies, blocks)
    n = index.size

    mass = np.zeros(n)
    const_force = np.zeros(n)
    long_mass = np.zeros(n)
    for i, body in enumerate(bodies):
        row = index.dof_table[i]
        for col in (X, Y, Z):
            if row[col] >= 0:
                mass[row[col]] = body.mass_kg
        for col, inertia in zip((ROLL, PITCH, YAW), body.inertia_kg_m2, strict=True):
            if row[col] >= 0:
                mass[row[col]] = inertia
        if body.kind != "housing":  # modal coordinates carry no net mass: no weight
            const_force[row[Z]] = -body.mass_kg * GRAVITY_M_S2
        long_mass[row[X]] = body.mass_kg

    track_k = np.zeros(n)
    track_c = np.zeros(n)
    zeta = track.rail.modal_damping_ratio
    for d, (m_modal, k_modal) in enumerate(
        (
            (rails.mass_vertical_kg, rails.stiffness_vertical_n_m),
            (rails.mass_vertical_kg, rails.stiffness_lateral_n_m),
            (rails.inertia_torsion_kg_m2, rails.stiffness_torsion_n_m),
        )
    ):
        for r in RAILS:
            block = index_slice(index, f"rail-{r}-{DIRECTIONS[d]}")
            mass[block] = m_modal
            track_k[block] = k_modal
            track_c[block] = 2 * zeta * np.sqrt(k_modal * m_modal)

    slab_start, _ = index.track_blocks["slab-vertical"]
    mass[index_slice(index, "slab-vertical")] = 1.0
    slab_lat_start, _ = index.track_blocks["slab-lateral"]
    mass[index_slice(index, "slab-lateral")] = slab.mass_kg

    spacing = track.fastening.spacing_m
    x_fast = (np.arange(n_fast) + 0.5) * spacing
    fastening_shapes = np.ascontiguousarray(mode_shapes(n_h, track.period_m, x_fast))
    basis_columns, fold_index, fold_sign = fold_aliased_columns(fastening_shapes)
    gram = fastening_shapes.T @ fastening_shapes
    gram[np.abs(gram) < 1e-9 * n_fast] = 0.0
    gram_rows, gram_cols = np.nonzero(gram)
    slab_sum_shapes = fastening_shapes.reshape(track.slabs, fps, n_modes).sum(axis=1)
    slab_period = fps * spacing
    joint = slab_period - track.slab.length_m
    if joint < 0:
        raise ValueError(
            f"slab length {track.slab.length_m} m exceeds its {fps} fastenings × {spacing} m"
        )
    x_local = (np.arange(fps) + 0.5) * spacing - 0.5 * joint
    rail_y = 0.5 * track.gauge_m + 0.0375
    shapes_left = slab_shapes_at(slab, track.slab, x_local, np.full(fps, rail_y))
    shapes_right = slab_shapes_at(slab, track.slab, x_local, np.full(fps, -rail_y))
    slab_shapes = np.zeros((n_fast, 2, n_sm))
    for j in range(n_fast):
        slab_shapes[j, 0] = shapes_left[j % fps]
        slab_shapes[j, 1] = shapes_right[j % fps]
    omega_slab = 2 * math.pi * slab.frequencies_hz
    track_k[index_slice(index, "slab-vertical")] = np.tile(omega_slab**2, track.slabs)
    track_c[index_slice(index, "slab-vertical")] = np.tile(
        2 * track.slab.modal_damping_ratio * omega_slab, track.slabs
    )
    # lateral supports of each slab: one per fastening and rail
    track_k[index_slice(index, "slab-lateral")] = 2 * fps * track.slab.lateral_stiffness_n_m
    track_c[index_slice(index, "slab-lateral")] = 2 * fps * track.slab.lateral_damping_n_s_m
    slab_shapes_t = np.empty((n_sm, 2 * fps))
    slab_shapes_t[:, 0::2] = shapes_left.T
    slab_shapes_t[:, 1::2] = shapes_right.T

    table = suspension_table(vehicle, bodies)
    ws_body = np.array([i for i, b in enumerate(bodies) if b.kind == "wheelset"], dtype=np.int64)
    ab_body = np.array([i for i, b in enumerate(bodies) if b.kind == "axlebox"], dtype=np.int64)
    n_h = len(vehicle.axlebox.housing_modes)
    housing_body = [i for i, b in enumerate(bodies) if b.kind == "housing"]
    housing_dof = np.array([index.dof_table[i, Z] for i in housing_body], dtype=np.int64).reshape(
        8, n_h
    )
    fast_dof = np.sort(
        np.concatenate([index.dof_table[ab_body][:, [X, Y, Z]].ravel(), housing_dof.ravel()])
    )
    slow_dof = np.setdiff1d(np.arange(index.n_vehicle), fast_dof)
    ws_dof = index.dof_table[ws_body].ravel()
    bearing_slow_dof = np.sort(ws_dof[ws_dof >= 0])
    if wheel_radii is None:
        wheel_radii = np.full(8, vehicle.wheelset.wheel_radius_m)
    if wheel_oor is None:
        wheel_oor = np.zeros((8, N_ANGLES + 3))
    if wheel_radii.shape != (8,) or wheel_oor.shape != (8, N_ANGLES + 3):
        raise ValueError("need 8 wheel radii and 8 wheel profile tables")
    n_cols = max(t.shape[1] for t in defects) if defects else 1
    n_max = max(MAX_DEFECTS_PER_AXLEBOX, max(t.shape[0] for t in defects))
    defect_table = np.zeros((8, n_max, n_cols))
    for k, t in enumerate(defects):
        defect_table[k, : t.shape[0], : t.shape[1]] = t

    w = vehicle.wheelset
    c_a, c_b = ellipse_coefficients(
        w.wheel_radius_m,
        contact.rail_head_radius_m,
        contact.wheel_young_modulus_pa,
        contact.poisson_ratio,
    )
    c11, c22 = kalker_coefficients(c_a / c_b)
    fast = track.fastening
    s = track.slab
    model = Model(
        dof=index.dof_table,
        inv_mass=1.0 / mass,
        const_force=const_force,
        long_mass=long_mass,
        el_bodies=table.bodies,
        el_points=table.points,
        el_k=table.stiffness,
        el_c=table.damping,
        el_pre=table.preload,
        el_kr=table.rotational,
        ws_body=ws_body,
        ws_x_nominal=np.array(wheelset_positions_m(vehicle)),
        ab_body=ab_body,
        housing_dof=housing_dof,
        housing_modes=pack_modes(vehicle.axlebox.housing_modes).reshape(n_h, 4),
        fast_dof=fast_dof.astype(np.int64),
        slow_dof=slow_dof.astype(np.int64),
        bearing_slow_dof=bearing_slow_dof.astype(np.int64),
        bearing_params=np.ascontiguousarray(bearing_params, dtype=np.float64),
        defects=defect_table,
        n_defects=np.array([t.shape[0] for t in defects], dtype=np.int64),
        **_transmission_arrays(vehicle, bodies),
        wheel_radius=w.wheel_radius_m,
        wheel_radii=np.ascontiguousarray(wheel_radii, dtype=np.float64),
        wheel_oor=np.ascontiguousarray(wheel_oor, dtype=np.float64),
        contact_half=w.contact_half_distance_m,
        journal_half=w.journal_half_span_m,
        hertz_g=hertz_constant_m_per_n23(w.wheel_radius_m),
        conicity=contact.conicity,
        flange_clearance=contact.flange_clearance_m,
        flange_stiffness=contact.flange_stiffness_n_m,
        friction=contact.friction_coefficient,
        ellipse_ab_per_n23=c_a * c_b,
        f11_per_ab=contact.shear_modulus_pa * c11,
        f22_per_ab=contact.shear_modulus_pa * c22,
        min_creep_speed=contact.min_creep_speed_m_s,
        head_height=track.rail.head_height_m,
        period=track.period_m,
        n_modes=n_modes,
        rail_start=index.track_blocks["rail-left-vertical"][0],
        track_k=track_k[index.n_vehicle :],
        track_c=track_c[index.n_vehicle :],
        pad_k=np.array(
            [
                fast.stiffness_vertical_n_m,
                fast.stiffness_lateral_n_m,
                fast.stiffness_torsion_n_m_rad,
            ]
        ),
        pad_c=np.array(
            [
                fast.damping_vertical_n_s_m,
                fast.damping_lateral_n_s_m,
                fast.damping_torsion_n_m_s_rad,
            ]
        ),
        fastening_shapes=fastening_shapes,
        fastening_basis=np.ascontiguousarray(fastening_shapes[:, basis_columns]),
        fold_index=fold_index,
        fold_sign=fold_sign,
        gram_rows=gram_rows.astype(np.int64),
        gram_cols=gram_cols.astype(np.int64),
        gram_vals=gram[gram_rows, gram_cols],
        slab_sum_shapes=np.ascontiguousarray(slab_sum_shapes),
        fastenings_per_slab=fps,
        slab_start=slab_start,
        slab_n_modes=n_sm,
        slab_shapes=slab_shapes,
        slab_shapes_t=slab_shapes_t,
        slab_gram=shapes_left.T @ shapes_left + shapes_right.T @ shapes_right,
        slab_lat_start=slab_lat_start,
        mortar_k=s.mortar_stiffness_n_m,
        mortar_c=s.mortar_damping_n_s_m,
    )
    return AssembledModel(model, index, rails, slab, vehicle, track, contact)


def _transmission_arrays(vehicle: VehicleParameters, bodies: list) -> dict:
    """The transmission's fields of ``Model``."""
    t = vehicle.transmission
    w = vehicle.wheelset
    names = [b.name for b in bodies]
    ratio = t.gears.gear_ratio
    alpha_t = t.gears.transverse_pressure_angle_rad
    direction = np.zeros((4, 2))
    for i in range(4):
        # the pinion, at +toward·a from the axle, pushes the gear's tooth against the wheel's
        # rolling direction there, and away from itself: n = −toward·(sin αt, cos αt)
        toward = towards_bogie_centre(vehicle, i)
        direction[i] = -toward * math.sin(alpha_t), -toward * math.cos(alpha_t)
    rotating = w.spin_inertia_kg_m2 + ratio**2 * (
        t.motor.rotor_inertia_kg_m2 + t.pinion.spin_inertia_kg_m2
    )
    return {
        "motor_body": np.array([names.index(f"motor{i + 1}") for i in range(4)], dtype=np.int64),
        "pinion_body": np.array([names.index(f"pinion{i + 1}") for i in range(4)], dtype=np.int64),
        "frame_of_ws": np.array([names.index("frame1")] * 2 + [names.index("frame2")] * 2),
        "mesh_direction": direction,
        "gear_y": t.layout.gear_y_m,
        "gear_params": gear_mesh.pack_params(t.gears),
        "coupling_params": coupling.pack_params(t.coupling),
        "motor_params": motor_torque.pack_params(t.control, t.resistance),
        "resistance": motor_torque.pack_resistance(t.resistance),
        "gear_ratio": ratio,
        "brake_max_torque": w.brake_max_torque_n_m,
        "drive_inertia_per_acc": (
            vehicle.total_mass_kg / 4 * w.wheel_radius_m + rotating / w.wheel_radius_m
        )
        / ratio,
    }


def index_slice(index: IndexMap, block: str) -> slice:
    start, length = index.track_blocks[block]
    return slice(start, start + length)


def fold_aliased_columns(shapes: np.ndarray) -> tuple[list[int], np.ndarray, np.ndarray]:
    """Distinct columns of ``shapes`` and, per column, which distinct one it equals and the
    sign (index −1 for a column that vanishes at every point)."""
    tolerance = 1e-9
    distinct: list[int] = []
    index = np.full(shapes.shape[1], -1, dtype=np.int64)
    sign = np.zeros(shapes.shape[1])
    for k in range(shapes.shape[1]):
        column = shapes[:, k]
        if np.max(np.abs(column)) < tolerance:
            continue
        for u, d in enumerate(distinct):
            for candidate in (1.0, -1.0):
                if np.max(np.abs(column - candidate * shapes[:, d])) < tolerance:
                    index[k], sign[k] = u, candidate
                    break
            if index[k] >= 0:
                break
        else:
            distinct.append(k)
            index[k], sign[k] = len(distinct) - 1, 1.0
    return distinct, index, sign
