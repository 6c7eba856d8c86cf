"""Simulator speed: compile time, real-time factor, and where the time of a step goes.

    .venv/bin/python bench/bench_simulator.py [--seconds 3] [--scenario healthy-300kmh-fra6]

Everything is measured in this run, on one core (numba kernels are single-threaded; BLAS is
pinned to one thread): cold start in a subprocess with an empty numba cache (compilation),
warm start in a second subprocess using that cache, then the real-time factor of the whole
car on flexible track at the default time step (simulated seconds per wall-clock second,
and per CPU second, which is what the wall figure would be on an unloaded core), and a
profile of one force evaluation by element.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ONE_THREAD = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
os.environ.update(ONE_THREAD)

import numba  # noqa: E402
import numpy as np  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

START_SNIPPET = """
import time
t0 = time.perf_counter()
from simulator import Simulation, load_scenario
sim = Simulation(load_scenario({scenario!r}))
sim.advance(0.001)
print(time.perf_counter() - t0)
"""


def start_time_s(scenario: str, cache_dir: str) -> float:
    """Seconds from interpreter start to the first window, in a fresh process."""
    env = {**os.environ, **ONE_THREAD, "NUMBA_CACHE_DIR": cache_dir}
    code = START_SNIPPET.format(scenario=scenario)
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, cwd=REPO, capture_output=True, text=True, check=True
    )
    return float(out.stdout.strip().splitlines()[-1])


def real_time_factor(scenario: str, seconds: float) -> tuple[float, float, float]:
    """(simulated s per wall s, per CPU s, µs per step) over ``seconds`` after a warm-up."""
    from simulator import Simulation, load_scenario

    sim = Simulation(load_scenario(scenario))
    sim.advance(0.05)
    wall0, cpu0 = time.perf_counter(), time.process_time()
    done = 0.0
    while done < seconds - 1e-9:
        sim.advance(min(0.5, seconds - done))
        done += min(0.5, seconds - done)
    wall = time.perf_counter() - wall0
    cpu = time.process_time() - cpu0
    steps = seconds / sim.dt_s
    return seconds / wall, seconds / cpu, cpu / steps * 1e6


def profile_us(scenario: str, calls: int = 20_000) -> dict[str, float]:
    """CPU µs per call of each part of one force evaluation (compiled loops)."""
    from simulator import Simulation, load_scenario
    from simulator import forces as F
    from simulator.track.profile import FINE_STEP_M
    from simulator.vehicle.suspension import add_suspension_forces

    sim = Simulation(load_scenario(scenario))
    m, sc = sim.assembled.model, sim._scratch
    x, v = sim.x.copy(), sim.v.copy()
    f = np.zeros_like(x)
    out = np.zeros_like(x)
    wheel = np.zeros(16)
    irr = (sim._irr, sim._irr_x0, FINE_STEP_M)

    @numba.njit
    def whole(m, x, v, irr, x0, dx, sc, wheel, out, n):
        for i in range(n):
            F.accelerations(m, x, v, 1.0 + 1e-4 * i, 83.3, 0.0, irr, x0, dx, sc, wheel, out)

    @numba.njit
    def track(m, x, v, irr, x0, dx, sc, wheel, f, n):
        for _ in range(n):
            F._track_forces(m, x, v, f, sc)

    @numba.njit
    def contact(m, x, v, irr, x0, dx, sc, wheel, f, n):
        for i in range(n):
            F._contact_forces(m, x, v, f, sc, 1.0 + 1e-4 * i, 83.3, irr, x0, dx, wheel)

    @numba.njit
    def bearings(m, x, v, irr, x0, dx, sc, wheel, f, n):
        for _ in range(n):
            F._axlebox_forces(m, x, v, f, sc)

    @numba.njit
    def transmissions(m, x, v, irr, x0, dx, sc, wheel, f, n):
        for i in range(n):
            F._transmission_forces(m, x, v, f, sc, 1.0 + 1e-4 * i, 83.3, 0.0)

    @numba.njit
    def suspensions(m, x, v, irr, x0, dx, sc, wheel, f, n):
        for _ in range(n):
            add_suspension_forces(
                m.dof,
                m.el_bodies,
                m.el_points,
                m.el_k,
                m.el_c,
                m.el_pre,
                m.el_kr,
                x,
                v,
                f,
                sc.points,
            )

    result = {}
    parts = {
        "whole force evaluation": whole,
        "track (rails, pads, slabs, mortar)": track,
        "wheel-rail contact (8 wheels)": contact,
        "suspensions": suspensions,
        "axlebox tapered roller bearings (8)": bearings,
        "traction-gear transmissions (4)": transmissions,
    }
    for name, fn in parts.items():
        args = (m, x, v, *irr, sc, wheel, out if fn is whole else f)
        fn(*args, 10)
        t0 = time.process_time()
        fn(*args, calls)
        result[name] = (time.process_time() - t0) / calls * 1e6
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="healthy-300kmh-fra6")
    parser.add_argument("--seconds", type=float, default=3.0, help="simulated seconds timed")
    args = parser.parse_args()

    with tempfile.TemporaryDirectory() as cache:
        cold = start_time_s(args.scenario, cache)
        warm = start_time_s(args.scenario, cache)
    print(f"start to first window, empty numba cache (compiles): {cold:6.1f} s")
    print(f"start to first window, numba cache warm:             {warm:6.1f} s")

    wall_rtf, cpu_rtf, step_us = real_time_factor(args.scenario, args.seconds)
    from simulator import Simulation, load_scenario

    sim = Simulation(load_scenario(args.scenario))
    print(
        f"scenario {args.scenario}: {sim.assembled.n_state} DOF, dt = {sim.dt_s * 1e6:.2f} µs, "
        f"{args.seconds:.1f} s simulated"
    )
    print(f"real-time factor (simulated s / wall s): {wall_rtf:5.2f}x")
    print(f"real-time factor (simulated s / CPU s):  {cpu_rtf:5.2f}x   ({step_us:.2f} µs/step)")
    fast_wall, fast_cpu, fast_us = real_time_factor("live-demo-300kmh-fra6", args.seconds)
    print(
        f"same car at 2 steps per sample (Δt = 19.53 µs, live-demo-300kmh-fra6): "
        f"{fast_wall:5.2f}x wall, {fast_cpu:5.2f}x CPU ({fast_us:.2f} µs/step)"
    )
    print(f"load average during the run: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    print("profile of one force evaluation (CPU µs per call, share of a whole step):")
    parts = profile_us(args.scenario)
    for name, us in parts.items():
        print(f"  {name:38s} {us:6.2f} µs  {us / step_us * 100:5.1f} %")
    rest = step_us - parts["whole force evaluation"]
    name = "integrator update + anti-alias FIR"
    print(f"  {name:38s} {rest:6.2f} µs  {rest / step_us * 100:5.1f} %")


if __name__ == "__main__":
    main()
