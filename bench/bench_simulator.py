"""Simulator speed: the old and the new kernel side by side, where a step's time goes, start-up.

    .venv/bin/python bench/bench_simulator.py [--seconds 2] [--runs 3] [--baseline COMMIT]

Everything is measured in this run, on one core per process (the numba kernels are
single-threaded; BLAS pinned to one thread), in CPU time of the process (on a shared
machine the wall clock also measures the other jobs):

- the real-time factor (simulated s per CPU s) of the whole car (8 bearings, 4 drives,
  flexible slab track) for the kernel of ``--baseline`` (its ``simulator/`` exported from
  git into a temporary directory, bench-only) and for this tree's, taking turns, ``--runs``
  times each, each in a fresh process with its own warm numba cache;
- where a step's time goes, per part, for both: each part of the force evaluation called
  on 8 states recorded along a real run (so the bearings' load zones, the contact
  positions and the drives are those of a run), per step Δt (a part evaluated every K
  steps counts 1/K of a call), the integrator update and anti-alias FIR as the step's rest;
- the same in short turns: one warm process per kernel, each advancing ``CHUNK_S`` of
  simulated time in turn, ``--chunks`` times (a shared machine's load changes within a
  run's 10 s; these pairs see nearly the same load): median µs per step, old / new per pair;
- cars per core: a car simulated continuously takes 1/factor of a core; with the demo
  fleet's sensor (a window of ``window_s`` every ``period_s``) it takes that times the
  duty cycle;
- cold start (empty kernel cache: compilation) and warm start, to the first window.

``--bounds`` measures instead how far multirate and a larger step can go with this tree's
kernels (one process, the settings in turns, ``--chunks`` × ``CHUNK_S`` each, CPU µs per
default step Δt of simulated time): the default; the vehicle and the track every 8th step
(not a valid setting: the pinion's 1.43 kHz and the rails' 2.09 kHz modes leave their
margins at ω·T 0.72 and 1.03; it bounds what the bearings' group costs at Δt when the rest
is nearly amortised away; every 16th step the rails' mode passes Zhai's limit 2.0 and the
run diverges); and the whole car at 2 steps per sample (Δt doubled, which the bearings'
accuracy checks reject, ``docs/performance.md``).
"""

from __future__ import annotations

import argparse
import inspect
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ONE_THREAD = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
os.environ.update(ONE_THREAD)

REPO = Path(__file__).resolve().parent.parent
BASELINE_COMMIT = "4e8854d"  # main before session 6 (the kernel of 0.69–0.71× real time)
SCENARIO = "healthy-300kmh-fra6"
PROFILE_STATES = 8
CHUNK_S = 0.1  # simulated seconds per turn in the interleaved comparison
PROFILE_CALLS = 8000

START_SNIPPET = """
import time
t0 = time.perf_counter()
from simulator import Simulation, load_scenario
sim = Simulation(load_scenario({scenario!r}))
sim.advance(0.001)
print(time.perf_counter() - t0)
"""


