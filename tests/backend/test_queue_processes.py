"""Queue mode with real ``axlewatch serve`` and ``axlewatch process`` processes on the real
Redis and database: the end-to-end scenario of inline mode with 1 and 3 workers, and a
worker SIGKILLed mid-batch losing nothing and diagnosing nothing twice."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import httpx
import pytest
from fastapi.testclient import TestClient
from sqlalchemy import func, select

from backend.app import create_app
from backend.db import make_engine, make_session_factory, transaction
from backend.migrate import upgrade_database
from backend.models import AxleboxHealth, BearingInstallation, DiagnosisRecord, QueuedWindow
from backend.security import create_api_key
from backend.services.ingestion import Limits, parse_json_window
from backend.services.queued import store_queued_window
from backend.services.stream import WindowStream
from tests.backend.conftest import make_settings, train_body, window_json
from tests.backend.queue_helpers import (  # noqa: F401  (fixture)
    WorkerProcess,
    queue_env,
    stream,
    wait_until,
)
from tests.backend.signals import healthy
from tests.backend.test_end_to_end import run_scenario

pytestmark = pytest.mark.slow


def drained(read: httpx.Client) -> bool:
    status = read.get("/api/v1/queue").json()
    return (status["length"], status["queued"], status["diagnosed"]) == (0, 0, 0)


def run_queued_scenario(
    n_workers: int,
    database_url: str,
    tmp_path: Path,
    shared_data: Path,
    bearing_manifest: dict[str, Any],
    stream: WindowStream,  # noqa: F811
) -> None:
    env = queue_env(stream)
    upgrade_database(database_url)
    workers = [
        WorkerProcess(database_url, tmp_path, env, f"w{i}", batch=4) for i in range(n_workers)
    ]

    def until_processed(read: httpx.Client) -> None:
        wait_until(lambda: drained(read), 60, "the workers to drain the queue")

    try:
        run_scenario(database_url, tmp_path, shared_data, bearing_manifest, env, until_processed)
    finally:
        codes = [worker.stop() for worker in workers]
    assert codes == [0] * n_workers, [w.log.read_text()[-2000:] for w in workers]


def test_end_to_end_in_queue_mode_with_one_worker(
    database_url: str,
    tmp_path: Path,
    shared_data: Path,
    bearing_manifest: dict[str, Any],
    stream: WindowStream,  # noqa: F811
) -> None:
    run_queued_scenario(1, database_url, tmp_path, shared_data, bearing_manifest, stream)


def test_end_to_end_in_queue_mode_with_three_workers(
    postgres_url: str,
    tmp_path: Path,
    shared_data: Path,
    bearing_manifest: dict[str, Any],
    stream: WindowStream,  # noqa: F811
) -> None:
    """On PostgreSQL, the database of multi-worker deployments."""
    run_queued_scenario(3, postgres_url, tmp_path, shared_data, bearing_manifest, stream)


def test_a_killed_worker_loses_no_window_and_none_is_diagnosed_twice(
    postgres_url: str,
    tmp_path: Path,
    stream: WindowStream,  # noqa: F811
) -> None:
    """On PostgreSQL, the database of multi-worker deployments (SQLite runs the scenario
    above)."""
    database_url = postgres_url
    upgrade_database(database_url)
    env = queue_env(stream, claim_idle_s=1.0)
    settings = make_settings(database_url, tmp_path)
    app = create_app(settings)
    with transaction(app.state.sessions) as session:
        admin = create_api_key(session, "admin", "kill-test")[1]
    with TestClient(app) as client:
        response = client.post("/api/v1/trains", json=train_body(), headers={"X-API-Key": admin})
        assert response.status_code == 201, response.text
    app.state.engine.dispose()
    boxes = ["T01-C1-B1-A1-L", "T01-C1-B1-A1-R", "T01-C1-B2-A1-L", "T01-C1-B2-A2-R"]
    per_box = 8
    engine = make_engine(settings.resolved_database_url)
    sessions = make_session_factory(engine)
    for i in range(per_box):
        for j, box in enumerate(boxes):
            body = window_json(healthy(100 * j + i, duration_s=1.0), box, i)
            data = parse_json_window(json.dumps(body).encode(), Limits())
            stream.append(store_queued_window(sessions, data)[0]["window_id"])

    def diagnosed() -> int:
        with sessions() as session:
            return int(session.scalar(select(func.count()).select_from(DiagnosisRecord)) or 0)

    try:
        victim = WorkerProcess(database_url, tmp_path, env, "victim", batch=16)
        wait_until(lambda: diagnosed() >= 2, 30, "the victim to diagnose some windows")
        victim.kill()  # mid-batch: it holds up to 16 delivered, unacknowledged entries
        assert diagnosed() < per_box * len(boxes)
        assert stream.stats().pending > 0
        survivor = WorkerProcess(database_url, tmp_path, env, "survivor", batch=4)
        wait_until(
            lambda: diagnosed() == per_box * len(boxes) and stream.stats().length == 0,
            45,
            "the survivor to take over and finish",
        )
        assert survivor.stop() == 0
        assert "took over" in survivor.log.read_text()
        with sessions() as session:
            assert session.scalar(select(func.count()).select_from(QueuedWindow)) == 0
            for box in boxes:
                bearing = session.scalar(
                    select(BearingInstallation).where(BearingInstallation.axlebox_id == box)
                )
                health = session.get(AxleboxHealth, box)
                # every window folded exactly once: the baseline counted each healthy window
                assert bearing.baseline_n == per_box, box
                assert len(health.recent) == 6 and health.state == "ok"
    finally:
        engine.dispose()
