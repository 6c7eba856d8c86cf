"""Real HTTP: many clients at once lose no window and duplicate none; a crash loses no
committed window and leaves no half-written one."""

from __future__ import annotations

import json
import threading
import time
import uuid
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from datetime import timedelta
from pathlib import Path

import httpx
import pytest
from sqlalchemy import func, select

from backend.db import make_engine, make_session_factory
from backend.migrate import upgrade_database
from backend.models import DiagnosisRecord, Window
from backend.security import create_key
from tests.backend.conftest import T0, train_body
from tests.backend.signals import FS_HZ, SPEED_KMH, healthy
from tests.live_backend import BackendProcess

pytestmark = pytest.mark.slow
BOXES = [f"T01-C1-B{b}-A{a}-{s}" for b in (1, 2) for a in (1, 2) for s in "LR"]
DURATION_S = 0.5


@pytest.fixture
def backend(database_url: str, tmp_path: Path) -> Iterator[tuple[BackendProcess, dict[str, str]]]:
    upgrade_database(database_url)
    keys = {role: create_key(database_url, role, role) for role in ("ingest", "admin")}
    server = BackendProcess(database_url, tmp_path).start()
    try:
        response = httpx.post(
            f"{server.url}/api/v1/trains", json=train_body(), headers={"X-API-Key": keys["admin"]}
        )
        assert response.status_code == 201, response.text
        yield server, keys
    finally:
        server.stop()


def send(client: httpx.Client, window_id: str, index: int, binary: bool) -> httpx.Response:
    """Post window ``index`` (a healthy signal) to one of the eight axleboxes."""
    samples = healthy(index, duration_s=DURATION_S).astype("<f4")
    meta = {
        "window_id": window_id,
        "axlebox_id": BOXES[index % len(BOXES)],
        "recorded_at": (T0 + timedelta(seconds=index)).isoformat(),
        "sample_rate_hz": FS_HZ,
        "speed_kmh": SPEED_KMH,
        "unit": "m/s2",
    }
    if binary:
        return client.post(
            "/api/v1/windows",
            params=meta,
            content=samples.tobytes(),
            headers={"Content-Type": "application/octet-stream"},
        )
    return client.post("/api/v1/windows", json={**meta, "samples": samples.tolist()})


def counts(database_url: str) -> dict[str, int]:
    engine = make_engine(database_url, pool_size=1)
    try:
        with make_session_factory(engine)() as session:
            count = select(func.count()).select_from
            out = {
                "windows": session.scalar(count(Window)) or 0,
                "diagnoses": session.scalar(count(DiagnosisRecord)) or 0,
            }
            complete = (
                count(Window)
                .join(DiagnosisRecord, DiagnosisRecord.window_id == Window.id)
                .where(Window.samples.is_not(None), DiagnosisRecord.envelope_hz.is_not(None))
            )
            out["complete"] = session.scalar(complete) or 0
            out["ids"] = set(session.scalars(select(Window.id)))  # type: ignore[assignment]
            return out
    finally:
        engine.dispose()


def test_concurrent_clients_lose_and_duplicate_nothing(
    backend: tuple[BackendProcess, dict[str, str]], database_url: str
) -> None:
    server, keys = backend
    n_clients, per_client = 8, 6
    ids = [[str(uuid.uuid4()) for _ in range(per_client)] for _ in range(n_clients)]
    shared = ids[0][:3]  # also sent by every other client at the same time

    def client_run(c: int) -> list[int]:
        statuses = []
        with httpx.Client(base_url=server.url, headers={"X-API-Key": keys["ingest"]}) as client:
            plan = [(wid, c * per_client + i) for i, wid in enumerate(ids[c])]
            plan += [(wid, i) for i, wid in enumerate(shared)]
            plan += plan[:2]  # retries of windows already sent
            for wid, index in plan:
                statuses.append(send(client, wid, index, binary=(index % 2 == 0)).status_code)
        return statuses

    with ThreadPoolExecutor(n_clients) as pool:
        statuses = [s for result in pool.map(client_run, range(n_clients)) for s in result]
    assert set(statuses) <= {200, 201}, statuses
    unique = {wid for row in ids for wid in row}
    assert statuses.count(201) == len(unique)
    stored = counts(database_url)
    assert stored["ids"] == unique
    for table in ("windows", "diagnoses", "complete"):
        assert stored[table] == len(unique), table


