"""Queue mode throughput: windows/s diagnosed by 1, 2 and 4 ``axlewatch process`` workers
next to inline ingestion, measured in the same run on PostgreSQL and the local Redis.

Inline: ``ingest_window`` called in this process, one window at a time (no HTTP).
Queue: the windows are stored first (``store_queued_window``), the workers are started,
joined to the group and warmed up on 4 windows each, then all entries are appended at once
and the time until the stream is drained is measured. Both figures are diagnosis + database
work per window, without HTTP (``bench/bench_ingest.py`` measures the HTTP side). Each is
the best of ``--repeats`` runs (the machine is shared; the best run is the least disturbed).
The machine's cores bound the scaling.

Run: ``.venv/bin/python bench/bench_queue.py [--windows 160] [--workers 1 2 4] [--repeats 2]``.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import sys
import tempfile
import time
import uuid
from datetime import timedelta
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from fastapi.testclient import TestClient

from axlewatch.settings import load_settings
from backend.app import SLOT_CACHE_S, create_app
from backend.db import make_engine, make_session_factory, transaction
from backend.migrate import upgrade_database
from backend.security import create_api_key
from backend.services.health import HealthPolicy
from backend.services.ingestion import (
    Limits,
    SlotCache,
    WindowData,
    ingest_window,
    parse_binary_window,
)
from backend.services.queued import store_queued_window
from backend.services.stream import WindowStream
from bench.bench_ingest import (
    FS_HZ,
    N_CARS,
    SPEED_KMH,
    T0,
    WHEEL_RADIUS_M,
    boxes,
    drop_postgres_schema,
    fresh_postgres_url,
    signals,
)
from tests.backend.queue_helpers import TEST_REDIS_URL, WorkerProcess, queue_env, wait_until

FLEET_WINDOWS_PER_S = 1000 * 64 / 60  # 1,000 trains x 64 axleboxes, a window a minute


def window_data(n: int, offset_days: int) -> list[WindowData]:
    slots, samples = boxes(), signals(16)
    return [
        parse_binary_window(
            {
                "window_id": str(uuid.uuid4()),
                "axlebox_id": slots[i % len(slots)],
                "recorded_at": (T0 + timedelta(days=offset_days, seconds=i)).isoformat(),
                "sample_rate_hz": str(FS_HZ),
                "speed_kmh": str(SPEED_KMH),
            },
            samples[i % len(samples)].tobytes(),
            Limits(),
        )
        for i in range(n)
    ]


def register_train(database_url: str, data_dir: Path) -> None:
    app = create_app(load_settings(env_file=None, database_url=database_url, data_dir=data_dir))
    with transaction(app.state.sessions) as session:
        admin = create_api_key(session, "admin", "bench")[1]
    body = {
        "id": "T01",
        "name": "bench",
        "cars": N_CARS,
        "bearing": {"catalogue": "axlebox-trb-130x240"},
        "wheel_radius_m": WHEEL_RADIUS_M,
    }
    with TestClient(app) as client:
        assert client.post("/api/v1/trains", json=body, headers={"X-API-Key": admin}).is_success
    app.state.engine.dispose()


def inline_rate(database_url: str, n: int) -> float:
    engine = make_engine(database_url)
    sessions = make_session_factory(engine)
    data = window_data(n + 8, offset_days=0)
    slots = SlotCache(SLOT_CACHE_S)  # as in the server
    try:
        for window in data[:8]:  # warm-up (numba, caches)
            ingest_window(sessions, window, HealthPolicy(), slots)
        started = time.perf_counter()
        for window in data[8:]:
            ingest_window(sessions, window, HealthPolicy(), slots)
        return n / (time.perf_counter() - started)
    finally:
        engine.dispose()


def queue_rate(database_url: str, data_dir: Path, n: int, n_workers: int, round_: int) -> float:
    stream = WindowStream.connect(TEST_REDIS_URL, f"axlewatch-bench:{uuid.uuid4().hex[:8]}", "g")
    stream.ensure_group()
    engine = make_engine(database_url)
    sessions = make_session_factory(engine)
    env = queue_env(stream)
    workers = [
        WorkerProcess(database_url, data_dir, env, f"b{round_}-{i}", batch=4)
        for i in range(n_workers)
    ]
    try:
        ids = [
            store_queued_window(sessions, d)[0]["window_id"]
            for d in window_data(n + 4 * n_workers, offset_days=round_)
        ]
        wait_until(lambda: stream.stats().consumers == n_workers, 60, "workers to join")
        stream.append_many(ids[: 4 * n_workers])  # warm-up: numba and caches in every worker
        wait_until(lambda: stream.stats().length == 0, 120, "the warm-up windows")
        ids = ids[4 * n_workers :]
        started = time.perf_counter()
        stream.append_many(ids)
        wait_until(lambda: stream.stats().length == 0, 600, "the stream to drain")
        return n / (time.perf_counter() - started)
    finally:
        for worker in workers:
            worker.stop()
        stream.delete()
        engine.dispose()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--windows", type=int, default=160)
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2, 4])
    parser.add_argument("--repeats", type=int, default=2, help="runs per figure; best kept")
    args = parser.parse_args()
    database_url, schema = fresh_postgres_url()
    try:
        with tempfile.TemporaryDirectory() as tmp:
            upgrade_database(database_url)
            register_train(database_url, Path(tmp))
            inline = max(inline_rate(database_url, args.windows) for _ in range(args.repeats))
            print(f"cores: {os.cpu_count()}, windows per run: {args.windows}, PostgreSQL")
            print(f"inline (1 process, no HTTP): {inline:7.1f} windows/s")
            for i, k in enumerate(args.workers):
                rounds = range(1 + i * args.repeats, 1 + (i + 1) * args.repeats)
                rate = max(queue_rate(database_url, Path(tmp), args.windows, k, r) for r in rounds)
                per_worker = rate / k
                print(
                    f"queue, {k} worker(s): {rate:7.1f} windows/s  ({per_worker:6.1f} per "
                    f"worker, {rate / inline:4.2f}x inline); "
                    f"{FLEET_WINDOWS_PER_S:.0f} windows/s need "
                    f"{FLEET_WINDOWS_PER_S / per_worker:.0f} such workers"
                )
    finally:
        drop_postgres_schema(schema)


if __name__ == "__main__":
    main()
