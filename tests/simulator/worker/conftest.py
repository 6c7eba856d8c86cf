"""A real backend on loopback for the worker's tests: ``axlewatch serve`` in a subprocess
on a free port and a temporary SQLite file, with keys of every role. It can be stopped and
started again on the same port and database (the "backend down for a while" tests)."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest

STARTUP_TIMEOUT_S = 60.0
PENDING_EXIT_CODE = 3  # axlewatch/cli/pending.py: the subcommand is not built yet


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


class LiveBackend:
    """``axlewatch serve`` on 127.0.0.1:``port`` with the database at ``database_url``."""

    def __init__(self, tmp_path: Path, **settings: str) -> None:
        from backend.security import create_key

        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.database_url = f"sqlite:///{tmp_path / 'backend.db'}"
        self.log_path = tmp_path / "backend.log"
        self.env = {
            **os.environ,
            "AXLEWATCH_DATABASE_URL": self.database_url,
            "AXLEWATCH_DATA_DIR": str(tmp_path / "backend-data"),
            **{f"AXLEWATCH_{k.upper()}": v for k, v in settings.items()},
        }
        self.keys = {role: create_key(self.database_url, role, role) for role in ("ingest", "read")}
        self.process: subprocess.Popen[bytes] | None = None

    def start(self) -> None:
        command = [sys.executable, "-m", "axlewatch", "-q", "serve"]
        command += ["--host", "127.0.0.1", "--port", str(self.port)]
        with self.log_path.open("ab") as log:
            self.process = subprocess.Popen(command, env=self.env, stdout=log, stderr=log)
        deadline = time.monotonic() + STARTUP_TIMEOUT_S
        while time.monotonic() < deadline:
            code = self.process.poll()
            if code == PENDING_EXIT_CODE:
                pytest.skip("`axlewatch serve` is not available yet (issue #6)")
            if code is not None:
                raise RuntimeError(f"backend exited with {code}: {self.log_path.read_text()}")
            try:
                if httpx.get(f"{self.url}/readyz", timeout=1.0).status_code == 200:
                    return
            except httpx.HTTPError:
                pass
            time.sleep(0.1)
        raise RuntimeError(f"backend not ready after {STARTUP_TIMEOUT_S} s")

    def stop(self) -> None:
        if self.process and self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(15)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()

    def get(self, path: str, **params: Any) -> Any:
        response = httpx.get(
            f"{self.url}{path}", params=params, headers={"X-API-Key": self.keys["read"]}, timeout=30
        )
        response.raise_for_status()
        return response.json()

    def window_ids(self, axlebox_id: str) -> list[str]:
        """Every stored window id of an axlebox, oldest first (all pages)."""
        ids: list[str] = []
        cursor = None
        while True:
            params: dict[str, Any] = {"limit": 1000, **({"cursor": cursor} if cursor else {})}
            page = self.get(f"/api/v1/axleboxes/{axlebox_id}/windows", **params)
            ids += [item["window_id"] for item in page["items"]]
            cursor = page.get("next_cursor")
            if not cursor:
                return ids

    def all_window_ids(self) -> list[str]:
        """Every stored window id over every axlebox of the backend."""
        boxes = self.get("/api/v1/axleboxes")["items"]
        return [w for box in boxes for w in self.window_ids(box["id"])]


def running_backend(folder: Path) -> Iterator[LiveBackend]:
    backend = LiveBackend(
        folder, baseline_windows="3", health_consecutive="2", health_m="2", health_k="3"
    )
    backend.start()
    yield backend
    backend.stop()


@pytest.fixture
def live_backend(tmp_path: Path) -> Iterator[LiveBackend]:
    """A running backend of its own (baseline of 3 windows, alarms after 2 of 3)."""
    yield from running_backend(tmp_path)


@pytest.fixture(scope="module")
def shared_backend(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveBackend]:
    """One running backend for a whole module; tests that stop it start it again."""
    yield from running_backend(tmp_path_factory.mktemp("backend"))
