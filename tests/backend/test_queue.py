"""Queue mode (``AXLEWATCH_PROCESSING=queue``) against the real Redis and database: the API
stores and queues, workers diagnose; health comes out as in inline mode whatever the order in
which windows are diagnosed, none is lost or diagnosed twice."""

from __future__ import annotations

import json
import random
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from fastapi import FastAPI
from fastapi.testclient import TestClient
from sqlalchemy import func, select

from backend.app import create_app
from backend.db import transaction
from backend.migrate import upgrade_database
from backend.models import Alarm, AxleboxHealth, BearingInstallation, DiagnosisRecord, QueuedWindow
from backend.security import create_api_key
from backend.services import processor
from backend.services.ingestion import Limits, WindowData, ingest_window, parse_json_window
from backend.services.processor import QueueWorker, WorkerOptions
from backend.services.queued import diagnose_stored_window, store_queued_window
from backend.services.stream import WindowStream
from tests.backend.conftest import headers, make_settings, train_body, window_json
from tests.backend.queue_helpers import TEST_REDIS_URL, stream  # noqa: F401  (fixture)
from tests.backend.signals import healthy, outer_race_fault
from tests.backend.test_server_timing import timings_of

WINDOWS = "/api/v1/windows"
BOX = "T01-C1-B1-A1-L"


@pytest.fixture
def queue_app(database_url: str, clean_env: Path, stream: WindowStream) -> Iterator[FastAPI]:  # noqa: F811
    upgrade_database(database_url)
    settings = make_settings(
        database_url,
        clean_env,
        processing="queue",
        redis_url=TEST_REDIS_URL,
        queue_stream=stream.stream,
        queue_group=stream.group,
    )
    application = create_app(settings)
    yield application
    application.state.engine.dispose()


@pytest.fixture
def queue_client(queue_app: FastAPI) -> Iterator[TestClient]:
    with TestClient(queue_app) as test_client:
        yield test_client


@pytest.fixture
def queue_keys(queue_app: FastAPI) -> dict[str, str]:
    with transaction(queue_app.state.sessions) as session:
        return {r: create_api_key(session, r, f"q-{r}")[1] for r in ("ingest", "read", "admin")}


@pytest.fixture
def queue_train(queue_client: TestClient, queue_keys: dict[str, str]) -> None:
    response = queue_client.post(
        "/api/v1/trains", json=train_body(), headers=headers(queue_keys["admin"])
    )
    assert response.status_code == 201, response.text


def worker_of(app: FastAPI, stream: WindowStream, **options: Any) -> QueueWorker:  # noqa: F811
    return QueueWorker(
        app.state.sessions,
        stream,
        app.state.health_policy,
        WorkerOptions(consumer=options.pop("consumer", "w1"), block_ms=50, **options),
    )


def drain(worker: QueueWorker, rounds: int = 50) -> None:
    """Run worker rounds until the stream is empty."""
    worker.stream.ensure_group()
    for _ in range(rounds):
        worker.process(worker.next_messages())
        if worker.stream.stats().length == 0:
            return
    raise AssertionError("stream not drained")


def data_of(body: dict[str, Any]) -> WindowData:
    return parse_json_window(json.dumps(body).encode(), Limits())


def test_a_batch_is_queued_per_window_and_diagnosed_by_the_workers(
    queue_app: FastAPI,
    queue_client: TestClient,
    queue_keys: dict[str, str],
    queue_train: None,
    stream: WindowStream,  # noqa: F811
) -> None:
    boxes = ("T01-C1-B1-A1-L", "T01-C1-B1-A1-R", "T09-C1-B1-A1-L")
    body = {"windows": [window_json(healthy(i), axlebox_id=box) for i, box in enumerate(boxes)]}
    ingest = headers(queue_keys["ingest"])
    first = queue_client.post(f"{WINDOWS}/batch", json=body, headers=ingest)
    assert first.status_code == 200, first.text
    results = first.json()["results"]
    assert [r["status_code"] for r in results] == [202, 202, 404]
    assert [r["window"]["status"] for r in results[:2]] == ["queued", "queued"]
    assert stream.stats().length == 2
    drain(worker_of(queue_app, stream))
    again = queue_client.post(f"{WINDOWS}/batch", json=body, headers=ingest).json()["results"]
    assert [r["status_code"] for r in again] == [200, 200, 404]
    assert [r["window"]["status"] for r in again[:2]] == ["ok", "ok"]
    with queue_app.state.sessions() as session:
        assert session.scalar(select(func.count()).select_from(DiagnosisRecord)) == 2


