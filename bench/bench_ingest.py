"""Ingestion load on loopback: windows/s and latency of ``POST /api/v1/windows`` (and of
``POST /api/v1/windows/batch``) next to the time ``diagnose`` alone takes per window, measured
in the same run.

For each database (SQLite, PostgreSQL) and encoding (binary, binary batches of a car's 8
windows, JSON), ``axlewatch serve`` runs in a subprocess and concurrent clients send 1 s
windows at 25.6 kHz (bounded by count and time), after every bearing's baseline has learned
(its first windows; ``--learning`` measures during that phase instead). Besides throughput
and p50/p99 latency per request, the CPU time per window of the server processes and of the
PostgreSQL processes working for it (its connections, tagged with ``APPLICATION_NAME``, and
the WAL writer, checkpointer and background writer) is read from /proc, so the HTTP +
database overhead per window is ``server CPU + PostgreSQL CPU per window - diagnosis``, with
the diagnosis measured twice: ``diagnose`` alone in a loop in this process, and the thread
CPU time the server spent in it (summed from the ``Server-Timing`` response headers).
The ingestion service is also timed in this process without HTTP, one window at a time, with
the part of it spent in the diagnosis.

Run: ``.venv/bin/python bench/bench_ingest.py [--windows 300] [--clients 8] [--workers 2]``.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core per diagnosis, here and in the server
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import itertools
import json
import sys
import tempfile
import threading
import time
import uuid
from datetime import UTC, datetime, timedelta
from pathlib import Path
from typing import Any
from urllib.parse import quote

import httpx
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from backend.app import SLOT_CACHE_S
from backend.db import make_engine, make_session_factory
from backend.detection import FaultOrders, diagnose, get_bearing, shaft_rate_hz
from backend.migrate import upgrade_database
from backend.security import create_key
from backend.services import ingestion
from backend.services.health import HealthPolicy
from backend.services.ingestion import Limits, SlotCache, ingest_window, parse_binary_window
from tests.live_backend import BackendProcess

FS_HZ = 25_600.0
SPEED_KMH = 250.0
WHEEL_RADIUS_M = 0.46
N_CARS = 4
POSTGRES_URL = os.environ.get(
    "AXLEWATCH_TEST_POSTGRES_URL", "postgresql://postgres@127.0.0.1:5432/test"
)
APPLICATION_NAME = "axlewatch-bench-ingest"
T0 = datetime(2026, 12, 1, tzinfo=UTC)
CLOCK_TICKS = os.sysconf("SC_CLK_TCK")
IDLE_S = 0.002  # the sleep before each call of "diagnose alone after idle"


def signals(n: int) -> list[np.ndarray]:
    """``n`` healthy 1 s windows (Gaussian, 1 m/s² RMS), float32."""
    rng = np.random.default_rng(0)
    return [rng.normal(0.0, 1.0, int(FS_HZ)).astype("<f4") for _ in range(n)]


def diagnose_ms(windows: list[np.ndarray], rounds: int = 3, idle_s: float = 0.0) -> float:
    """CPU time of ``diagnose`` alone per window, ms: best of ``rounds`` passes over
    ``windows`` in this process (CPU time, like the server figures, so time spent
    descheduled on a shared machine does not count). With ``idle_s`` each call follows that
    long a sleep, as a server's calls follow waits for requests and the database: the mean
    over one pass is returned (on a VM a call after idle time costs more CPU)."""
    orders = get_bearing("axlebox-trb-130x240").orders()
    fault_orders = FaultOrders(orders.bpfo, orders.bpfi, orders.ftf, orders.bsf)
    shaft = shaft_rate_hz(SPEED_KMH, WHEEL_RADIUS_M)
    best = float("inf")
    for _ in range(1 if idle_s else rounds):
        spent = 0.0
        for x in windows:
            signal = x.astype(float)
            if idle_s:
                time.sleep(idle_s)
            started = time.process_time()
            diagnose(signal, FS_HZ, shaft, fault_orders)
            spent += time.process_time() - started
        best = min(best, spent / len(windows))
    return best * 1e3


def cpu_s(pgid: int) -> tuple[float, dict[int, float]]:
    """User + system CPU seconds of the processes in group ``pgid``, and of each ``postgres``
    process by pid."""
    group = 0
    postgres: dict[int, float] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            head, tail = Path(f"/proc/{entry}/stat").read_text().rsplit(")", 1)
        except OSError:
            continue
        fields = tail.split()
        ticks = int(fields[11]) + int(fields[12])
        if int(fields[2]) == pgid:
            group += ticks
        elif head.endswith("(postgres"):
            postgres[int(entry)] = ticks / CLOCK_TICKS
    return group / CLOCK_TICKS, postgres


def server_postgres_pids() -> set[int]:
    """The PostgreSQL processes working for the server under test: its connections (tagged
    with ``APPLICATION_NAME``) and the WAL writer, checkpointer and background writer. Other
    jobs using the same PostgreSQL server are left out."""
    import psycopg

    with psycopg.connect(POSTGRES_URL, autocommit=True) as conn:
        rows = conn.execute(
            "SELECT pid FROM pg_stat_activity WHERE application_name = %s OR backend_type IN "
            "('walwriter', 'checkpointer', 'background writer')",
            (APPLICATION_NAME,),
        )
        return {int(row[0]) for row in rows}


def fresh_postgres_url() -> tuple[str, str]:
    import psycopg

    schema = f"axlewatch_bench_{uuid.uuid4().hex[:8]}"
    with psycopg.connect(POSTGRES_URL, autocommit=True) as conn:
        conn.execute(f'CREATE SCHEMA "{schema}"')
    base = POSTGRES_URL.replace("postgresql://", "postgresql+psycopg://", 1)
    options = quote(f"-csearch_path={schema}")
    return f"{base}?options={options}&application_name={APPLICATION_NAME}", schema


def drop_postgres_schema(schema: str) -> None:
    import psycopg

    with psycopg.connect(POSTGRES_URL, autocommit=True) as conn:
        conn.execute(f'DROP SCHEMA IF EXISTS "{schema}" CASCADE')


def boxes() -> list[str]:
    return [
        f"T01-C{c}-B{b}-A{a}-{s}"
        for c in range(1, N_CARS + 1)
        for b in (1, 2)
        for a in (1, 2)
        for s in "LR"
    ]


def run_load(
    url: str,
    key: str,
    encoding: str,
    windows: list[np.ndarray],
    n: int,
    clients: int,
    time_limit_s: float,
    pgid: int,
    postgres: bool,
    batch_size: int = 8,
) -> dict[str, float]:
    """Send ``n`` windows from ``clients`` threads (encoding "batch": ``batch_size`` windows
    per request, the axleboxes of one car); throughput, latency per request, server CPU and
    (with ``postgres``) the CPU of the server's PostgreSQL processes."""
    slots = boxes()
    json_samples = [json.dumps(x.astype(float).tolist()) for x in windows]
    counter = iter(range(n))
    lock = threading.Lock()
    latencies: list[float] = []  # per request
    detect_ms = [0.0]  # diagnosis CPU in the server, from the Server-Timing headers
    failures: list[str] = []
    done = [0]  # windows stored
    deadline = time.monotonic() + time_limit_s

    def meta_of(i: int) -> dict[str, Any]:
        return {
            "window_id": str(uuid.uuid4()),
            "axlebox_id": slots[i % len(slots)],
            "recorded_at": (T0 + timedelta(seconds=i)).isoformat(),
            "sample_rate_hz": FS_HZ,
            "speed_kmh": SPEED_KMH,
            "unit": "m/s2",
        }

    def post(client: httpx.Client, indices: list[int]) -> tuple[int, str]:
        """Send windows ``indices``; (windows stored, failure text or "")."""
        response = send(client, indices)
        with lock:
            detect_ms[0] += server_timing_ms(response.headers.get("Server-Timing", ""), "detect")
        if encoding == "batch":
            if response.status_code != 200:
                return 0, f"{response.status_code} {response.text[:200]}"
            codes = [r["status_code"] for r in response.json()["results"]]
            bad = [c for c in codes if c != 201]
            return len(codes) - len(bad), f"per-window {bad}" if bad else ""
        if response.status_code != 201:
            return 0, f"{response.status_code} {response.text[:200]}"
        return 1, ""

    def send(client: httpx.Client, indices: list[int]) -> httpx.Response:
        metas = [meta_of(i) for i in indices]
        k = indices[0] % len(windows)
        if encoding == "batch":
            header = json.dumps(
                {"windows": [{**m, "n_samples": int(FS_HZ)} for m in metas]}
            ).encode()
            samples = b"".join(windows[i % len(windows)].tobytes() for i in indices)
            return client.post(
                "/api/v1/windows/batch",
                content=len(header).to_bytes(4, "little") + header + samples,
                headers={"Content-Type": "application/octet-stream"},
            )
        if encoding == "binary":
            return client.post(
                "/api/v1/windows",
                params=metas[0],
                content=windows[k].tobytes(),
                headers={"Content-Type": "application/octet-stream"},
            )
        body = json.dumps(metas[0])[:-1] + ', "samples": ' + json_samples[k] + "}"
        return client.post(
            "/api/v1/windows",
            content=body.encode(),
            headers={"Content-Type": "application/json"},
        )

    size = batch_size if encoding == "batch" else 1

    def client_loop() -> None:
        with httpx.Client(base_url=url, headers={"X-API-Key": key}, timeout=60) as client:
            while time.monotonic() < deadline:
                with lock:
                    indices = list(itertools.islice(counter, size))
                if not indices:
                    return
                t = time.perf_counter()
                stored, failure = post(client, indices)
                elapsed = time.perf_counter() - t
                with lock:
                    if failure:
                        failures.append(failure)
                    else:
                        latencies.append(elapsed)
                        done[0] += stored

    threads = [threading.Thread(target=client_loop) for _ in range(clients)]
    server_before, postgres_before = cpu_s(pgid)
    client_before = time.process_time()
    started = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    wall = time.perf_counter() - started
    client = time.process_time() - client_before
    server_after, postgres_after = cpu_s(pgid)
    pids = server_postgres_pids() if postgres else set()
    if failures:
        raise RuntimeError(f"{len(failures)} failed requests, e.g. {failures[0]}")
    return {
        "windows": done[0],
        "rate": done[0] / wall,
        "p50_ms": float(np.percentile(latencies, 50) * 1e3),
        "p99_ms": float(np.percentile(latencies, 99) * 1e3),
        "server_cpu_ms": (server_after - server_before) / done[0] * 1e3,
        "postgres_cpu_ms": sum(
            postgres_after.get(pid, 0.0) - postgres_before.get(pid, 0.0) for pid in pids
        )
        / done[0]
        * 1e3,
        "client_cpu_ms": client / done[0] * 1e3,
        "server_detect_ms": detect_ms[0] / done[0],
    }


