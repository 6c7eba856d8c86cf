"""Page-load benchmark of the dashboard: 64 axleboxes and 10 000 windows of history.

Builds a temporary SQLite database through the backend's own ingestion (every window is
really diagnosed: healthy Gaussian noise, and for two axleboxes an outer-race impulse train
that grows through the last third of their history), starts the real backend on loopback
and the dashboard in-process, then measures in headless Chromium the time from navigation until

- the fleet page shows all 64 axleboxes, and
- an axlebox page has drawn all its graphs (trend, waveform, spectrum, envelope, waterfall).

Each page is loaded ``--repeat`` times after one warm-up visit (browser cache warm, as for a
user of the page); the first, cold visit is reported apart. The goal is 1.5 s per page.

    .venv/bin/python bench/bench_dashboard.py [--windows 10000] [--repeat 5] [--db FILE]

``--db FILE`` keeps the populated database to reuse it on the next run.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
import uuid
from collections.abc import Callable
from datetime import UTC, datetime, timedelta
from pathlib import Path

import httpx
import numpy as np
from selenium.webdriver.remote.webdriver import WebDriver

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from axlewatch.settings import load_settings
from backend.app import health_policy_of
from backend.db import make_engine, make_session_factory
from backend.migrate import upgrade_database
from backend.security import create_key
from backend.services.ingestion import Limits, ingest_window, parse_binary_window
from tests.dashboard.browser import (
    FLEET_CELLS_CSS,
    chromium,
    graphs_drawn,
    serve_dashboard,
    wait_for,
)
from tests.live_backend import BackendProcess

GOAL_S = 1.5
TRAINS = ("B01", "B02")
CARS = 4  # 2 trains x 4 cars x 8 = 64 axleboxes
SAMPLE_RATE_HZ = 16384.0
N_SAMPLES = 4096  # 0.25 s, the shortest window the backend accepts
SPEED_KMH = 300.0
WHEEL_RADIUS_M = 0.46
BEARING = {"catalogue": "axlebox-trb-130x240"}
DEFECTIVE = ("B01-C2-B1-A2-L", "B02-C4-B2-A1-R")
HISTORY = timedelta(days=30)
AXLEBOX_PAGE_GRAPHS = 5


def outer_race_signal(rng: np.random.Generator, bpfo_hz: float, amplitude: float) -> np.ndarray:
    """Noise plus a train of 3 kHz resonance bursts at BPFO (m/s²): a spalled outer race."""
    t = np.arange(N_SAMPLES) / SAMPLE_RATE_HZ
    x = rng.normal(scale=1.0, size=N_SAMPLES)
    for t0 in np.arange(rng.uniform(0, 1 / bpfo_hz), t[-1], 1 / bpfo_hz):
        tau = t[t >= t0] - t0
        x[t >= t0] += amplitude * np.exp(-tau / 5e-4) * np.sin(2 * np.pi * 3000.0 * tau)
    return x


def populate(database_url: str, backend_url: str, admin_key: str, n_windows: int) -> float:
    """Register the trains over HTTP and ingest ``n_windows`` in-process; returns seconds."""
    start = time.perf_counter()
    with httpx.Client(base_url=backend_url, headers={"X-API-Key": admin_key}) as http:
        for train in TRAINS:
            body = {"id": train, "cars": CARS, "bearing": BEARING, "wheel_radius_m": WHEEL_RADIUS_M}
            http.post("/api/v1/trains", json=body).raise_for_status()
        boxes = [i["axlebox_id"] for i in http.get("/api/v1/fleet/summary").json()["items"]]
        orders = http.get(f"/api/v1/axleboxes/{DEFECTIVE[0]}").json()["bearing"]["fault_orders"]
    sessions = make_session_factory(make_engine(database_url, 2, 30.0))
    policy = health_policy_of(load_settings(env_file=None))
    rng = np.random.default_rng(64)
    per_box = -(-n_windows // len(boxes))
    first = datetime.now(UTC) - HISTORY
    step = HISTORY / per_box
    for i in range(n_windows):
        box, k = boxes[i % len(boxes)], i // len(boxes)
        speed_kmh = SPEED_KMH * rng.uniform(0.9, 1.0)
        progress = (k - 2 * per_box / 3) / (per_box / 3)  # the defect grows in the last third
        if box in DEFECTIVE and progress > 0:
            bpfo_hz = orders["bpfo"] * speed_kmh / 3.6 / (2 * np.pi * WHEEL_RADIUS_M)
            signal = outer_race_signal(rng, bpfo_hz, amplitude=10.0 + 30.0 * progress)
        else:
            signal = rng.normal(size=N_SAMPLES)
        query = {
            "window_id": str(uuid.uuid4()),
            "axlebox_id": box,
            "recorded_at": (first + k * step).isoformat(),
            "sample_rate_hz": str(SAMPLE_RATE_HZ),
            "speed_kmh": str(speed_kmh),
        }
        body = signal.astype("<f4").tobytes()
        ingest_window(sessions, parse_binary_window(query, body, Limits()), policy)
        if (i + 1) % 1000 == 0:
            print(f"  {i + 1} windows ingested", flush=True)
    return time.perf_counter() - start


def load_time(driver: WebDriver, url: str, rendered: Callable[[WebDriver], bool]) -> float:
    """Seconds from navigating to ``url`` until ``rendered(driver)`` holds."""
    driver.get("about:blank")
    start = time.perf_counter()
    driver.get(url)
    wait_for(driver, rendered, timeout_s=60)
    return time.perf_counter() - start


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--windows", type=int, default=10_000)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--db", type=Path, help="database file to keep and reuse")
    args = parser.parse_args()

    directory = Path(tempfile.mkdtemp(prefix="axlewatch-bench-dashboard-"))
    db_file = args.db or directory / "bench.db"
    database_url = f"sqlite:///{db_file.resolve()}"
    reuse = db_file.exists()
    upgrade_database(database_url)
    admin_key = create_key(database_url, "admin", "bench-admin")
    read_key = create_key(database_url, "read", "bench-dashboard")
    backend = BackendProcess(database_url, directory, workers=1).start()
    backend_url = backend.url
    try:
        if reuse:
            print(f"reusing {db_file}")
        else:
            print(
                f"populating {db_file}: {len(TRAINS) * CARS * 8} axleboxes, {args.windows} windows"
            )
            elapsed_s = populate(database_url, backend_url, admin_key, args.windows)
            print(f"  populated in {elapsed_s:.0f} s")
        with httpx.Client(base_url=backend_url, headers={"X-API-Key": read_key}) as http:
            summary = http.get("/api/v1/fleet/summary").json()
            n_boxes = len(summary["items"])
            n_windows = 0
            for item in summary["items"]:
                trend = http.get(
                    f"/api/v1/axleboxes/{item['axlebox_id']}/trend", params={"max_points": 2}
                ).json()
                n_windows += sum(p["n_windows"] for p in trend["points"])
        print(f"database: {n_boxes} axleboxes, {n_windows} windows, states {summary['counts']}")

        def fleet_rendered(d: WebDriver) -> bool:
            return len(d.find_elements("css selector", FLEET_CELLS_CSS)) == n_boxes

        def axlebox_rendered(d: WebDriver) -> bool:
            return graphs_drawn(d, "page", AXLEBOX_PAGE_GRAPHS)

        with serve_dashboard(backend_url, read_key) as dashboard, chromium() as driver:
            pages = {
                "fleet page": (f"{dashboard}/", fleet_rendered),
                "axlebox page": (f"{dashboard}/axlebox/{DEFECTIVE[0]}", axlebox_rendered),
            }
            cold = {name: load_time(driver, url, ok) for name, (url, ok) in pages.items()}
            load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
            print(f"\npage load in headless Chromium, goal {GOAL_S} s (median of {args.repeat})")
            print(f"  load average of this {os.cpu_count()}-core machine: {load}")
            for name, (url, ok) in pages.items():
                times = [load_time(driver, url, ok) for _ in range(args.repeat)]
                median = statistics.median(times)
                print(
                    f"  {name:13s} median {median:.2f} s  min {min(times):.2f}  "
                    f"max {max(times):.2f}  cold {cold[name]:.2f} s  "
                    f"median/goal {median / GOAL_S:.2f}"
                )
    finally:
        backend.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
