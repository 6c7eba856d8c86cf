"""`axlewatch demo`: the whole system on this machine with one command.

Starts, each as a child process: the backend (``axlewatch serve`` on an SQLite file in the
data directory), the worker with the shipped ``demo`` fleet, and the dashboard. The demo
keys (ingest, read, admin) are created once and kept in ``demo-keys.json`` beside the
database, so a restart reuses them and the data; ``--reset`` starts afresh. Ctrl-C or
SIGTERM stops the worker first (it delivers what is due), then the dashboard, then the
backend. The children run in their own sessions, so a terminal's Ctrl-C reaches only the
demo, which stops them in that order; on Linux they also die with it if it is killed.
"""

from __future__ import annotations

import argparse
import contextlib
import ctypes
import json
import logging
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import FrameType

import httpx

from axlewatch.settings import Settings

log = logging.getLogger("axlewatch.demo")

KEYS_FILE = "demo-keys.json"
DATABASE_FILE = "axlewatch.db"
QUEUE_DIR = "worker-queue"
ROLES = ("ingest", "read", "admin")
READY_TIMEOUT_S = 90.0
WORKER_STOP_TIMEOUT_S = 45.0
STOP_TIMEOUT_S = 15.0
PR_SET_PDEATHSIG = 1


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``demo`` subcommand."""
    parser = subparsers.add_parser(
        "demo",
        help="Run the whole system on this machine (backend, simulated trains, dashboard)",
        description=(
            "Start the backend on an embedded SQLite database, create demo keys, stream two "
            "simulated trains (one with a growing outer-race defect, one with an inner-race "
            "defect) and serve the dashboard. Data persist across restarts unless --reset. "
            "Ctrl-C stops everything."
        ),
    )
    parser.add_argument("--reset", action="store_true", help="delete the demo's data first")
    parser.add_argument("--port", type=int, default=8000, help="backend port (default 8000)")
    parser.add_argument(
        "--dashboard-port", type=int, default=8050, help="dashboard port (default 8050)"
    )
    parser.add_argument(
        "--data-dir", type=Path, help="where the demo keeps its data (default: DATA_DIR/demo)"
    )
    parser.add_argument("--fleet", default="demo", help="fleet name or file (default: demo)")
    parser.add_argument(
        "--fast", action="store_true", help="simulate as fast as possible, not in real time"
    )
    parser.set_defaults(run=run)


@dataclass(frozen=True)
class DemoPaths:
    """The demo's files in its data directory."""

    root: Path

    @property
    def database(self) -> Path:
        return self.root / DATABASE_FILE

    @property
    def keys(self) -> Path:
        return self.root / KEYS_FILE

    @property
    def queue(self) -> Path:
        return self.root / QUEUE_DIR

    @property
    def database_url(self) -> str:
        return f"sqlite:///{self.database}"

    def reset(self) -> None:
        """Delete the demo's own files (never anything else in the directory)."""
        for name in (DATABASE_FILE, f"{DATABASE_FILE}-wal", f"{DATABASE_FILE}-shm", KEYS_FILE):
            (self.root / name).unlink(missing_ok=True)
        shutil.rmtree(self.queue, ignore_errors=True)


def demo_keys(paths: DemoPaths) -> dict[str, str]:
    """The demo's keys by role: read from the keys file, or created (with the database)."""
    if paths.keys.is_file() and paths.database.is_file():
        keys = json.loads(paths.keys.read_text())
        if set(keys) == set(ROLES):
            return keys
    from backend.security import create_key

    paths.root.mkdir(parents=True, exist_ok=True)
    keys = {role: create_key(paths.database_url, role, f"demo-{role}") for role in ROLES}
    paths.keys.write_text(json.dumps(keys, indent=2) + "\n")
    paths.keys.chmod(0o600)
    return keys


def die_with_parent() -> None:  # pragma: no cover - runs in the child before exec
    """Linux: the child gets SIGTERM when the demo process dies, however it dies."""
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


class Child:
    """A child process of the demo, in its own session, with its output passed through."""

    def __init__(self, name: str, argv: list[str], env: dict[str, str]) -> None:
        self.name = name
        self.process = subprocess.Popen(
            argv,
            env=env,
            start_new_session=True,
            preexec_fn=die_with_parent if sys.platform == "linux" else None,
        )
        log.debug("started %s (pid %d): %s", name, self.process.pid, " ".join(argv))

    def running(self) -> bool:
        return self.process.poll() is None

    def stop(self, timeout_s: float) -> int:
        """SIGTERM, wait up to ``timeout_s``, then SIGKILL; returns the exit code."""
        if self.running():
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(timeout_s)
            except subprocess.TimeoutExpired:
                log.warning("%s did not stop within %.0f s: killed", self.name, timeout_s)
                self.process.kill()
        return self.process.wait()


def axlewatch_command(*args: str) -> list[str]:
    """``python -m axlewatch ARGS`` with this interpreter."""
    return [sys.executable, "-m", "axlewatch", *args]