def measure(scenario: str, seconds: float) -> dict[str, object]:
    """In this process: the real-time factor and the per-part profile of the tree on
    sys.path (``--measure`` mode)."""
    import numba
    import numpy as np

    from simulator import Simulation, load_scenario
    from simulator import forces as F
    from simulator.track.profile import FINE_STEP_M
    from simulator.vehicle.suspension import add_suspension_forces

    sim = Simulation(load_scenario(scenario))
    sim.advance(0.05)
    wall0, cpu0 = time.perf_counter(), time.process_time()
    done = 0.0
    while done < seconds - 1e-9:
        step = min(0.5, seconds - done)
        sim.advance(step)
        done += step
    wall = time.perf_counter() - wall0
    cpu = time.process_time() - cpu0
    step_us = cpu / (seconds / sim.dt_s) * 1e6

    # 8 states along the run, 9 samples apart
    m, sc = sim.assembled.model, sim._scratch
    xs, vs, refs = [], [], []
    for _ in range(PROFILE_STATES):
        sim.advance(9 / sim.fs_hz)
        xs.append(sim.x.copy())
        vs.append(sim.v.copy())
        refs.append(sim._reference(sim.time_s))
    X = np.array(xs)
    V = np.array(vs)
    R = np.array(refs)
    irr, x0, dx = sim._irr, sim._irr_x0, FINE_STEP_M
    wheel = np.zeros(16)
    out = np.zeros(X.shape[1])

    multirate = "with_track" in inspect.signature(F.accelerations.py_func).parameters
    # since session 6 the contact's loads on the rails are left out between the track's steps
    contact_skips_rails = "with_track" in inspect.signature(F._contact_forces.py_func).parameters

    @numba.njit
    def whole_single_rate(m, X, V, R, irr, x0, dx, sc, wheel, out, n):
        k = X.shape[0]
        for i in range(n):
            j = i % k
            F.accelerations(m, X[j], V[j], R[j, 0], R[j, 1], R[j, 2], irr, x0, dx, sc, wheel, out)

    @numba.njit
    def whole_multirate(m, X, V, R, irr, x0, dx, sc, wheel, out, n, ratio):
        # the multirate step: the track's forces once every ``ratio`` steps
        k = X.shape[0]
        for i in range(n):
            j = i % k
            F.accelerations(
                m,
                X[j],
                V[j],
                R[j, 0],
                R[j, 1],
                R[j, 2],
                irr,
                x0,
                dx,
                sc,
                wheel,
                out,
                i % ratio == 0,
            )

    # since session 7 the bearings' DOF take every step, the rest of the vehicle every
    # ``vehicle_ratio`` steps (forces.bearing_accelerations between)
    vehicle_ratio = getattr(sim, "vehicle_ratio", 1)
    if vehicle_ratio > 1:

        @numba.njit
        def whole_subcycled(m, X, V, R, irr, x0, dx, sc, wheel, out, n, ratio, v_ratio):
            k = X.shape[0]
            for i in range(n):
                j = i % k
                if i % v_ratio == 0:
                    F.accelerations(
                        m,
                        X[j],
                        V[j],
                        R[j, 0],
                        R[j, 1],
                        R[j, 2],
                        irr,
                        x0,
                        dx,
                        sc,
                        wheel,
                        out,
                        i % ratio == 0,
                    )
                else:
                    F.bearing_accelerations(m, X[j], V[j], sc, out)

    def whole(*args):  # type: ignore[no-untyped-def]
        if vehicle_ratio > 1:
            return whole_subcycled(*args, sim.track_ratio, vehicle_ratio)
        if multirate:
            return whole_multirate(*args, sim.track_ratio)
        return whole_single_rate(*args)

    @numba.njit
    def track(m, X, V, R, irr, x0, dx, sc, wheel, out, n):
        k = X.shape[0]
        for i in range(n):
            F._track_forces(m, X[i % k], V[i % k], out, sc)

    @numba.njit
    def contact_single_rate(m, X, V, R, irr, x0, dx, sc, wheel, out, n):
        k = X.shape[0]
        for i in range(n):
            j = i % k
            F._contact_forces(m, X[j], V[j], out, sc, R[j, 0], R[j, 1], irr, x0, dx, wheel)

    @numba.njit
    def contact_multirate(m, X, V, R, irr, x0, dx, sc, wheel, out, n, ratio):
        k = X.shape[0]
        for i in range(n):
            j = i % k
            F._contact_forces(
                m, X[j], V[j], out, sc, R[j, 0], R[j, 1], irr, x0, dx, wheel, i % ratio == 0
            )

    def contact(*args):  # type: ignore[no-untyped-def]
        if contact_skips_rails:  # called at the vehicle's steps, the rails' loads at the track's
            return contact_multirate(*args, sim.track_ratio // vehicle_ratio)
        return contact_single_rate(*args)

    @numba.njit
    def bearings(m, X, V, R, irr, x0, dx, sc, wheel, out, n):
        k = X.shape[0]
        for i in range(n):
            F._axlebox_forces(m, X[i % k], V[i % k], out, sc)

    @numba.njit
    def transmissions(m, X, V, R, irr, x0, dx, sc, wheel, out, n):
        k = X.shape[0]
        for i in range(n):
            j = i % k
            F._transmission_forces(m, X[j], V[j], out, sc, R[j, 0], R[j, 1], R[j, 2])

    @numba.njit
    def suspensions(m, X, V, R, irr, x0, dx, sc, wheel, out, n):
        k = X.shape[0]
        for i in range(n):
            j = i % k
            add_suspension_forces(
                m.dof,
                m.el_bodies,
                m.el_points,
                m.el_k,
                m.el_c,
                m.el_pre,
                m.el_kr,
                X[j],
                V[j],
                out,
                sc.points,
            )

    parts = {
        "track modes, pads, slabs, mortar": track,
        "wheel-rail contact, 8 wheels": contact,
        "tapered roller bearings, 8 x 42 rollers": bearings,
        "gears: 4 motors, couplings, meshes": transmissions,
        "vehicle: 42 suspension elements": suspensions,
        "whole force evaluation": whole,
    }
    profile = {}
    for name, fn in parts.items():
        args = (m, X, V, R, irr, x0, dx, sc, wheel, out)
        fn(*args, 10)
        best = float("inf")
        for _ in range(3):
            t0 = time.process_time()
            fn(*args, PROFILE_CALLS)
            best = min(best, (time.process_time() - t0) / PROFILE_CALLS * 1e6)
        profile[name] = best
    if multirate:  # the track's forces are evaluated once every track_ratio steps
        profile["track modes, pads, slabs, mortar"] /= sim.track_ratio
    for part in (  # the vehicle's forces once every vehicle_ratio steps
        "wheel-rail contact, 8 wheels",
        "gears: 4 motors, couplings, meshes",
        "vehicle: 42 suspension elements",
    ):
        profile[part] /= vehicle_ratio
    whole_us = profile.pop("whole force evaluation")
    profile["rest of the force evaluation (gravity, M^-1)"] = whole_us - sum(profile.values())
    profile["integrator update, recording, anti-alias FIR"] = step_us - whole_us
    return {
        "rtf_cpu": seconds / cpu,
        "rtf_wall": seconds / wall,
        "step_us": step_us,
        "dt_us": sim.dt_s * 1e6,
        "n_dof": int(sim.assembled.n_state),
        "profile": profile,
    }


def serve_chunks(scenario: str) -> None:
    """``--serve`` mode: after settling, advance ``CHUNK_S`` per line read from stdin and print
    its CPU µs per step (the interleaved comparison's child)."""
    from simulator import Simulation, load_scenario

    sim = Simulation(load_scenario(scenario))
    sim.advance(0.05)
    print("ready", flush=True)
    for _ in sys.stdin:
        cpu0 = time.process_time()
        sim.advance(CHUNK_S)
        print((time.process_time() - cpu0) / (CHUNK_S / sim.dt_s) * 1e6, flush=True)


BOUND_SETTINGS = {
    "default (vehicle every 2nd, track every 4th step)": ({}, 4),
    "vehicle and track every 8th step": ({"vehicle_ratio": 8, "track_ratio": 8}, 4),
    "2 steps per sample (dt doubled), default ratios": ({}, 2),
}


def bounds(scenario: str, chunks: int) -> None:
    """``--bounds`` mode: CPU µs per default step Δt for each of ``BOUND_SETTINGS``, in turns
    in this process (module docstring)."""
    import dataclasses

    import numpy as np

    from simulator import Simulation, load_scenario

    base = load_scenario(scenario)
    sims = {}
    for name, (ratios, steps_per_sample) in BOUND_SETTINGS.items():
        sensor = dataclasses.replace(base.sensor, steps_per_sample=steps_per_sample)
        sim = Simulation(dataclasses.replace(base, sensor=sensor), **ratios)
        sim.advance(0.05)
        sims[name] = sim
    default_dt_s = next(iter(sims.values())).dt_s
    per_step: dict[str, list[float]] = {name: [] for name in sims}
    finite = dict.fromkeys(sims, True)
    energy = dict.fromkeys(sims, 0.0)
    samples = dict.fromkeys(sims, 0)
    for _ in range(chunks):
        for name, sim in sims.items():
            cpu0 = time.process_time()
            window = sim.advance(CHUNK_S)
            per_step[name].append((time.process_time() - cpu0) / (CHUNK_S / default_dt_s) * 1e6)
            acc = window.accel_vertical
            finite[name] &= bool(np.isfinite(acc).all())
            energy[name] += float(np.sum(acc**2))
            samples[name] += acc.size
    print(
        f"{scenario}: how far multirate and a larger step go, {chunks} x {CHUNK_S:g} s in turns, "
        f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores"
    )
    print(f"  {'setting':52s} {'µs per dt':>9s} {'real time':>9s} {'axlebox RMS':>12s}")
    for name, values in per_step.items():
        us = statistics.median(values)
        rms = (energy[name] / samples[name]) ** 0.5 if finite[name] else float("nan")
        print(f"  {name:52s} {us:9.2f} {default_dt_s * 1e6 / us:8.2f}x {rms:8.2f} m/s²")
    print(
        f"  2x real time needs {default_dt_s * 1e6 / 2:.2f} µs per dt = {default_dt_s * 1e6:.2f} µs"
    )


def interleaved(trees: dict[str, Path], caches: dict[str, Path], chunks: int) -> dict:
    """µs per step of each tree's kernel, ``chunks`` turns of ``CHUNK_S`` in alternation, one
    warm process per tree."""
    procs = {}
    for name, tree in trees.items():
        env = {**os.environ, **ONE_THREAD, "NUMBA_CACHE_DIR": str(caches[name])}
        env["PYTHONPATH"] = str(tree)
        procs[name] = subprocess.Popen(
            [sys.executable, __file__, "--serve", "--tree", str(tree)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            cwd=tree,
            env=env,
        )
    for proc in procs.values():
        assert proc.stdout is not None and proc.stdout.readline().strip() == "ready"
    steps: dict[str, list[float]] = {name: [] for name in trees}
    for _ in range(chunks):
        for name, proc in procs.items():
            assert proc.stdin is not None and proc.stdout is not None
            proc.stdin.write("next\n")
            proc.stdin.flush()
            steps[name].append(float(proc.stdout.readline()))
    for proc in procs.values():
        assert proc.stdin is not None
        proc.stdin.close()
        proc.wait()
    return steps


def export_baseline(commit: str, into: Path) -> Path:
    """The ``simulator/`` package of ``commit``, exported into ``into`` (bench-only copy)."""
    into.mkdir(parents=True, exist_ok=True)
    archive = subprocess.run(
        ["git", "-C", str(REPO), "archive", commit, "simulator"], capture_output=True, check=True
    )
    subprocess.run(["tar", "-x", "-C", str(into)], input=archive.stdout, check=True)
    return into


def run_measure(tree: Path, cache: Path, seconds: float) -> dict:
    """``--measure`` of ``tree`` in a fresh process with its own kernel cache."""
    env = {
        **os.environ,
        **ONE_THREAD,
        "NUMBA_CACHE_DIR": str(cache),
        "PYTHONPATH": str(tree),
    }
    out = subprocess.run(
        [sys.executable, __file__, "--measure", "--tree", str(tree), "--seconds", str(seconds)],
        env=env,
        cwd=tree,
        capture_output=True,
        text=True,
    )
    if out.returncode != 0:
        raise RuntimeError(f"measuring {tree} failed:\n{out.stderr}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def start_time_s(cache: Path) -> float:
    """Seconds from interpreter start to the first window, in a fresh process."""
    env = {**os.environ, **ONE_THREAD, "NUMBA_CACHE_DIR": str(cache)}
    code = START_SNIPPET.format(scenario=SCENARIO)
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, cwd=REPO, capture_output=True, text=True, check=True
    )
    return float(out.stdout.strip().splitlines()[-1])


def spread(values: list[float], fmt: str = "{:.2f}") -> str:
    lo, hi = fmt.format(min(values)), fmt.format(max(values))
    return lo if lo == hi else f"{lo}–{hi}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=2.0, help="simulated seconds timed")
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--baseline", default=BASELINE_COMMIT, help="commit of the old kernel")
    parser.add_argument("--window-s", type=float, default=1.0, help="fleet sensor window")
    parser.add_argument("--period-s", type=float, default=10.0, help="fleet sensor period")
    parser.add_argument("--chunks", type=int, default=20, help="turns of the interleaved run")
    parser.add_argument(
        "--bounds", action="store_true", help="only the multirate and step bounds (docstring)"
    )
    parser.add_argument("--measure", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--serve", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--tree", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()

    if args.measure:
        sys.path.insert(0, str(args.tree))
        print(json.dumps(measure(SCENARIO, args.seconds)))
        return
    if args.serve:
        sys.path.insert(0, str(args.tree))
        serve_chunks(SCENARIO)
        return
    if args.bounds:
        bounds(SCENARIO, args.chunks)
        return

    with tempfile.TemporaryDirectory() as tmp:
        tmp_path = Path(tmp)
        cold_cache = tmp_path / "cold-cache"
        cold = start_time_s(cold_cache)
        warm = start_time_s(cold_cache)
        old_tree = export_baseline(args.baseline, tmp_path / "old")
        trees = {"old": old_tree, "new": REPO}
        caches = {name: tmp_path / f"cache-{name}" for name in trees}
        results: dict[str, list[dict]] = {"old": [], "new": []}
        for _ in range(args.runs):
            for name, tree in trees.items():
                results[name].append(run_measure(tree, caches[name], args.seconds))
        turns = interleaved(trees, caches, args.chunks)

    new = results["new"][0]
    dt_us = new["dt_us"]
    print(
        f"{SCENARIO}: {new['n_dof']} DOF, dt = {new['dt_us']:.2f} µs, {args.seconds:g} s "
        f"simulated per run, {args.runs} runs, old kernel = {args.baseline}"
    )
    print(f"load average after the runs: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    print("real-time factor, simulated s per CPU s (per wall s):")
    for name in ("old", "new"):
        runs = results[name]
        cpu = [r["rtf_cpu"] for r in runs]
        wall = [r["rtf_wall"] for r in runs]
        step = [r["step_us"] for r in runs]
        print(
            f"  {name}: {', '.join(f'{c:.2f}x' for c in cpu)}   "
            f"({spread(wall)}x wall, {spread(step)} µs per step)"
        )
    ratio = [
        n["rtf_cpu"] / o["rtf_cpu"] for n, o in zip(results["new"], results["old"], strict=True)
    ]
    print(f"  new / old: {spread(ratio)}x")
    pairs = [o / n for o, n in zip(turns["old"], turns["new"], strict=True)]
    print(
        f"in turns, {args.chunks} x {CHUNK_S:g} s, one process per kernel: µs per step (median) "
        f"old {statistics.median(turns['old']):.2f}, new {statistics.median(turns['new']):.2f}; "
        f"real-time factor old {dt_us / statistics.median(turns['old']):.2f}x, "
        f"new {dt_us / statistics.median(turns['new']):.2f}x; new / old per pair "
        f"{statistics.median(pairs):.2f}x (median, {spread(pairs)}x)"
    )
    print("where a step's time goes (CPU µs, median of the runs):")
    print(f"  {'part':48s} {'old':>7s} {'new':>7s}")
    for part in results["new"][0]["profile"]:
        old_us = statistics.median(r["profile"].get(part, float("nan")) for r in results["old"])
        new_us = statistics.median(r["profile"][part] for r in results["new"])
        print(f"  {part:48s} {old_us:7.2f} {new_us:7.2f}")
    old_step = statistics.median(r["step_us"] for r in results["old"])
    new_step = statistics.median(r["step_us"] for r in results["new"])
    print(f"  {'whole step':48s} {old_step:7.2f} {new_step:7.2f}")
    duty = args.window_s / args.period_s
    for name in ("old", "new"):
        rtf = statistics.median(r["rtf_cpu"] for r in results[name])
        print(
            f"cars per core in real time, {name}: {rtf:.2f} simulated continuously, "
            f"{rtf / duty:.1f} with a {args.window_s:g} s window every {args.period_s:g} s"
        )
    print(f"start to first window, empty kernel cache (compiles): {cold:6.1f} s")
    print(f"start to first window, kernel cache warm:             {warm:6.1f} s")


if __name__ == "__main__":
    main()