def send_batch(client: httpx.Client, windows: list[tuple[str, int]]) -> list[int]:
    """Post windows (id, index) as one binary batch; the per-window status codes."""
    metas, blobs = [], []
    for window_id, index in windows:
        samples = healthy(index, duration_s=DURATION_S).astype("<f4")
        metas.append(
            {
                "window_id": window_id,
                "axlebox_id": BOXES[index % len(BOXES)],
                "recorded_at": (T0 + timedelta(seconds=index)).isoformat(),
                "sample_rate_hz": FS_HZ,
                "speed_kmh": SPEED_KMH,
                "n_samples": samples.size,
            }
        )
        blobs.append(samples.tobytes())
    header = json.dumps({"windows": metas}).encode()
    response = client.post(
        "/api/v1/windows/batch",
        content=len(header).to_bytes(4, "little") + header + b"".join(blobs),
        headers={"Content-Type": "application/octet-stream"},
    )
    assert response.status_code == 200, response.text
    return [r["status_code"] for r in response.json()["results"]]


def test_concurrent_batches_lose_duplicate_and_deadlock_nothing(
    backend: tuple[BackendProcess, dict[str, str]], database_url: str
) -> None:
    """Overlapping batches from many clients at once, each spanning all eight axleboxes in
    its own order (the health rows are locked in one order whatever the request's), some
    windows in every client's batches, and whole batches retried."""
    server, keys = backend
    n_clients, per_client = 6, 8
    ids = [[str(uuid.uuid4()) for _ in range(per_client)] for _ in range(n_clients)]
    shared = [(str(uuid.uuid4()), 100 + i) for i in range(2)]  # in every client's batch

    def client_run(c: int) -> list[int]:
        own = [(wid, c * per_client + i) for i, wid in enumerate(ids[c])]
        if c % 2:
            own.reverse()
        with httpx.Client(
            base_url=server.url, headers={"X-API-Key": keys["ingest"]}, timeout=60
        ) as client:
            statuses = send_batch(client, own[:4] + shared)
            statuses += send_batch(client, own[4:])
            statuses += send_batch(client, own[:4])  # a retried batch
        return statuses

    with ThreadPoolExecutor(n_clients) as pool:
        statuses = [s for result in pool.map(client_run, range(n_clients)) for s in result]
    assert set(statuses) <= {200, 201}, statuses
    unique = {wid for row in ids for wid in row} | {wid for wid, _ in shared}
    assert statuses.count(201) == len(unique)
    stored = counts(database_url)
    assert stored["ids"] == unique
    for table in ("windows", "diagnoses", "complete"):
        assert stored[table] == len(unique), table


def test_a_crash_mid_ingestion_loses_no_committed_window(
    backend: tuple[BackendProcess, dict[str, str]], database_url: str
) -> None:
    server, keys = backend
    acknowledged: set[str] = set()
    attempted: dict[str, int] = {}
    lock = threading.Lock()
    stop = threading.Event()

    def client_run(c: int) -> None:
        with httpx.Client(
            base_url=server.url, headers={"X-API-Key": keys["ingest"]}, timeout=30
        ) as client:
            i = 0
            while not stop.is_set():
                wid, index = str(uuid.uuid4()), 1000 * c + i
                with lock:
                    attempted[wid] = index
                try:
                    response = send(client, wid, index, binary=True)
                except httpx.TransportError:
                    return
                if response.status_code == 201:
                    with lock:
                        acknowledged.add(wid)
                i += 1

    threads = [threading.Thread(target=client_run, args=(c,)) for c in range(4)]
    for t in threads:
        t.start()
    deadline = time.monotonic() + 20
    while len(acknowledged) < 12 and time.monotonic() < deadline:
        time.sleep(0.05)
    server.kill()
    stop.set()
    for t in threads:
        t.join(timeout=30)
    assert len(acknowledged) >= 12

    stored = counts(database_url)
    assert acknowledged <= stored["ids"], "a window answered 201 was lost"
    assert stored["complete"] == stored["windows"] == stored["diagnoses"], "half-written window"

    server.start()
    with httpx.Client(base_url=server.url, headers={"X-API-Key": keys["ingest"]}) as client:
        for wid, index in attempted.items():
            status = send(client, wid, index, binary=True).status_code
            assert status == (200 if wid in stored["ids"] else 201)
    final = counts(database_url)
    assert final["ids"] == set(attempted) and final["complete"] == len(attempted)