def wait_for(check: Callable[[], bool], timeout_s: float, stop: threading.Event) -> bool:
    """Poll ``check`` every 0.25 s until it holds, ``timeout_s`` passes or ``stop`` is set."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and not stop.is_set():
        if check():
            return True
        stop.wait(0.25)
    return False


def answers(url: str) -> bool:
    try:
        return httpx.get(url, timeout=2.0).status_code == 200
    except httpx.HTTPError:
        return False


def serving(child: Child, url: str, stop: threading.Event) -> bool:
    """Wait until ``url`` answers 200; False if ``child`` ends, the wait times out or stops."""
    wait_for(lambda: answers(url) or not child.running(), READY_TIMEOUT_S, stop)
    return child.running() and answers(url)


def backend_args(port: int) -> list[str]:
    return ["serve", "--host", "127.0.0.1", "--port", str(port)]


def worker_args(backend_url: str, key: str, queue: Path, fleet: str, fast: bool) -> list[str]:
    args = ["worker", "--backend", backend_url, "--api-key", key, "--queue-dir", str(queue)]
    return [*args, *(["--fast"] if fast else []), fleet]


def latest_windows(backend_url: str, read_key: str) -> dict[str, str] | None:
    """The time of the latest window of every axlebox, or None if the backend cannot say."""
    try:
        response = httpx.get(
            f"{backend_url}/api/v1/fleet/summary", headers={"X-API-Key": read_key}, timeout=5.0
        )
    except httpx.HTTPError:
        return None
    if response.status_code != 200:
        return None
    return {
        item["axlebox_id"]: item["last_window_at"]
        for item in response.json().get("items", [])
        if item.get("last_window_at")
    }


def run(args: argparse.Namespace, settings: Settings) -> int:
    """Run the demo until Ctrl-C/SIGTERM or a child fails."""
    started = time.monotonic()
    paths = DemoPaths((args.data_dir or settings.data_dir / "demo").resolve())
    if args.reset:
        paths.reset()
        log.info("demo data in %s deleted (--reset)", paths.root)
    keys = demo_keys(paths)
    backend_url = f"http://127.0.0.1:{args.port}"
    dashboard_url = f"http://127.0.0.1:{args.dashboard_port}"
    env = {
        **os.environ,
        "AXLEWATCH_DATABASE_URL": paths.database_url,
        "AXLEWATCH_DATA_DIR": str(paths.root),
    }
    stop = threading.Event()

    def on_signal(number: int, frame: FrameType | None) -> None:
        log.info("%s received: stopping the demo", signal.Signals(number).name)
        stop.set()

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    children: list[Child] = []
    try:
        backend = Child("backend", axlewatch_command(*backend_args(args.port)), env)
        children.append(backend)
        if not serving(backend, f"{backend_url}/readyz", stop):
            if stop.is_set():
                return 130
            log.error("the backend did not become ready at %s", backend_url)
            return 1
        before = latest_windows(backend_url, keys["read"]) or {}
        worker = worker_args(backend_url, keys["ingest"], paths.queue, args.fleet, args.fast)
        children.append(Child("worker", axlewatch_command(*worker), env))
        dashboard_args = ["dashboard", "--backend", backend_url, "--api-key", keys["read"]]
        dashboard_args += ["--admin-key", keys["admin"], "--host", "127.0.0.1"]
        dashboard = Child(
            "dashboard",
            axlewatch_command(*dashboard_args, "--port", str(args.dashboard_port)),
            env,
        )
        children.append(dashboard)
        dashboard_up = serving(dashboard, dashboard_url, stop)
        print_banner(backend_url, dashboard_url if dashboard_up else None, keys, paths)
        if not dashboard_up and not stop.is_set():
            log.warning("the dashboard is not running (exit code %s)", dashboard.process.poll())
            children.remove(dashboard)
        return supervise(children, backend_url, keys["read"], before, started, stop)
    finally:
        stop_children(children)
        for number, handler in previous.items():
            signal.signal(number, handler)


def print_banner(
    backend_url: str, dashboard_url: str | None, keys: dict[str, str], paths: DemoPaths
) -> None:
    lines = [
        "",
        "axlewatch demo is running (Ctrl-C stops it)",
        f"  dashboard   {dashboard_url or 'not available'}",
        f"  backend     {backend_url}   (API docs {backend_url}/docs)",
        f"  read key    {keys['read']}",
        f"  admin key   {keys['admin']}",
        f"  ingest key  {keys['ingest']}",
        f"  data        {paths.root}",
        "",
    ]
    print("\n".join(lines), flush=True)


def supervise(
    children: list[Child],
    backend_url: str,
    read_key: str,
    before: dict[str, str],
    started: float,
    stop: threading.Event,
) -> int:
    """Wait for the stop; report the first new diagnosis (``before``: the latest windows kept
    from earlier runs); stop if a child ends on its own."""
    first_seen = False
    worker = next(c for c in children if c.name == "worker")
    while not stop.wait(1.0):
        latest = None if first_seen else latest_windows(backend_url, read_key)
        if latest is not None and any(before.get(box) != t for box, t in latest.items()):
            first_seen = True
            log.info(
                "first diagnosis stored %.1f s after the demo started", time.monotonic() - started
            )
        for child in children:
            if child.running():
                continue
            code = child.process.returncode
            if child is worker and code == 0:
                log.info("the worker finished the fleet's run; backend and dashboard stay up")
                children.remove(worker)
                break
            log.error("%s stopped unexpectedly (exit code %s): stopping the demo", child.name, code)
            return 1
    return 0


def stop_children(children: list[Child]) -> None:
    """Stop the worker first (it flushes), then the dashboard, then the backend."""
    order = {"worker": 0, "dashboard": 1, "backend": 2}
    for child in sorted(children, key=lambda c: order[c.name]):
        timeout = WORKER_STOP_TIMEOUT_S if child.name == "worker" else STOP_TIMEOUT_S
        code = child.stop(timeout)
        log.info("%s stopped (exit code %d)", child.name, code)
