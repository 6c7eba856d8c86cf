"""Compiled force law of the axlebox double-row tapered roller bearing (design §5).

Rollers and inner ring move with the journal, the outer ring with the axlebox. For row
m ∈ {0, 1} and roller j the azimuth is ψ_mj = θc_m + 2πj/Z, with the cage angle
θc_m = ψ0_m + ρ·(θw − S_m(θw)), ρ = (1 − γ)/2, θw the shaft angle and S_m the seeded
slip lag (``cage_angle_rad``). With u = journal − axlebox displacement and
e(ψ) = (sin ψ, 0, cos ψ) the roller's radial direction (ψ from +z, about +y), the
deflection is (vector form of the paper's equation)

    δ_mj = (u·e(ψ_mj) − g/2)·cos αe + s_m·u_y·sin αe − H_mj,   s_0 = +1, s_1 = −1,

H_mj the defect depth under that roller. The roller–outer-race load is the Hertz line
contact Q_mj = K·δ^(10/9), K = 35948·L^(8/9) in N and mm, plus the part of the roller's
centrifugal force Fc = m·(dm/2)·ωc² carried by the cup, Fc·sin αf/sin(αe + αf). The
force on the axlebox is Σ Q·(cos αe·e(ψ), s_m·sin αe) + bearing damping c·u̇; the
centrifugal part sums to zero over the equally spaced rollers of each row and the two
rows, so it is left out of the resultant.

``params`` layout (float64[:], built by ``pack_params``): the scalar slots named below,
then cos(2πj/Z) and sin(2πj/Z) for j = 0…Z−1, then per row the slip table: N slip
fractions s_k (one per shaft revolution, periodic in N), N + 1 cumulative lags
C_k = 2π·Σ_{i<k} s_i.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from llvmlite import ir  # type: ignore[import-untyped]
from numba import types
from numba.extending import intrinsic

from simulator.bearing import defects as dcol
from simulator.bearing.geometry import TaperedRollerBearing, cage_ratio
from simulator.step_kernel import step_kernel

N_ROWS = 2
TWO_PI = 2.0 * math.pi
HERTZ_EXPONENT = 10.0 / 9.0
ONE_HIGH_BITS = 0x3FF00000  # the upper 32 of the IEEE 754 bits of 1.0
GUESS_OFFSET = -51000  # centres the first guess of x^(−1/9) (error −2.7 % … +3.3 %)
MIN_DEFLECTION_M = 1e-30  # the power's argument for unloaded rollers (their Q is set to 0)

(
    N_ROLLERS,
    K_HERTZ,
    COS_ALPHA,
    SIN_ALPHA,
    HALF_CLEARANCE,
    CAGE_RATIO,
    DAMPING_RADIAL,
    DAMPING_AXIAL,
    OUTER_RACE_RADIUS,
    INNER_RACE_RADIUS,
    ROLLER_DIAMETER,
    CENTRIFUGAL_TO_CUP,
    CAGE_PHASE_ROW0,
    CAGE_PHASE_ROW1,
    SLIP_TABLE_LENGTH,
) = range(15)
N_SCALARS = 15


def hertz_constant_si(roller_length_m: float) -> float:
    """K in Q = K·δ^(10/9) with Q in N and δ in m, from 35948·L^(8/9)·δ^(10/9) in mm."""
    return 35948.0 * (roller_length_m * 1e3) ** (8.0 / 9.0) * 1e3**HERTZ_EXPONENT


def pack_params(bearing: TaperedRollerBearing) -> np.ndarray:
    """Packed float64 parameter vector of ``bearing`` for ``bearing_force``."""
    z = bearing.rollers_per_row
    n_slip = bearing.slip_table_revolutions
    alpha_e = bearing.contact_angle_outer_rad
    alpha_f = bearing.contact_angle_flange_rad
    scalars = np.zeros(N_SCALARS)
    scalars[N_ROLLERS] = z
    scalars[K_HERTZ] = hertz_constant_si(bearing.roller_length_m)
    scalars[COS_ALPHA] = math.cos(alpha_e)
    scalars[SIN_ALPHA] = math.sin(alpha_e)
    scalars[HALF_CLEARANCE] = 0.5 * bearing.clearance_m
    scalars[CAGE_RATIO] = cage_ratio(bearing)
    scalars[DAMPING_RADIAL] = bearing.damping_radial_n_s_m
    scalars[DAMPING_AXIAL] = bearing.damping_axial_n_s_m
    scalars[OUTER_RACE_RADIUS] = bearing.outer_race_radius_m
    scalars[INNER_RACE_RADIUS] = bearing.inner_race_radius_m
    scalars[ROLLER_DIAMETER] = bearing.roller_diameter_m
    scalars[CENTRIFUGAL_TO_CUP] = (
        bearing.roller_mass_kg
        * 0.5
        * bearing.pitch_diameter_m
        * math.sin(alpha_f)
        / math.sin(alpha_e + alpha_f)
    )
    scalars[CAGE_PHASE_ROW0] = 0.0
    scalars[CAGE_PHASE_ROW1] = math.pi / z  # the second row's rollers sit half a pitch on
    scalars[SLIP_TABLE_LENGTH] = n_slip
    pitch_angles = TWO_PI * np.arange(z) / z
    rng = np.random.default_rng(bearing.slip_seed)
    slip_tables = []
    for _ in range(N_ROWS):
        slip = rng.uniform(bearing.slip_min, bearing.slip_max, n_slip)
        lag = TWO_PI * np.concatenate(([0.0], np.cumsum(slip)))
        slip_tables += [slip, lag]
    return np.concatenate([scalars, np.cos(pitch_angles), np.sin(pitch_angles), *slip_tables])


def _root9_guess_typing(typingctx, x):
    """x^(−1/9) within 3.3 % for finite x > 0, from the exponent bits: with h the upper 32
    bits of x's IEEE 754 pattern (h/2^20 ≈ log2 x + 1023), h_r = h_1 + (h_1 − h)/9 + offset;
    32-bit integer operations only, so a loop over rollers vectorises (no int64 ↔ float64
    conversion)."""
    signature = types.float64(types.float64)

    def codegen(context, builder, sig, args):
        i64 = ir.IntType(64)
        i32 = ir.IntType(32)
        high = builder.trunc(builder.lshr(builder.bitcast(args[0], i64), ir.Constant(i64, 32)), i32)
        below_one = builder.sub(ir.Constant(i32, ONE_HIGH_BITS), high)
        root = builder.add(
            builder.sdiv(below_one, ir.Constant(i32, 9)),
            ir.Constant(i32, ONE_HIGH_BITS + GUESS_OFFSET),
        )
        bits = builder.shl(builder.zext(root, i64), ir.Constant(i64, 32))
        return builder.bitcast(bits, ir.DoubleType())

    return signature, codegen


_root9_guess: Any = intrinsic(_root9_guess_typing)

# (1 + e)^(−1/9) = 1 + Σ c_n·e^n, c_n = binomial(−1/9, n)
ROOT9_C1 = -1.0 / 9.0
ROOT9_C2 = 5.0 / 81.0
ROOT9_C3 = -95.0 / 2187.0
ROOT9_C4 = 665.0 / 19683.0
ROOT9_C5 = -4921.0 / 177147.0


@step_kernel(fastmath=True, inline="always")
def power_10_9(x):
    """x^(10/9) for finite x > 0, without a library call, so a loop over rollers vectorises.

    r = x^(−1/9) from ``_root9_guess`` (relative error ε ≤ 3.3 %), then two corrections
    r ← r·(1 + e)^(−1/9) with e = x·r⁹ − 1 (exact for the true r), the binomial series cut
    at e⁵ and then at e³ (errors 3e-5, then the rounding error: ≤ 3.4e-15 relative over
    1e-30 … 1e30); x^(10/9) = x²·r⁸.
    """
    r = _root9_guess(x)
    r2 = r * r
    r4 = r2 * r2
    e = x * (r4 * r4 * r) - 1.0
    r = r * (1.0 + e * (ROOT9_C1 + e * (ROOT9_C2 + e * (ROOT9_C3 + e * (ROOT9_C4 + e * ROOT9_C5)))))
    r2 = r * r
    r4 = r2 * r2
    e = x * (r4 * r4 * r) - 1.0
    r = r * (1.0 + e * (ROOT9_C1 + e * (ROOT9_C2 + e * ROOT9_C3)))
    r2 = r * r
    r4 = r2 * r2
    return x * x * (r4 * r4)


@step_kernel()
def cage_angle_rad(params: np.ndarray, row: int, shaft_angle_rad: float) -> float:
    """θc = ψ0 + ρ·(θw − S(θw)), S the piecewise-linear slip lag of that row's table."""
    z = int(params[N_ROLLERS])
    n_slip = int(params[SLIP_TABLE_LENGTH])
    base = N_SCALARS + 2 * z + row * (2 * n_slip + 1)
    revolutions = math.floor(shaft_angle_rad / TWO_PI)
    periods = math.floor(revolutions / n_slip)
    k = int(revolutions - periods * n_slip)
    lag = (
        periods * params[base + 2 * n_slip]
        + params[base + n_slip + k]
        + params[base + k] * (shaft_angle_rad - TWO_PI * revolutions)
    )
    return params[CAGE_PHASE_ROW0 + row] + params[CAGE_RATIO] * (shaft_angle_rad - lag)