def test_post_queues_and_a_worker_diagnoses_once(
    queue_app: FastAPI,
    queue_client: TestClient,
    queue_keys: dict[str, str],
    queue_train: None,
    stream: WindowStream,  # noqa: F811
) -> None:
    body = window_json(healthy(1))
    ingest, read = headers(queue_keys["ingest"]), headers(queue_keys["read"])
    first = queue_client.post(WINDOWS, json=body, headers=ingest)
    assert first.status_code == 202, first.text
    assert first.json()["status"] == "queued" and first.json()["error"] is None
    assert timings_of(first.headers["Server-Timing"])["detect"] == 0  # the workers diagnose
    again = queue_client.post(WINDOWS, json=body, headers=ingest)
    assert again.status_code == 200 and again.json()["status"] == "queued"
    status = queue_client.get("/api/v1/queue", headers=read).json()
    assert status["processing"] == "queue" and status["length"] == 1 and status["lag"] == 1
    assert status["queued"] == 1 and status["pending"] == 0
    assert queue_client.get("/readyz").status_code == 200

    drain(worker_of(queue_app, stream))
    done = queue_client.post(WINDOWS, json=body, headers=ingest)
    assert done.status_code == 200 and done.json()["status"] == "ok"
    assert done.json()["health"] == "ok"
    status = queue_client.get("/api/v1/queue", headers=read).json()
    assert (status["length"], status["pending"], status["queued"], status["diagnosed"]) == (
        0,
        0,
        0,
        0,
    )
    conflict = queue_client.post(
        WINDOWS, json={**body, "axlebox_id": "T01-C1-B1-A1-R"}, headers=ingest
    )
    assert conflict.status_code == 409
    with queue_app.state.sessions() as session:
        assert session.scalar(select(func.count()).select_from(DiagnosisRecord)) == 1


def health_summary(session: Any, box: str) -> dict[str, Any]:
    """What must not depend on the processing mode or order (ids aside)."""
    health = session.get(AxleboxHealth, box)
    bearing = session.scalar(
        select(BearingInstallation).where(
            BearingInstallation.axlebox_id == box, BearingInstallation.removed_at.is_(None)
        )
    )
    alarms = session.scalars(select(Alarm).where(Alarm.axlebox_id == box).order_by(Alarm.id))
    return {
        "state": health.state,
        "warning": health.warning_active,
        "last_status": health.last_status,
        "recent": [v[2:] for v in health.recent],
        "baseline_n": bearing.baseline_n,
        "alarms": [(a.fault, a.state, a.n_windows) for a in alarms],
    }


def test_any_diagnosis_order_gives_the_health_of_inline_mode(
    queue_app: FastAPI,
    queue_train: None,
) -> None:
    """Healthy, then faulty (raises), then healthy (clears) windows, some recorded out of
    order: diagnosed in a shuffled order, the queue gives inline's alarms and health."""
    signals = [healthy(i) for i in range(4)] + [outer_race_fault(10 + i) for i in range(5)]
    signals += [healthy(20 + i) for i in range(5)]
    minutes = list(range(len(signals)))
    minutes[2], minutes[3] = minutes[3], minutes[2]  # a late window
    sessions, policy = queue_app.state.sessions, queue_app.state.health_policy
    inline_box, queue_box = "T01-C1-B1-A1-L", "T01-C1-B1-A1-R"
    for x, minute in zip(signals, minutes, strict=True):
        ingest_window(sessions, data_of(window_json(x, inline_box, minute)), policy)
    ids = [
        store_queued_window(sessions, data_of(window_json(x, queue_box, minute)))[0]["window_id"]
        for x, minute in zip(signals, minutes, strict=True)
    ]
    random.Random(7).shuffle(ids)
    for window_id in ids:
        diagnose_stored_window(sessions, window_id, policy)
    with sessions() as session:
        inline, queued = health_summary(session, inline_box), health_summary(session, queue_box)
        assert session.scalar(select(func.count()).select_from(QueuedWindow)) == 0
    assert inline["alarms"] == [("outer", "cleared", 5)]
    assert queued == inline


