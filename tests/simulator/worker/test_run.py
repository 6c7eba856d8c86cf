"""``axlewatch worker`` end to end: the real simulator, a real backend on loopback, --fast.

Each run is a subprocess, as in production; the counts come from the backend's API and
from the worker's last progress line.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from collections.abc import Iterator, Sequence
from datetime import datetime
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import pytest
import tomli_w

from .conftest import LiveBackend

PROGRESS = re.compile(r"simulated (\d+) windows .* \| sent (\d+) \| queued (\d+) \| failed (\d+)")
AXLEBOXES = [f"C1-B{b}-A{a}-{s}" for b in (1, 2) for a in (1, 2) for s in "LR"]


def fleet_file(
    tmp_path: Path,
    duration_s: float,
    defects: Sequence[dict[str, Any]] = (),
    window_s: float = 0.25,
) -> Path:
    """One train of one car at 300 km/h (reached in 1.7 s), a window every second from
    t = 2 s (the first one at 300 km/h)."""
    fleet = {
        "name": "test",
        "duration_s": duration_s,
        "sensor": {"window_s": window_s, "period_s": 1.0, "min_speed_kmh": 280},
        "route": [{"accelerate_to_kmh": 300, "accel_m_s2": 50.0}, {"cruise_s": 3600}],
        "trains": [{"id": "T01", "defects": list(defects)}],
    }
    path = tmp_path / "fleet.toml"
    path.write_text(tomli_w.dumps(fleet))
    return path


class WorkerProcess:
    """``axlewatch worker --fast`` against ``backend``, its log in a file; a worker still
    running when its test ends (a failed assertion) is killed by ``no_worker_outlives``."""

    started: ClassVar[list[WorkerProcess]] = []

    def __init__(self, backend: LiveBackend, fleet: Path, tmp_path: Path, *extra: str) -> None:
        self.log_path = tmp_path / f"worker-{time.monotonic_ns()}.log"
        command = [sys.executable, "-m", "axlewatch", "worker", "--fast", "--progress-s", "1"]
        command += ["--backend", backend.url, "--api-key", backend.keys["ingest"]]
        command += ["--queue-dir", str(tmp_path / "queue"), "--retry-max-s", "1", *extra]
        env = {**os.environ, "AXLEWATCH_DATA_DIR": str(tmp_path / "worker-data")}
        with self.log_path.open("wb") as log:
            self.process = subprocess.Popen([*command, str(fleet)], stderr=log, env=env)
        WorkerProcess.started.append(self)

    def wait(self, timeout_s: float = 120.0) -> int:
        return self.process.wait(timeout_s)

    @property
    def log(self) -> str:
        return self.log_path.read_text()

    def counts(self) -> dict[str, int]:
        """The last progress line: simulated, sent, queued, failed."""
        last = PROGRESS.findall(self.log)[-1]
        return dict(zip(("simulated", "sent", "queued", "failed"), map(int, last), strict=True))


@pytest.fixture(autouse=True)
def no_worker_outlives() -> Iterator[None]:
    yield
    while WorkerProcess.started:
        process = WorkerProcess.started.pop().process
        if process.poll() is None:
            process.kill()
            process.wait(10)


def wait_for_windows(backend: LiveBackend, worker: WorkerProcess, n: int) -> None:
    """Until the backend holds ``n`` windows; the limit covers a cold kernel compile on two
    loaded cores (measured up to 175 s)."""
    deadline = time.monotonic() + 300
    while len(backend.all_window_ids()) < n:
        assert worker.process.poll() is None, worker.log
        assert time.monotonic() < deadline, worker.log
        time.sleep(0.2)


@pytest.mark.slow
def test_a_run_registers_its_assets_and_delivers_every_window_once_through_an_outage(
    live_backend: LiveBackend, tmp_path: Path
) -> None:
    # 10 windows per axlebox: after the first 8 are stored the worker still has 9 per box
    # to simulate (about 2 s of CPU at 1x real time), so the outage falls mid-run; with 5
    # per box a faster kernel sent them all before the backend had stopped
    worker = WorkerProcess(live_backend, fleet_file(tmp_path, duration_s=12.0), tmp_path)
    wait_for_windows(live_backend, worker, 8)
    live_backend.stop()
    time.sleep(3.0)  # the simulation goes on, the windows wait on disk
    live_backend.start()
    assert worker.wait() == 0, worker.log
    assert "retrying" in worker.log
    train = live_backend.get("/api/v1/trains/T01")
    boxes = [
        box["id"]
        for car in train["cars"]
        for bogie in car["bogies"]
        for wheelset in bogie["wheelsets"]
        for box in wheelset["axleboxes"]
    ]
    assert sorted(boxes) == sorted(f"T01-{b}" for b in AXLEBOXES)
    # windows start at t = 2, 3, ... 11 s: ten per axlebox
    per_box = {box: live_backend.window_ids(box) for box in boxes}
    assert all(len(ids) == 10 for ids in per_box.values()), per_box
    every = [w for ids in per_box.values() for w in ids]
    assert len(set(every)) == len(every) == 80
    assert worker.counts() == {"simulated": 80, "sent": 80, "queued": 0, "failed": 0}
    windows = live_backend.get("/api/v1/axleboxes/T01-C1-B2-A1-R/windows")["items"]
    assert all(abs(w["speed_kmh"] - 300.0) < 0.5 for w in windows)
    starts = [datetime.fromisoformat(w["recorded_at"]).timestamp() for w in windows]
    assert np.allclose(np.diff(starts), 1.0)  # one window every period_s, in order
    detail = live_backend.get(f"/api/v1/windows/{windows[0]['window_id']}")
    assert (detail["sample_rate_hz"], detail["n_samples"]) == (25600, 6400)


@pytest.mark.slow
def test_sigterm_mid_run_loses_nothing(live_backend: LiveBackend, tmp_path: Path) -> None:
    fleet = fleet_file(tmp_path, duration_s=60.0)
    worker = WorkerProcess(live_backend, fleet, tmp_path)
    wait_for_windows(live_backend, worker, 8)
    worker.process.send_signal(signal.SIGTERM)
    assert worker.wait() == 130, worker.log
    counts = worker.counts()
    assert counts["simulated"] < 58 * 8  # stopped mid-run
    assert counts["sent"] + counts["queued"] == counts["simulated"]
    drain = WorkerProcess(live_backend, fleet, tmp_path, "--drain")
    assert drain.wait() == 0, drain.log
    ids = live_backend.all_window_ids()
    assert len(ids) == len(set(ids)) == counts["simulated"]


@pytest.mark.slow
def test_defective_axleboxes_end_in_alarm_with_their_fault_and_the_others_stay_ok(
    live_backend: LiveBackend, tmp_path: Path
) -> None:
    defects = [
        {"axlebox": "C1-B1-A1-L", "race": "outer", "width_mm": 1.5},
        {"axlebox": "C1-B2-A2-R", "race": "inner", "width_mm": 1.5},
    ]
    # 1 s windows (as the demo's): a quarter of a second is too short for a sure diagnosis
    worker = WorkerProcess(live_backend, fleet_file(tmp_path, 5.0, defects, 1.0), tmp_path)
    assert worker.wait() == 0, worker.log
    summary = live_backend.get("/api/v1/fleet/summary", train_id="T01")["items"]
    state = {item["axlebox_id"]: (item["state"], item["open_alarm_faults"]) for item in summary}
    assert state.pop("T01-C1-B1-A1-L") == ("alarm", ["outer"])
    assert state.pop("T01-C1-B2-A2-R") == ("alarm", ["inner"])
    assert all(s == ("ok", []) for s in state.values()), state


@pytest.mark.slow
def test_windows_of_a_train_accelerating_from_rest_carry_their_end_speed_and_are_order_tracked(
    live_backend: LiveBackend, tmp_path: Path
) -> None:
    """From rest at 1 m/s² to 150 km/h (reached at 41.7 s), then cruising; a 0.5 s window
    every 2 s from the first whose mid-window speed reaches 115 km/h (t = 32 s: 5.5 shaft
    revolutions, the backend needs 5)."""
    fleet = {
        "name": "ramp",
        "duration_s": 44.5,
        "sensor": {"window_s": 0.5, "period_s": 2.0, "min_speed_kmh": 115},
        "route": [{"accelerate_to_kmh": 150, "accel_m_s2": 1.0}, {"cruise_s": 3600}],
        "trains": [{"id": "T01"}],
    }
    path = tmp_path / "fleet.toml"
    path.write_text(tomli_w.dumps(fleet))
    worker = WorkerProcess(live_backend, path, tmp_path)
    assert worker.wait() == 0, worker.log
    assert worker.counts()["failed"] == 0, worker.log
    items = live_backend.get("/api/v1/axleboxes/T01-C1-B1-A2-R/windows")["items"]
    items.sort(key=lambda w: w["recorded_at"])
    details = [live_backend.get(f"/api/v1/windows/{w['window_id']}") for w in items]
    assert len(details) == 7  # t = 32, 34 ... 44 s
    for t0, detail in zip(range(32, 42, 2), details[:5], strict=True):  # accelerating
        assert detail["speed_kmh"] == pytest.approx(3.6 * t0)
        assert detail["speed_end_kmh"] == pytest.approx(3.6 * (t0 + 0.5))
        ratio = detail["shaft_end_hz"] / detail["shaft_hz"]
        assert ratio == pytest.approx((t0 + 0.5) / t0)
        assert detail["diagnosis"]["order_tracked"] is True
    for detail in details[5:]:  # cruising at 150 km/h
        assert detail["speed_kmh"] == pytest.approx(150.0)
        assert detail["speed_end_kmh"] is None and detail["shaft_end_hz"] is None
        assert detail["diagnosis"]["order_tracked"] is False