def server_timing_ms(header: str, name: str) -> float:
    """The duration (ms) of metric ``name`` in a Server-Timing header, 0 if absent."""
    for entry in header.split(","):
        metric, *params = (part.strip() for part in entry.split(";"))
        if metric == name:
            for param in params:
                if param.startswith("dur="):
                    return float(param[4:])
    return 0.0


def in_process_ms(database_url: str, windows: list[np.ndarray], n: int = 72) -> tuple[float, float]:
    """CPU time per window of ``ingest_window`` called directly (no HTTP, one window at a
    time, binary windows), ms, after 8 windows of warm-up; and the part of it spent in the
    diagnosis there (which runs slower between database calls than in a loop of its own)."""
    engine = make_engine(database_url)
    factory = make_session_factory(engine)
    slots = boxes()
    data = [
        parse_binary_window(
            {
                "window_id": str(uuid.uuid4()),
                "axlebox_id": slots[i % len(slots)],
                "recorded_at": (T0 + timedelta(days=1, seconds=i)).isoformat(),
                "sample_rate_hz": str(FS_HZ),
                "speed_kmh": str(SPEED_KMH),
            },
            windows[i % len(windows)].tobytes(),
            Limits(),
        )
        for i in range(n)
    ]
    detection = ingestion.run_detection
    spent = [0.0]

    def timed_detection(*args: Any) -> Any:
        started = time.process_time()
        try:
            return detection(*args)
        finally:
            spent[0] += time.process_time() - started

    try:
        cache = SlotCache(SLOT_CACHE_S)  # as in the server
        for window in data[:8]:
            ingest_window(factory, window, HealthPolicy(), cache)
        ingestion.run_detection = timed_detection
        started = time.process_time()
        for window in data[8:]:
            ingest_window(factory, window, HealthPolicy(), cache)
        total = time.process_time() - started
        return total / (n - 8) * 1e3, spent[0] / (n - 8) * 1e3
    finally:
        ingestion.run_detection = detection
        engine.dispose()


