"""Cost of the tapered-roller ``bearing_force`` per call, healthy and with two defects.

The kernel is called from one compiled loop (a loaded journal at 300 km/h, the
displacement and shaft angle changing every call, as in the step loop), best of several
repeats, in the same run. Also prints the cost of the 8 axleboxes per force evaluation
(their share of the whole car's step is in ``bench_simulator.py``) and the real-time factor
of the single-axlebox rig
(``simulator.bearing.test_rig``) at Δt = 1/102400 s.
Run: ``.venv/bin/python bench/bench_bearing.py``.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from simulator.bearing import tapered_roller
from simulator.bearing.defects import Race, RacewayDefect, pack_defects
from simulator.bearing.geometry import TaperedRollerBearing
from simulator.bearing.load_zone import solve_load_zone
from simulator.bearing.test_rig import AxleboxRig, random_vertical_load_n, run_rig

CALLS = 200_000
REPEATS = 7
SHAFT_RATE_RAD_S = 300 / 3.6 / 0.46
DT_S = 1.0 / 102_400


def make_loop(kernel):  # type: ignore[no-untyped-def]
    """A compiled loop of ``calls`` kernel calls; returns a checksum so nothing is elided."""

    @numba.njit
    def loop(params, defects, rel_disp0, calls):  # type: ignore[no-untyped-def]
        rel_disp = np.zeros(3)
        rel_vel = np.zeros(3)
        force = np.zeros(3)
        loads = np.zeros((2, 21))
        total = 0.0
        for n in range(calls):
            wobble = 1e-7 * np.sin(0.001 * n)
            rel_disp[0] = rel_disp0[0] + wobble
            rel_disp[1] = rel_disp0[1]
            rel_disp[2] = rel_disp0[2] + wobble
            kernel(
                params,
                defects,
                rel_disp,
                rel_vel,
                SHAFT_RATE_RAD_S * n * DT_S,
                SHAFT_RATE_RAD_S,
                force,
                loads,
            )
            total += force[2]
        return total

    return loop


def best_ns_per_call(loop, params, defects, rel_disp) -> float:  # type: ignore[no-untyped-def]
    loop(params, defects, rel_disp, 10)
    best = np.inf
    for _ in range(REPEATS):
        start = time.perf_counter()
        loop(params, defects, rel_disp, CALLS)
        best = min(best, time.perf_counter() - start)
    return best / CALLS * 1e9


def main() -> None:
    bearing = TaperedRollerBearing()
    params = tapered_roller.pack_params(bearing)
    healthy = np.zeros((0, 5))
    defective = pack_defects([RacewayDefect(Race.OUTER, 1e-3), RacewayDefect(Race.INNER, 1e-3)])
    rel_disp = solve_load_zone(params, healthy, np.array([0.0, 0.0, 60e3])).rel_disp_m
    roller_loop = make_loop(tapered_roller.bearing_force)
    t_healthy = best_ns_per_call(roller_loop, params, healthy, rel_disp)
    t_defect = best_ns_per_call(roller_loop, params, defective, rel_disp)
    print(f"numba {numba.__version__}, {CALLS} calls, best of {REPEATS}, 60 kN radial load")
    print(f"tapered roller, healthy:   {t_healthy:7.1f} ns/call")
    print(f"tapered roller, 2 defects: {t_defect:7.1f} ns/call = {t_defect / t_healthy:5.2f} x")
    print(f"8 axleboxes per force eval: {8 * t_defect / 1e3:7.2f} us")

    rig = AxleboxRig()
    seconds = 1.0
    load = random_vertical_load_n(int(seconds / rig.time_step_s), rig.time_step_s, 700.0)
    elapsed = np.inf
    for _ in range(3):
        start = time.perf_counter()
        run_rig(rig, params, defective, np.array([0.0, 0.0, 60e3]), load, SHAFT_RATE_RAD_S)
        elapsed = min(elapsed, time.perf_counter() - start)
    print(
        f"single-axlebox rig, {seconds:g} s simulated at dt = {rig.time_step_s:.3g} s: "
        f"{elapsed:.3f} s wall = real-time factor {seconds / elapsed:.1f}"
    )


if __name__ == "__main__":
    main()
