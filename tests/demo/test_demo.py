"""``axlewatch demo``: one command brings up backend, worker and dashboard; Ctrl-C/SIGTERM
stops them all; a restart keeps the keys and the data; ``--reset`` forgets only its files.

Runs the demo with ``--fast`` so the windows come at once rather than in real time.
"""

from __future__ import annotations

import json
import os
import re
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest

from axlewatch.cli.demo import DemoPaths

FIRST_DIAGNOSIS = re.compile(r"first diagnosis stored ([\d.]+) s after the demo started")


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


class Demo:
    def __init__(self, data_dir: Path, log_dir: Path, *extra: str) -> None:
        self.port, self.dashboard_port = free_port(), free_port()
        self.backend = f"http://127.0.0.1:{self.port}"
        self.out, self.err = log_dir / "demo.out", log_dir / "demo.err"
        command = [sys.executable, "-m", "axlewatch", "demo", "--fast", "--data-dir", str(data_dir)]
        command += ["--port", str(self.port), "--dashboard-port", str(self.dashboard_port), *extra]
        with self.out.open("wb") as out, self.err.open("wb") as err:
            self.process = subprocess.Popen(command, stdout=out, stderr=err, env=dict(os.environ))

    def logs(self) -> str:
        return self.out.read_text() + self.err.read_text()

    def wait_for(self, pattern: str | re.Pattern[str], timeout_s: float = 120.0) -> re.Match[str]:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            match = re.search(pattern, self.logs())
            if match:
                return match
            assert self.process.poll() is None, self.logs()
            time.sleep(0.2)
        raise AssertionError(f"no {pattern!r} within {timeout_s} s:\n{self.logs()}")

    def stop(self) -> int:
        self.process.send_signal(signal.SIGTERM)
        return self.process.wait(90)

    def get(self, path: str, key: str) -> httpx.Response:
        return httpx.get(f"{self.backend}{path}", headers={"X-API-Key": key}, timeout=10)


def answers(url: str) -> bool:
    try:
        httpx.get(url, timeout=2)
        return True
    except httpx.HTTPError:
        return False


@pytest.mark.slow
def test_demo_runs_everything_stops_cleanly_and_keeps_its_data(tmp_path: Path) -> None:
    data_dir = tmp_path / "demo-data"
    demo = Demo(data_dir, tmp_path)
    demo.wait_for("axlewatch demo is running")
    keys = json.loads((data_dir / "demo-keys.json").read_text())
    assert set(keys) == {"ingest", "read", "admin"}
    assert keys["read"] in demo.out.read_text()
    assert f"http://127.0.0.1:{demo.dashboard_port}" in demo.out.read_text()
    assert httpx.get(f"http://127.0.0.1:{demo.dashboard_port}/", timeout=10).status_code == 200
    seconds = float(demo.wait_for(FIRST_DIAGNOSIS).group(1))
    assert seconds < 120
    trains = demo.get("/api/v1/trains", keys["read"]).json()["items"]
    assert sorted(t["id"] for t in trains) == ["D01", "D02"]
    assert demo.stop() == 0, demo.logs()
    assert "worker stopped (exit code 130)" in demo.logs()
    assert not answers(f"{demo.backend}/healthz")
    assert not answers(f"http://127.0.0.1:{demo.dashboard_port}/")

    again = Demo(data_dir, tmp_path)
    again.wait_for("axlewatch demo is running")
    assert json.loads((data_dir / "demo-keys.json").read_text()) == keys
    summary = again.get("/api/v1/fleet/summary", keys["read"])
    assert summary.status_code == 200, again.logs()
    diagnosed = [item for item in summary.json()["items"] if item["last_window_at"]]
    assert diagnosed, "the first run's diagnoses did not survive the restart\n" + again.logs()
    assert again.stop() == 0, again.logs()


def test_reset_deletes_only_the_demo_files(tmp_path: Path) -> None:
    paths = DemoPaths(tmp_path)
    for name in ("axlewatch.db", "axlewatch.db-wal", "demo-keys.json", "notes.txt"):
        (tmp_path / name).write_text("x")
    (paths.queue / "D01-C1").mkdir(parents=True)
    (paths.queue / "D01-C1" / "000000000000.window").write_bytes(b"{}\n")
    paths.reset()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]