def bench_database(kind: str, args: argparse.Namespace, windows: list[np.ndarray]) -> list[dict]:
    with tempfile.TemporaryDirectory() as tmp:
        schema = None
        if kind == "sqlite":
            database_url = f"sqlite:///{tmp}/bench.db"
        else:
            database_url, schema = fresh_postgres_url()
        try:
            upgrade_database(database_url)
            ingest_key = create_key(database_url, "ingest", "bench")
            admin_key = create_key(database_url, "admin", "bench")
            server = BackendProcess(database_url, Path(tmp), workers=args.workers).start()
            try:
                train = {
                    "id": "T01",
                    "cars": N_CARS,
                    "bearing": {"catalogue": "axlebox-trb-130x240"},
                    "wheel_radius_m": WHEEL_RADIUS_M,
                }
                response = httpx.post(
                    f"{server.url}/api/v1/trains", json=train, headers={"X-API-Key": admin_key}
                )
                response.raise_for_status()
                assert server.process is not None
                rows = []
                if not args.learning:  # past every bearing's baseline learning: steady state
                    learn = HealthPolicy().baseline_windows * len(boxes())
                    run_load(
                        server.url,
                        ingest_key,
                        "batch",
                        windows,
                        learn,
                        args.clients,
                        args.time_limit,
                        server.process.pid,
                        kind == "postgresql",
                    )
                for _, encoding in itertools.product(range(args.repeats), args.encodings):
                    run_load(
                        server.url,
                        ingest_key,
                        encoding,
                        windows,
                        2 * args.clients,
                        args.clients,
                        args.time_limit,
                        server.process.pid,
                        kind == "postgresql",
                        args.batch_size,
                    )  # warm-up
                    before = diagnose_ms(windows * 3)
                    result = run_load(
                        server.url,
                        ingest_key,
                        encoding,
                        windows,
                        args.windows,
                        args.clients,
                        args.time_limit,
                        server.process.pid,
                        kind == "postgresql",
                        args.batch_size,
                    )
                    # the machine's speed drifts (a shared VM): diagnose alone is timed right
                    # before and right after the load, and the two averaged
                    diagnose_alone = (before + diagnose_ms(windows * 3)) / 2
                    after_idle = diagnose_ms(windows * 3, idle_s=IDLE_S)
                    rows.append(
                        {
                            "database": kind,
                            "encoding": encoding,
                            "diagnose_ms": diagnose_alone,
                            "diagnose_idle_ms": after_idle,
                            **result,
                        }
                    )
            finally:
                server.stop()
            service, in_place = in_process_ms(database_url, windows)
            return [
                {**row, "service_cpu_ms": service, "service_diagnose_ms": in_place} for row in rows
            ]
        finally:
            if schema is not None:
                drop_postgres_schema(schema)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--windows", type=int, default=300, help="windows per run")
    parser.add_argument("--clients", type=int, default=8, help="concurrent clients")
    parser.add_argument("--workers", type=int, default=2, help="uvicorn worker processes")
    parser.add_argument("--time-limit", type=float, default=60.0, help="seconds per run at most")
    parser.add_argument(
        "--databases", nargs="+", default=["postgresql", "sqlite"], choices=["sqlite", "postgresql"]
    )
    parser.add_argument(
        "--encodings",
        nargs="+",
        default=["binary", "batch", "json"],
        choices=["binary", "batch", "json"],
        help="binary and json: one window per request; batch: binary batches of --batch-size",
    )
    parser.add_argument(
        "--batch-size", type=int, default=8, help="windows per batch request (a car's 8 boxes)"
    )
    parser.add_argument(
        "--repeats", type=int, default=1, help="runs of each encoding, taking turns"
    )
    parser.add_argument(
        "--learning",
        action="store_true",
        help="measure while the bearings' baselines learn (their first windows) instead of "
        "after them, in steady state",
    )
    args = parser.parse_args()
    windows = signals(16)
    rows = [row for kind in args.databases for row in bench_database(kind, args, windows)]
    cores = os.cpu_count() or 1
    print(
        f"{cores} cores, {args.workers} workers, {args.clients} clients, 1 s windows at "
        f"{FS_HZ:g} Hz ({int(FS_HZ)} samples), "
        + ("while the baselines learn" if args.learning else "baselines learned (steady state)")
    )
    print(
        "CPU per window in ms. Overhead = server + PostgreSQL CPU - diagnosis (HTTP, "
        "validation, storage, health), against two measures of the diagnosis: diagnose alone "
        "(this process, a loop, timed just before and after each run) and diagnose in the "
        "server (its thread CPU, from the responses' Server-Timing headers), which runs 20-35 % "
        "slower there; HTTP + DB = server + PostgreSQL CPU - diagnose in the server. The "
        "clients run on the same cores; batch: "
        f"latency per request of {args.batch_size} windows."
    )
    print(
        "| database | encoding | windows | windows/s | p50 ms | p99 ms | server CPU "
        "| PostgreSQL CPU | client CPU | diagnose alone | overhead / diagnose alone "
        f"| diagnose alone, {IDLE_S * 1e3:g} ms idle before each | diagnose in the server "
        "| HTTP + DB | HTTP + DB / diagnose in the server | HTTP + DB / diagnose alone "
        "| service alone (no HTTP, serial) | of which diagnose |"
    )
    print("|---|---|" + "---:|" * 16)
    for r in rows:
        postgres = r["postgres_cpu_ms"] if r["database"] == "postgresql" else 0.0
        cost = r["server_cpu_ms"] + postgres
        alone, inside = r["diagnose_ms"], r["server_detect_ms"]
        print(
            f"| {r['database']} | {r['encoding']} | {r['windows']} | {r['rate']:.1f} "
            f"| {r['p50_ms']:.0f} | {r['p99_ms']:.0f} | {r['server_cpu_ms']:.1f} "
            f"| {postgres:.1f} | {r['client_cpu_ms']:.1f} | {alone:.1f} "
            f"| {(cost - alone) / alone:.2f} | {r['diagnose_idle_ms']:.1f} | {inside:.1f} "
            f"| {cost - inside:.1f} "
            f"| {ratio(cost - inside, inside)} | {ratio(cost - inside, alone)} "
            f"| {r['service_cpu_ms']:.1f} "
            f"| {r['service_diagnose_ms']:.1f} |"
        )
    if args.repeats > 1:
        print(
            f"\nOver {args.repeats} runs, median (range) of overhead / diagnose alone, of "
            "HTTP + DB / diagnose in the server and of HTTP + DB / diagnose alone:"
        )
        for (database, encoding), runs in runs_by_case(rows).items():
            alone = [(cost - a) / a for cost, a, _ in runs]
            inside = [(cost - i) / i if i > 0 else float("nan") for cost, _, i in runs]
            work = [(cost - i) / a if i > 0 else float("nan") for cost, a, i in runs]
            summary = "; ".join(
                f"{np.median(v):.2f} ({min(v):.2f}-{max(v):.2f})" for v in (alone, inside, work)
            )
            print(f"- {database}, {encoding}: {summary}")


def ratio(part: float, whole: float) -> str:
    """``part / whole`` to 2 decimals, or "–" without a whole (a server that sends no
    Server-Timing header reports no diagnosis time)."""
    return f"{part / whole:.2f}" if whole > 0 else "–"


def runs_by_case(
    rows: list[dict],
) -> dict[tuple[str, str], list[tuple[float, float, float]]]:
    """(server + PostgreSQL CPU, diagnose alone, diagnose in the server) per window of each
    run, in ms, by (database, encoding)."""
    out: dict[tuple[str, str], list[tuple[float, float, float]]] = {}
    for r in rows:
        postgres = r["postgres_cpu_ms"] if r["database"] == "postgresql" else 0.0
        cost = r["server_cpu_ms"] + postgres
        out.setdefault((r["database"], r["encoding"]), []).append(
            (cost, r["diagnose_ms"], r["server_detect_ms"])
        )
    return out


if __name__ == "__main__":
    main()
