"""Zhai's explicit two-step integration of a whole window, compiled (numba).

    X(n+1) = X(n) + V(n)·Δt + (½ + ψ)·A(n)·Δt² − ψ·A(n−1)·Δt²
    V(n+1) = V(n) + (1 + φ)·A(n)·Δt − φ·A(n−1)·Δt,      ψ = φ = ½ (0 on the first step)
(Zhai 1996, Int. J. Numer. Meth. Eng. 39), A(n+1) = M⁻¹·F(X(n+1), V(n+1), t(n+1)) from the
diagonal mass matrix: no linear solve. The reference frame moves along the track with the
speed profile v(t) (piecewise linear in t). The step loop records the raw channels of every
step in a block of ``history``; after each block of at most ``BLOCK_SAMPLES`` output samples
the anti-alias FIR (see ``sensor``) makes every ``decimation``-th step's output sample from
the last n_taps raw samples, in one pass over the block (the FIR's ring of 2·n_taps × 40
values read every ``decimation`` steps evicted the step's own data from the L1 cache).

Multirate, three groups of DOF with one step each (Zhai's method keeps a fixed step per
group, so no restart is needed; a group that changed its step would restart with ψ = φ = 0,
as on the first step):
- fast, Δt: what the bearings push (``Model.fast_dof``: axlebox x, y, z and the housing
  modes; the stiffest retained modes, 4.0 and 6.65 kHz, ω·Δt ≈ 0.41 at Δt = 9.8 µs), with
  the bearings' forces every step and the other forces on them (primary suspension,
  gravity) held from the vehicle's last step (``forces.bearing_accelerations``);
- vehicle, T_v = K_v·Δt (K_v = ``vehicle_ratio``): the other vehicle DOF (bodies,
  wheelsets, drives), every force evaluated at t_N;
- track, T_t = K_t·Δt (K_t = ``track_ratio``, a multiple of K_v; by default
  ``track_ratio_for`` Δt: 4 at the default Δt, 2 at 2 steps per sample): rails and slabs
  (linear, fastest mode 2.09 kHz, at ω·T = 0.51, where Zhai's method puts its frequency
  1.1 % high; the rails' modes are needed up to 2 kHz, design §3), its acceleration from
  the track forces and the wheel–rail forces at the macro time.
A slow group's acceleration A_N comes from its forces at its macro time t_N; between macro
times the DOF the faster groups read (the wheelsets, for the bearings; the rails, for the
contact at the vehicle's steps) follow Zhai's own interpolant
X(t_N + τ) = X_N + V_N·τ + (½ + ψ)·A_N·τ² − ψ·A_{N−1}·τ²,
V(t_N + τ) = V_N + (1 + φ)·A_N·τ − φ·A_{N−1}·τ, which is the macro step at τ = T. The
wheel–rail forces recorded between the vehicle's steps are those of its last step.
K_v = K_t = 1 is the single-rate scheme.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from simulator.forces import N_WHEELS, accelerations, bearing_accelerations
from simulator.step_kernel import step_kernel

# counters: step index, steps since last output, started flags: fast DOF, vehicle, track
STEP, PHASE, STARTED, VEHICLE_STARTED, TRACK_STARTED = range(5)
N_COUNTERS = 5
VEHICLE_RATIO = 2  # the vehicle's step (but the bearings' fast DOF) is this many steps Δt
TRACK_RATIO = 4  # the track's step is at most this many steps Δt…
TRACK_STEP_S = 4 / 102_400  # …and at most 39.1 µs (4 steps at the default Δt)


def track_ratio_for(dt_s: float, vehicle_ratio: int) -> int:
    """The track's step in steps Δt: the largest multiple K of vehicle_ratio with
    K ≤ ``TRACK_RATIO`` and K·Δt ≤ ``TRACK_STEP_S``, at least vehicle_ratio (so halving Δt
    below the default halves the track's step too)."""
    longest = min(TRACK_RATIO, TRACK_STEP_S / dt_s)
    return vehicle_ratio * max(1, math.floor(longest / vehicle_ratio + 1e-9))


BLOCK_SAMPLES = 128  # output samples per block of recorded raw steps (history buffer)


def history_rows(n_taps: int, decimation: int) -> int:
    """Rows of the raw-channel history: the FIR's n_taps − 1 past samples and one block."""
    return n_taps - 1 + BLOCK_SAMPLES * decimation


@step_kernel()
def reference_motion(profile_t, profile_v, profile_x, t):
    """(position m, speed m/s, acceleration m/s²) of the reference frame at time t."""
    n = profile_t.shape[0]
    i = n - 1
    while i > 0 and profile_t[i] > t:
        i -= 1
    tau = t - profile_t[i]
    if i == n - 1:
        return profile_x[i] + profile_v[i] * tau, profile_v[i], 0.0
    acc = (profile_v[i + 1] - profile_v[i]) / (profile_t[i + 1] - profile_t[i])
    return profile_x[i] + profile_v[i] * tau + 0.5 * acc * tau * tau, profile_v[i] + acc * tau, acc


@step_kernel()
def record_raw(m, a, acc_ref, wheel_forces, raw):
    """The 40 raw channels: vertical acceleration at the sensor (the box's z plus its housing
    modes, z̈ + Σ φ_s·q̈), axlebox y, x acceleration (x absolute), wheel normal, lateral
    force."""
    for k in range(N_WHEELS):
        row = m.dof[m.ab_body[k]]
        hd = m.housing_dof[k]
        acc = a[row[2]]
        for i in range(hd.shape[0]):
            acc += m.housing_modes[i, 3] * a[hd[i]]
        raw[k] = acc
        raw[N_WHEELS + k] = a[row[1]]
        raw[2 * N_WHEELS + k] = a[row[0]] + acc_ref
        raw[3 * N_WHEELS + k] = wheel_forces[k]
        raw[4 * N_WHEELS + k] = wheel_forces[N_WHEELS + k]


@numba.njit(cache=True, fastmath=True)
def decimate_block(taps, history, n_samples, decimation, out_channels, first):
    """out_channels[:, first + i] for the block's i < n_samples output samples: the FIR of
    the n_taps raw samples ending at the block's step (i + 1)·decimation, history rows
    (i + 1)·decimation − 1 … + n_taps − 1 (oldest first; rows 0 … n_taps − 2 hold the
    samples before the block). The taps are symmetric: rows k and n_taps − 1 − k of a
    window share a weight. Returns False if a sample is not finite."""
    n_taps = taps.shape[0]
    half = n_taps // 2
    n_channels = history.shape[1]
    sample = np.empty(n_channels)
    finite = True
    for i in range(n_samples):
        start = (i + 1) * decimation - 1
        for c in range(n_channels):
            sample[c] = taps[half] * history[start + half, c]
        for k in range(half):
            weight = taps[k]
            early = start + k
            late = start + n_taps - 1 - k
            for c in range(n_channels):
                sample[c] += weight * (history[early, c] + history[late, c])
        total = 0.0
        for c in range(n_channels):
            out_channels[c, first + i] = sample[c]
            total += sample[c]
        if not math.isfinite(total):
            finite = False
    return finite


@step_kernel(fastmath=True)
def _interpolate(idx, x, v, macro_x, macro_v, a, a_prev, tau, started):
    """x, v at idx: Zhai's step of length tau from the group's last macro time (a, a_prev:
    the group's accelerations there and at the one before)."""
    psi = 0.5 if started else 0.0
    c_a = (0.5 + psi) * tau * tau
    c_p = psi * tau * tau
    c_va = (1.0 + psi) * tau
    c_vp = psi * tau
    for i in idx:
        ai = a[i]
        api = a_prev[i]
        x[i] = macro_x[i] + macro_v[i] * tau + c_a * ai - c_p * api
        v[i] = macro_v[i] + c_va * ai - c_vp * api


@step_kernel(fastmath=True)
def _macro_step(idx, x, v, macro_x, macro_v, a, a_prev, step, started):
    """The group's Zhai step (length ``step``) to its next macro time at idx: x, v and the
    kept macro state; a becomes a_prev (the force evaluation then writes a)."""
    psi = 0.5 if started else 0.0
    c_a = (0.5 + psi) * step * step
    c_p = psi * step * step
    c_va = (1.0 + psi) * step
    c_vp = psi * step
    for i in idx:
        ai = a[i]
        api = a_prev[i]
        xi = macro_x[i] + macro_v[i] * step + c_a * ai - c_p * api
        vi = macro_v[i] + c_va * ai - c_vp * api
        x[i] = xi
        v[i] = vi
        macro_x[i] = xi
        macro_v[i] = vi
        a_prev[i] = ai


@numba.njit(cache=True, fastmath=True)
def integrate_window(
    m,
    sc,
    x,
    v,
    a,
    a_prev,
    counters,
    dt,
    n_out,
    decimation,
    profile_t,
    profile_v,
    profile_x,
    irr,
    irr_x0,
    irr_dx,
    taps,
    history,
    wheel_forces,
    out_channels,
    out_speed,
    spin_sum,
    vehicle_ratio,
    track_ratio,
    macro_x,
    macro_v,
):
    """Advance n_out·decimation steps; fill out_channels (40, n_out) and out_speed (n_out).

    history (``history_rows``, 40): rows 0 … n_taps − 2 the raw channels of the last steps
    before the window (oldest first), the rest a block's steps. x, v: the state now; a,
    a_prev: each group's accelerations at its last step (or macro time) and at the one
    before (a slow group's entries are written only at its macro times); macro_x, macro_v
    (n,): the slow groups' state at their last macro time (module docstring); a group at
    its macro time now takes x, v."""
    n = x.shape[0]
    t0 = m.rail_start
    n_past = taps.shape[0] - 1
    dt2 = dt * dt
    produced = np.int64(0)  # typed: a literal 0 would compile decimate_block once more
    ws_spin = m.dof[m.ws_body, 4]
    fast = m.fast_dof
    # the track's DOF t0 … n − 1 as views, indexed from 0: the compiler then drops numba's
    # wraparound of negative indices (t0's sign is unknown to it); 2 % faster per step
    n_track = n - t0
    x_t = x[t0:]
    v_t = v[t0:]
    macro_x_t = macro_x[t0:]
    macro_v_t = macro_v[t0:]
    a_t = a[t0:]
    a_prev_t = a_prev[t0:]
    # at a group's macro time x, v are its state (as they may have been set from outside)
    if counters[STEP] % vehicle_ratio == 0:
        for i in m.slow_dof:
            macro_x[i] = x[i]
            macro_v[i] = v[i]
    if counters[STEP] % track_ratio == 0:
        for i in range(t0, n):
            macro_x[i] = x[i]
            macro_v[i] = v[i]
    while produced < n_out:
        n_block = min(BLOCK_SAMPLES, n_out - produced)
        for s in range(n_block * decimation):
            psi = 0.5 if counters[STARTED] else 0.0
            c_a = (0.5 + psi) * dt2
            c_p = psi * dt2
            c_va = (1.0 + psi) * dt
            c_vp = psi * dt
            for i in fast:
                ai = a[i]
                api = a_prev[i]
                x[i] += v[i] * dt + c_a * ai - c_p * api
                v[i] += c_va * ai - c_vp * api
                a_prev[i] = ai
            counters[STARTED] = 1
            step = counters[STEP] + 1
            counters[STEP] = step
            into = step % vehicle_ratio
            vehicle_step = into == 0
            t = step * dt
            x_ref, speed, acc_ref = reference_motion(profile_t, profile_v, profile_x, t)
            if vehicle_step:
                # the vehicle's step to its macro time; the track's step, or its interpolant
                _macro_step(
                    m.slow_dof,
                    x,
                    v,
                    macro_x,
                    macro_v,
                    a,
                    a_prev,
                    vehicle_ratio * dt,
                    counters[VEHICLE_STARTED],
                )
                into_t = step % track_ratio
                track_step = into_t == 0
                tau_t = (track_ratio if track_step else into_t) * dt
                psi_t = 0.5 if counters[TRACK_STARTED] else 0.0
                t_a = (0.5 + psi_t) * tau_t * tau_t
                t_p = psi_t * tau_t * tau_t
                t_va = (1.0 + psi_t) * tau_t
                t_vp = psi_t * tau_t
                if track_step:
                    for k in range(n_track):
                        ak = a_t[k]
                        apk = a_prev_t[k]
                        xk = macro_x_t[k] + macro_v_t[k] * tau_t + t_a * ak - t_p * apk
                        vk = macro_v_t[k] + t_va * ak - t_vp * apk
                        x_t[k] = xk
                        v_t[k] = vk
                        macro_x_t[k] = xk
                        macro_v_t[k] = vk
                        a_prev_t[k] = ak
                else:
                    for k in range(n_track):
                        ak = a_t[k]
                        apk = a_prev_t[k]
                        x_t[k] = macro_x_t[k] + macro_v_t[k] * tau_t + t_a * ak - t_p * apk
                        v_t[k] = macro_v_t[k] + t_va * ak - t_vp * apk
                accelerations(
                    m,
                    x,
                    v,
                    x_ref,
                    speed,
                    acc_ref,
                    irr,
                    irr_x0,
                    irr_dx,
                    sc,
                    wheel_forces,
                    a,
                    track_step,
                )
                counters[VEHICLE_STARTED] = 1
                if track_step:
                    counters[TRACK_STARTED] = 1
            else:
                # the wheelsets the bearings read at the vehicle's interpolant
                _interpolate(
                    m.bearing_slow_dof,
                    x,
                    v,
                    macro_x,
                    macro_v,
                    a,
                    a_prev,
                    into * dt,
                    counters[VEHICLE_STARTED],
                )
                bearing_accelerations(m, x, v, sc, a)
            record_raw(m, a, acc_ref, wheel_forces, history[n_past + s])
            for w in range(4):
                spin_sum[w] += v[ws_spin[w]]
            counters[PHASE] += 1
            if counters[PHASE] == decimation:
                counters[PHASE] = 0
                out_speed[produced + s // decimation] = speed
        finite = decimate_block(taps, history, n_block, decimation, out_channels, produced)
        # the block's last n_taps − 1 steps are the next block's past
        n_rows = n_block * decimation
        for r in range(n_past):
            for c in range(history.shape[1]):
                history[r, c] = history[n_rows + r, c]
        produced += n_block
        if not finite:
            return False
    return True