@step_kernel()
def _subtract_defect_depths(
    params: np.ndarray,
    defects: np.ndarray,
    row: int,
    cage_rad: float,
    shaft_angle_rad: float,
    deflections: np.ndarray,
) -> None:
    """Subtract from deflections[row, j] the depth H each defect of ``row`` opens under
    roller j.

    A roller whose contact is a distance a inside the nearer defect edge drops by
    d/2 − √(d²/4 − a²) (it rests on the edge), capped at the depth h: a smooth, quadratic
    entry and exit reaching H = min(h, d/2 − √(d²/4 − b²/4)) mid-defect.
    """
    z = int(params[N_ROLLERS])
    pitch = TWO_PI / z
    half_d = 0.5 * params[ROLLER_DIAMETER]
    for i in range(defects.shape[0]):
        if int(defects[i, dcol.ROW]) != row:
            continue
        if int(defects[i, dcol.RACE]) == 0:
            defect_rad = defects[i, dcol.ANGLE_RAD]
            race_radius = params[OUTER_RACE_RADIUS]
        else:
            defect_rad = defects[i, dcol.ANGLE_RAD] + shaft_angle_rad
            race_radius = params[INNER_RACE_RADIUS]
        offset = (defect_rad - cage_rad) / pitch
        nearest = math.floor(offset + 0.5)
        arc_m = abs(offset - nearest) * pitch * race_radius
        inside_m = 0.5 * defects[i, dcol.WIDTH_M] - arc_m
        if inside_m > 0.0:
            drop_m = half_d - math.sqrt(half_d * half_d - inside_m * inside_m)
            deflections[row, int(nearest) % z] -= min(defects[i, dcol.DEPTH_M], drop_m)