def test_racing_workers_diagnose_a_window_once(queue_app: FastAPI, queue_train: None) -> None:
    sessions, policy = queue_app.state.sessions, queue_app.state.health_policy
    window_id = store_queued_window(sessions, data_of(window_json(healthy(3))))[0]["window_id"]
    barrier = threading.Barrier(3)
    errors: list[BaseException] = []

    def diagnose() -> None:
        barrier.wait()
        try:
            diagnose_stored_window(sessions, window_id, policy)
        except BaseException as exc:  # collected: an exception in a thread must fail the test
            errors.append(exc)

    threads = [threading.Thread(target=diagnose) for _ in range(3)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert errors == []
    with sessions() as session:
        assert session.scalar(select(func.count()).select_from(DiagnosisRecord)) == 1
        assert health_summary(session, BOX)["baseline_n"] == 1


def test_a_refused_window_is_failed_and_does_not_hold_back_later_ones(
    queue_app: FastAPI,
    queue_client: TestClient,
    queue_keys: dict[str, str],
    queue_train: None,
    stream: WindowStream,  # noqa: F811
) -> None:
    ingest = headers(queue_keys["ingest"])
    # 0.5 s at a shaft rate of 0.5 Hz is a quarter revolution: the detection refuses it
    refused = window_json(healthy(4), index=0, speed_kmh=None, shaft_hz=0.5)
    later = window_json(healthy(5), index=1)
    assert queue_client.post(WINDOWS, json=refused, headers=ingest).status_code == 202
    assert queue_client.post(WINDOWS, json=later, headers=ingest).status_code == 202
    drain(worker_of(queue_app, stream))
    failed = queue_client.post(WINDOWS, json=refused, headers=ingest)
    assert failed.status_code == 200 and failed.json()["status"] == "failed"
    assert "too short" in failed.json()["error"]
    with queue_app.state.sessions() as session:
        assert health_summary(session, BOX)["baseline_n"] == 1
        assert session.get(AxleboxHealth, BOX).last_window_id == later["window_id"]


def test_a_window_whose_append_failed_is_requeued(
    queue_app: FastAPI,
    queue_train: None,
    stream: WindowStream,  # noqa: F811
) -> None:
    sessions = queue_app.state.sessions
    stored = store_queued_window(sessions, data_of(window_json(healthy(6))))[0]  # no XADD
    worker = worker_of(queue_app, stream, requeue_margin_s=0.2)
    assert worker.requeue_lost() == 0  # too recent: its XADD may still be under way
    threading.Event().wait(0.3)
    assert worker.requeue_lost() == 1
    assert worker.requeue_lost() == 0  # one turn per half margin across the group
    drain(worker)
    with sessions() as session:
        assert session.get(DiagnosisRecord, stored["window_id"]) is not None


def test_a_crashed_worker_s_pending_windows_are_taken_over(
    queue_app: FastAPI,
    queue_train: None,
    stream: WindowStream,  # noqa: F811
) -> None:
    sessions = queue_app.state.sessions
    for i in range(3):
        result = store_queued_window(sessions, data_of(window_json(healthy(30 + i), index=i)))
        stream.append(result[0]["window_id"])
    dead = worker_of(queue_app, stream, consumer="dead", batch=3)
    stream.ensure_group()
    assert len(dead.next_messages()) == 3  # read, then "crashes" without acknowledging
    alive = worker_of(queue_app, stream, consumer="alive", claim_idle_s=0.1)
    assert alive.next_messages() == []  # nothing new and nothing idle long enough yet
    threading.Event().wait(0.15)
    drain(alive)
    with sessions() as session:
        assert health_summary(session, BOX)["baseline_n"] == 3


def test_inline_mode_reports_no_queue(client: TestClient, keys: dict[str, str]) -> None:
    status = client.get("/api/v1/queue", headers=headers(keys["read"]))
    assert status.status_code == 200 and status.json()["processing"] == "inline"
    assert status.json()["length"] is None


def test_a_window_failing_every_time_is_given_up_and_releases_its_axlebox(
    queue_app: FastAPI,
    queue_train: None,
    stream: WindowStream,  # noqa: F811
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Fault injection: the diagnosis of one window raises an unexpected error (a bug) on
    every delivery; after MAX_DELIVERIES it is marked failed and the next window of its
    axlebox is folded."""
    sessions = queue_app.state.sessions
    ids = []
    for i in range(2):
        result = store_queued_window(sessions, data_of(window_json(healthy(40 + i), index=i)))
        ids.append(result[0]["window_id"])
        stream.append(ids[-1])
    real = processor.diagnose_stored_window

    def broken_for_the_first(sessions: Any, window_id: str, policy: Any) -> Any:
        if window_id == ids[0]:
            raise RuntimeError("injected bug")
        return real(sessions, window_id, policy)

    monkeypatch.setattr(processor, "diagnose_stored_window", broken_for_the_first)
    worker = worker_of(queue_app, stream, claim_idle_s=0.001, batch=1)
    stream.ensure_group()
    failures = 0
    for _ in range(40):
        try:
            worker.process(worker.next_messages())
        except RuntimeError:
            failures += 1
        if stream.stats().length == 0:
            break
    assert failures == processor.MAX_DELIVERIES - 1
    with sessions() as session:
        entry = session.get(QueuedWindow, ids[0])
        assert entry.state == "failed" and "injected bug" in entry.error
        assert session.get(AxleboxHealth, BOX).last_window_id == ids[1]
        assert health_summary(session, BOX)["baseline_n"] == 1
