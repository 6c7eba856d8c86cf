"""Backend fixtures: a migrated database of each kind, the app, keys and a registered train.

The web app and the database layer are imported inside the fixtures, so the detection tests
in ``tests/backend/detection/`` collect and run even when the web app does not import.
"""

from __future__ import annotations

import uuid
from collections.abc import Iterator
from datetime import UTC, datetime, timedelta
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pytest

from axlewatch.settings import Settings, load_settings
from tests.backend.signals import BEARING, FS_HZ, SPEED_KMH, WHEEL_RADIUS_M

if TYPE_CHECKING:
    from fastapi import FastAPI
    from fastapi.testclient import TestClient

T0 = datetime(2026, 12, 1, 8, 0, tzinfo=UTC)


def make_settings(database_url: str, data_dir: Path, **overrides: Any) -> Settings:
    return load_settings(env_file=None, database_url=database_url, data_dir=data_dir, **overrides)


@pytest.fixture
def settings(database_url: str, clean_env: Path) -> Settings:
    from backend.migrate import upgrade_database

    upgrade_database(database_url)
    return make_settings(database_url, clean_env)


@pytest.fixture
def app(settings: Settings) -> Iterator[FastAPI]:
    from backend.app import create_app

    application = create_app(settings)
    yield application
    application.state.engine.dispose()


@pytest.fixture
def keys(app: FastAPI) -> dict[str, str]:
    """One key per role: ``{"ingest": ..., "read": ..., "admin": ...}``."""
    from backend.db import transaction
    from backend.security import create_api_key

    out = {}
    with transaction(app.state.sessions) as session:
        for role in ("ingest", "read", "admin"):
            out[role] = create_api_key(session, role, f"test-{role}")[1]
    return out


@pytest.fixture
def client(app: FastAPI) -> Iterator[TestClient]:
    from fastapi.testclient import TestClient

    with TestClient(app) as test_client:
        yield test_client


def headers(key: str) -> dict[str, str]:
    return {"X-API-Key": key}


def train_body(train_id: str = "T01", cars: int = 1, **extra: Any) -> dict[str, Any]:
    body = {
        "id": train_id,
        "name": f"unit {train_id}",
        "cars": cars,
        "bearing": {"catalogue": BEARING},
        "wheel_radius_m": WHEEL_RADIUS_M,
    }
    body.update(extra)
    return body


@pytest.fixture
def train(client: TestClient, keys: dict[str, str]) -> dict[str, Any]:
    """Train T01 with one car (8 axleboxes), registered through the API."""
    response = client.post("/api/v1/trains", json=train_body(), headers=headers(keys["admin"]))
    assert response.status_code == 201, response.text
    return response.json()


def window_json(
    samples: np.ndarray,
    axlebox_id: str = "T01-C1-B1-A1-L",
    index: int = 0,
    window_id: str | None = None,
    **extra: Any,
) -> dict[str, Any]:
    """A JSON window recorded ``index`` minutes after T0."""
    body = {
        "window_id": window_id or str(uuid.uuid4()),
        "axlebox_id": axlebox_id,
        "recorded_at": (T0 + timedelta(minutes=index)).isoformat(),
        "sample_rate_hz": FS_HZ,
        "speed_kmh": SPEED_KMH,
        "unit": "m/s2",
        "samples": [float(v) for v in samples],
    }
    body.update(extra)
    return body