@step_kernel(fastmath=True, inline="always")
def _row_deflections(
    params: np.ndarray,
    defects: np.ndarray,
    row: int,
    ux: float,
    uy: float,
    uz: float,
    shaft_angle_rad: float,
    deflections: np.ndarray,
) -> tuple[float, float]:
    """δ_j of row ``row``'s Z rollers into deflections[row] (m); returns cos, sin of its cage
    angle. (Rows indexed in place: no array views, whose reference counts cost more than
    the arithmetic here.)"""
    z = int(params[N_ROLLERS])
    cos_a = params[COS_ALPHA]
    sin_a = params[SIN_ALPHA]
    side = 1.0 - 2.0 * row
    cage_rad = cage_angle_rad(params, row, shaft_angle_rad)
    c0 = math.cos(cage_rad)
    s0 = math.sin(cage_rad)
    # u·e(θc + φj) = a·cos φj + b·sin φj
    a = (ux * s0 + uz * c0) * cos_a
    b = (ux * c0 - uz * s0) * cos_a
    base = -params[HALF_CLEARANCE] * cos_a + side * uy * sin_a
    for j in range(z):
        deflections[row, j] = a * params[N_SCALARS + j] + b * params[N_SCALARS + z + j] + base
    _subtract_defect_depths(params, defects, row, cage_rad, shaft_angle_rad, deflections)
    return c0, s0


