"""How fast the worker simulates and delivers, measured in one run on this machine.

1. Simulation: one car (``CarSimulation``) at 300 km/h, cruising, ``--windows`` windows of
   1 s at 25.6 kHz: simulated seconds per wall second (the real-time factor) and how many
   cars one core keeps in real time at the demo's duty cycle (1 s every 10 s).
2. Delivery: ``--posts`` one-second axlebox windows (noise) posted from the on-disk queue to
   a real backend (``axlewatch serve``, SQLite, on loopback): windows per second.
3. End to end: ``axlewatch worker --fast`` with the demo fleet cut to ``--run-s`` seconds of
   run and a 5 m/s² start (two one-car trains, one process each), process start and model
   builds included: axlebox windows delivered per wall second.

    .venv/bin/python bench/bench_worker.py [--windows 5] [--posts 200] [--run-s 150]
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import threading
import time
import uuid
from dataclasses import replace
from pathlib import Path

import numpy as np
import tomli_w

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from backend.security import create_key
from simulator.worker.car_simulation import CarSimulation
from simulator.worker.delivery import BackendClient
from simulator.worker.disk_queue import DiskQueue, SensorWindow
from simulator.worker.fleet import load_fleet
from simulator.worker.progress import DeliveryStats
from simulator.worker.runner import register_fleet
from simulator.worker.schedule import PlannedWindow
from simulator.worker.sender import StopSignal, deliver
from tests.live_backend import BackendProcess

DUTY_CYCLE = 10.0  # the demo sensor: 1 s window every 10 s


def bench_simulation(n_windows: int) -> tuple[float, float]:
    """(build time s, simulated s per wall s) of one car cruising at 300 km/h."""
    fleet = load_fleet("demo")
    fleet = replace(fleet, sensor=replace(fleet.sensor, window_s=1.0))
    car = CarSimulation(fleet, fleet.trains[1], 1)
    started = time.perf_counter()
    car.simulate(PlannedWindow(0, 1000.0, 300 / 3.6))  # builds the model (warm numba cache)
    build_s = time.perf_counter() - started
    started = time.perf_counter()
    for k in range(1, n_windows + 1):
        car.simulate(PlannedWindow(k, 1000.0 + 10 * k, 300 / 3.6))
    return build_s, n_windows * fleet.sensor.window_s / (time.perf_counter() - started)


def bench_delivery(backend: BackendProcess, key: str, folder: Path, n_posts: int) -> float:
    """Windows per second posted from the queue to the backend."""
    fleet = load_fleet("demo")
    signals, stats = StopSignal(), DeliveryStats()
    client = BackendClient(backend.url, key, signals.abort)
    register_fleet(client, fleet)
    queue = DiskQueue(folder / "queue", n_posts)
    rng = np.random.default_rng(0)
    for i in range(n_posts):
        queue.put(
            SensorWindow(
                window_id=str(uuid.uuid4()),
                axlebox_id="D01-C1-B1-A1-L",
                recorded_at=f"2026-12-12T{6 + i // 3600:02d}:{i // 60 % 60:02d}:{i % 60:02d}Z",
                sample_rate_hz=25_600.0,
                speed_kmh=300.0,
                due_at=0.0,
                run_t_s=float(i),
                samples=rng.standard_normal(25_600).astype(np.float32),
            )
        )
    started = time.perf_counter()
    sender = threading.Thread(target=deliver, args=(queue, client, stats, signals, lambda: True))
    sender.start()
    sender.join()
    elapsed = time.perf_counter() - started
    client.close()
    assert stats.sent == n_posts, stats
    return n_posts / elapsed


def bench_end_to_end(
    backend: BackendProcess, key: str, folder: Path, run_s: float
) -> tuple[float, int]:
    """(axlebox windows per wall second, windows) of ``axlewatch worker --fast``."""
    import tomllib
    from importlib import resources

    raw = tomllib.loads((resources.files("simulator.fleets") / "demo.toml").read_text())
    raw.update(name="bench", duration_s=run_s)
    raw["route"][0]["accel_m_s2"] = 5.0  # reach 300 km/h in 17 s: mostly cruising windows
    for train in raw["trains"]:
        train["id"] = "B" + train["id"]
        for defect in train.get("defects", []):
            defect.pop("end_s", None)
    fleet_path = folder / "bench.toml"
    fleet_path.write_text(tomli_w.dumps(raw))
    command = [sys.executable, "-m", "axlewatch", "worker", "--fast", "--backend", backend.url]
    command += ["--api-key", key, "--queue-dir", str(folder / "e2e"), str(fleet_path)]
    started = time.perf_counter()
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode != 0:
        raise RuntimeError(f"worker failed ({result.returncode}):\n{result.stderr[-3000:]}")
    elapsed = time.perf_counter() - started
    sent = int(re.findall(r"\| sent (\d+)", result.stderr)[-1])
    return sent / elapsed, sent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--windows", type=int, default=5)
    parser.add_argument("--posts", type=int, default=200)
    parser.add_argument("--run-s", type=float, default=150.0)
    args = parser.parse_args()
    print(f"cores: {os.cpu_count()}, load average at start: {os.getloadavg()[0]:.2f}")
    build_s, realtime_factor = bench_simulation(args.windows)
    print(
        f"simulation, one car at 300 km/h: model build {build_s:.1f} s, "
        f"{realtime_factor:.3f} simulated s per wall s"
    )
    print(
        f"  cars one core keeps in real time at 1 s every 10 s: "
        f"{realtime_factor * DUTY_CYCLE:.1f} (ignoring model rebuilds while accelerating)"
    )
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        database = f"sqlite:///{folder / 'bench.db'}"
        backend = BackendProcess(database, folder, workers=1).start()
        key = create_key(database, "ingest", "bench")
        try:
            rate = bench_delivery(backend, key, folder, args.posts)
            print(f"delivery, 1 s windows (25 600 float32) to SQLite backend: {rate:.1f} windows/s")
            e2e, sent = bench_end_to_end(backend, key, folder, args.run_s)
            print(
                f"end to end, worker --fast, 2 one-car trains, {args.run_s:.0f} s of run: "
                f"{sent} windows, {e2e:.2f} axlebox windows/s "
                f"({e2e / 8:.2f} car-windows/s)"
            )
        finally:
            backend.stop()
    print(f"load average at end: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
