"""Delivery against a real backend on loopback: exactly once, in order, through an outage.

The windows here are Gaussian noise written straight into the queue, so these tests check
the delivery alone (HTTP, retries, the disk queue); the simulated ones are in test_run.py.
"""

from __future__ import annotations

import threading
import time
import uuid
from pathlib import Path

import numpy as np
import pytest

from simulator.worker.assets import train_body
from simulator.worker.delivery import BackendClient, Outcome, RetryPolicy
from simulator.worker.disk_queue import DiskQueue, SensorWindow
from simulator.worker.fleet import Fleet, parse_fleet
from simulator.worker.progress import DeliveryStats
from simulator.worker.runner import FatalError, register_fleet
from simulator.worker.sender import StopSignal, deliver
from tests.live_backend import free_port

from .conftest import LiveBackend

FAST_RETRY = RetryPolicy(base_s=0.05, max_s=0.2, timeout_s=10.0)


def one_train_fleet(train_id: str) -> Fleet:
    return parse_fleet(
        {
            "name": "F1",
            "duration_s": 60,
            "route": [{"accelerate_to_kmh": 300}],
            "trains": [{"id": train_id}],
        }
    )


def noise_windows(
    n: int, due_at: float = 0.0, axlebox: str = "T01-C1-B1-A1-L"
) -> list[SensorWindow]:
    rng = np.random.default_rng(n)
    return [
        SensorWindow(
            window_id=str(uuid.uuid4()),
            axlebox_id=axlebox,
            recorded_at=f"2026-12-12T06:{i // 60:02d}:{i % 60:02d}.000000Z",
            sample_rate_hz=25_600.0,
            speed_kmh=300.0,
            due_at=due_at,
            run_t_s=float(i),
            samples=rng.standard_normal(12_800).astype(np.float32),
        )
        for i in range(n)
    ]


def registered_client(backend: LiveBackend, signals: StopSignal, train_id: str) -> BackendClient:
    client = BackendClient(backend.url, backend.keys["ingest"], signals.abort, FAST_RETRY)
    register_fleet(client, one_train_fleet(train_id))
    return client


def fill(path: Path, windows: list[SensorWindow]) -> DiskQueue:
    queue = DiskQueue(path, max_windows=100)
    for window in windows:
        queue.put(window)
    return queue


def test_every_window_is_stored_once_in_order_and_resends_are_idempotent(
    shared_backend: LiveBackend, tmp_path: Path
) -> None:
    signals, stats = StopSignal(), DeliveryStats()
    client = registered_client(shared_backend, signals, "T01")
    windows = noise_windows(5, axlebox="T01-C1-B1-A1-L")
    queue = fill(tmp_path / "q", windows)
    deliver(queue, client, stats, signals, production_done=lambda: True)
    assert (stats.sent, stats.failed, stats.duplicates, len(queue)) == (5, 0, 0, 0)
    assert shared_backend.window_ids("T01-C1-B1-A1-L") == [w.window_id for w in windows]
    assert client.post_window(windows[2]) is Outcome.DUPLICATE
    assert len(shared_backend.window_ids("T01-C1-B1-A1-L")) == 5
    fleet = one_train_fleet("T01")
    assert client.ensure("/api/v1/trains", train_body(fleet, fleet.trains[0])) == 200
    client.close()


def test_backend_down_then_back_loses_nothing_and_keeps_the_order(
    shared_backend: LiveBackend, tmp_path: Path
) -> None:
    signals, stats = StopSignal(), DeliveryStats()
    client = registered_client(shared_backend, signals, "T02")
    client.on_retry = lambda reason: stats.add("retries")
    shared_backend.stop()
    windows = noise_windows(4, axlebox="T02-C1-B1-A1-L")
    queue = fill(tmp_path / "q", windows)
    sender = threading.Thread(target=deliver, args=(queue, client, stats, signals, lambda: True))
    sender.start()
    deadline = time.monotonic() + 10
    while stats.retries < 3 and time.monotonic() < deadline:
        time.sleep(0.05)
    assert stats.retries >= 3 and len(queue) == 4 and stats.sent == 0  # waiting, nothing lost
    shared_backend.start()
    sender.join(60)
    assert not sender.is_alive()
    assert (stats.sent, len(queue)) == (4, 0)
    assert shared_backend.window_ids("T02-C1-B1-A1-L") == [w.window_id for w in windows]
    client.close()