@step_kernel(fastmath=True, inline="always")
def bearing_force(
    params: np.ndarray,
    defects: np.ndarray,
    rel_disp: np.ndarray,
    rel_vel: np.ndarray,
    shaft_angle_rad: float,
    shaft_rate_rad_s: float,
    out_force: np.ndarray,
    out_roller_loads: np.ndarray,
) -> None:
    """Force on the axlebox by the journal (N, written to out_force) and roller loads Q.

    rel_disp, rel_vel: journal minus axlebox (x, y, z), m and m/s. out_roller_loads
    [2, Z]: roller–outer-race loads, N. See the module docstring for the equations.
    """
    z = int(params[N_ROLLERS])
    k_hertz = params[K_HERTZ]
    cos_a = params[COS_ALPHA]
    sin_a = params[SIN_ALPHA]
    omega_cage = params[CAGE_RATIO] * shaft_rate_rad_s
    q_centrifugal = params[CENTRIFUGAL_TO_CUP] * omega_cage * omega_cage
    ux = rel_disp[0]
    uy = rel_disp[1]
    uz = rel_disp[2]
    # pass 1: the deflections δ of both rows' rollers into out_roller_loads
    c_0, s_0 = _row_deflections(params, defects, 0, ux, uy, uz, shaft_angle_rad, out_roller_loads)
    c_1, s_1 = _row_deflections(params, defects, 1, ux, uy, uz, shaft_angle_rad, out_roller_loads)
    fx = 0.0
    fy = 0.0
    fz = 0.0
    for row in range(N_ROWS):
        # pass 2: Q = K·δ^(10/9) (0 where δ ≤ 0), branch-free over the row's rollers
        for j in range(z):
            delta = out_roller_loads[row, j]
            q = k_hertz * power_10_9(max(delta, MIN_DEFLECTION_M))
            out_roller_loads[row, j] = q if delta > 0.0 else 0.0
        # pass 3: the resultants, and the centrifugal part of the cup loads
        side = 1.0 - 2.0 * row
        sum_cos = 0.0
        sum_sin = 0.0
        sum_q = 0.0
        for j in range(z):
            q = out_roller_loads[row, j]
            sum_cos += q * params[N_SCALARS + j]
            sum_sin += q * params[N_SCALARS + z + j]
            sum_q += q
            out_roller_loads[row, j] = q + q_centrifugal
        c0 = c_0 if row == 0 else c_1
        s0 = s_0 if row == 0 else s_1
        fx += cos_a * (s0 * sum_cos + c0 * sum_sin)
        fy += side * sin_a * sum_q
        fz += cos_a * (c0 * sum_cos - s0 * sum_sin)
    out_force[0] = fx + params[DAMPING_RADIAL] * rel_vel[0]
    out_force[1] = fy + params[DAMPING_AXIAL] * rel_vel[1]
    out_force[2] = fz + params[DAMPING_RADIAL] * rel_vel[2]


@step_kernel()
def inner_and_flange_loads(
    outer_load_n: float,
    centrifugal_n: float,
    alpha_outer_rad: float,
    alpha_inner_rad: float,
    alpha_flange_rad: float,
) -> tuple[float, float]:
    """Inner-race and flange loads (Qi, Qf), N, from one roller's quasi-static equilibrium.

    In the roller's (radial r, axial a towards the large end) plane the cup pushes with
    Qe·(−cos αe, sin αe), the cone with Qi·(cos αi, −sin αi), the cone's large rib with
    Qf·(−cos αf, −sin αf), and the centrifugal force Fc·(1, 0) acts outwards; their sum
    vanishing gives Qi = (Qe·sin(αe + αf) − Fc·sin αf)/sin(αi + αf) and
    Qf = (Qe·sin(αe − αi) + Fc·sin αi)/sin(αi + αf) (Harris' tapered-roller equilibrium).
    """
    denominator = math.sin(alpha_inner_rad + alpha_flange_rad)
    inner = (
        outer_load_n * math.sin(alpha_outer_rad + alpha_flange_rad)
        - centrifugal_n * math.sin(alpha_flange_rad)
    ) / denominator
    flange = (
        outer_load_n * math.sin(alpha_outer_rad - alpha_inner_rad)
        + centrifugal_n * math.sin(alpha_inner_rad)
    ) / denominator
    return inner, flange