def test_a_refused_window_is_set_aside_and_the_others_delivered(
    shared_backend: LiveBackend, tmp_path: Path
) -> None:
    signals, stats = StopSignal(), DeliveryStats()
    client = registered_client(shared_backend, signals, "T03")
    good = noise_windows(2, axlebox="T03-C1-B1-A1-L")
    unknown = noise_windows(1, axlebox="T99-C1-B1-A1-L")
    queue = fill(tmp_path / "q", [good[0], *unknown, good[1]])
    deliver(queue, client, stats, signals, production_done=lambda: True)
    assert (stats.sent, stats.failed) == (2, 1)
    assert [p.name for p in (tmp_path / "q" / "failed").iterdir()] == ["000000000001.window"]
    assert shared_backend.window_ids("T03-C1-B1-A1-L") == [w.window_id for w in good]
    client.close()


def test_a_stop_sends_what_is_due_and_discards_what_was_simulated_ahead(
    shared_backend: LiveBackend, tmp_path: Path
) -> None:
    signals, stats = StopSignal(), DeliveryStats()
    client = registered_client(shared_backend, signals, "T04")
    due = noise_windows(2, time.time() - 1.0, "T04-C1-B1-A1-L")
    ahead = noise_windows(2, time.time() + 3600.0, "T04-C1-B1-A1-L")
    queue = fill(tmp_path / "q", [*due, *ahead])
    signals.request_stop()
    deliver(queue, client, stats, signals, production_done=lambda: True)
    assert (stats.sent, stats.discarded, len(queue)) == (2, 2, 0)
    assert shared_backend.window_ids("T04-C1-B1-A1-L") == [w.window_id for w in due]
    client.close()


def test_abort_while_the_backend_is_unreachable_keeps_the_queue(tmp_path: Path) -> None:
    signals, stats = StopSignal(), DeliveryStats()
    nobody = f"http://127.0.0.1:{free_port()}"  # nothing listens there
    client = BackendClient(nobody, "axw_000000000000_key", signals.abort, FAST_RETRY)
    client.on_retry = lambda reason: stats.add("retries")
    queue = fill(tmp_path / "q", noise_windows(3, axlebox="T05-C1-B1-A1-L"))
    threading.Timer(0.5, signals.abort.set).start()
    deliver(queue, client, stats, signals, production_done=lambda: True)
    assert (stats.sent, len(queue)) == (0, 3) and stats.retries >= 2
    client.close()


def test_a_key_the_backend_refuses_stops_the_registration_with_the_reason(
    shared_backend: LiveBackend,
) -> None:
    signals = StopSignal()
    client = BackendClient(shared_backend.url, "axw_000000000000_wrong", signals.abort, FAST_RETRY)
    with pytest.raises(FatalError, match="HTTP 401"):
        register_fleet(client, one_train_fleet("T06"))
    read_only = BackendClient(shared_backend.url, shared_backend.keys["read"], signals.abort)
    with pytest.raises(FatalError, match="HTTP 403"):
        register_fleet(read_only, one_train_fleet("T06"))
    client.close()
    read_only.close()


def test_windows_due_together_go_in_one_batch_request(
    shared_backend: LiveBackend, tmp_path: Path
) -> None:
    """The car's 8 axleboxes come due at the same instant: one request carries them all."""
    signals, stats = StopSignal(), DeliveryStats()
    client = registered_client(shared_backend, signals, "T05")
    requests: list[str] = []
    client.http.event_hooks["request"].append(lambda request: requests.append(request.url.path))
    boxes = [f"T05-C1-B{b}-A{a}-{s}" for b in (1, 2) for a in (1, 2) for s in "LR"]
    windows = [noise_windows(1, axlebox=box)[0] for box in boxes]
    queue = fill(tmp_path / "q", windows)
    deliver(queue, client, stats, signals, production_done=lambda: True)
    assert (stats.sent, stats.failed, len(queue)) == (8, 0, 0)
    assert requests == ["/api/v1/windows/batch"]
    for box, window in zip(boxes, windows, strict=True):
        assert shared_backend.window_ids(box) == [window.window_id]
    client.close()
