"""API keys: roles per route, 401/403, hashed storage, revocation, open health checks."""

from __future__ import annotations

import re
import time

import pytest
from fastapi import FastAPI
from fastapi.testclient import TestClient
from sqlalchemy import select

from backend.db import transaction
from backend.models import ApiKey
from backend.security import KeyCache, create_api_key, revoke_api_key
from tests.backend.conftest import headers, train_body, window_json
from tests.backend.signals import healthy

OPEN_PATHS = {"/healthz", "/readyz", "/openapi.json", "/docs", "/docs/oauth2-redirect", "/redoc"}


def routes(app: FastAPI) -> list[tuple[str, str]]:
    """(method, path) of every documented operation that is not a health check."""
    return [
        (method.upper(), path)
        for path, operations in app.openapi()["paths"].items()
        for method in operations
        if path not in OPEN_PATHS
    ]


def concrete(path: str) -> str:
    return re.sub(r"\{[a-z_]+\}", lambda m: "1" if m.group(0) == "{alarm_id}" else "x1", path)


def test_every_route_but_health_checks_needs_a_key(app: FastAPI, client: TestClient) -> None:
    checked = routes(app)
    assert len(checked) >= 20
    for method, path in checked:
        response = client.request(method, concrete(path))
        assert response.status_code == 401, (method, path, response.text)
        assert response.json()["error"]["code"] == "unauthorized"
        wrong = client.request(method, concrete(path), headers=headers("axw_0_nonsense"))
        assert wrong.status_code == 401, (method, path)


def test_health_checks_need_no_key(client: TestClient) -> None:
    assert client.get("/healthz").json() == {"status": "ok"}
    assert client.get("/readyz").json() == {"status": "ready"}


@pytest.mark.parametrize(
    ("role", "method", "path", "allowed"),
    [
        ("read", "POST", "/api/v1/windows", False),
        ("ingest", "POST", "/api/v1/windows", True),
        ("admin", "POST", "/api/v1/windows", True),
        ("ingest", "GET", "/api/v1/fleet/summary", False),
        ("read", "GET", "/api/v1/fleet/summary", True),
        ("read", "POST", "/api/v1/trains", False),
        ("ingest", "POST", "/api/v1/trains", True),
        ("ingest", "PUT", "/api/v1/axleboxes/T01-C1-B1-A1-L/bearing", False),
        ("read", "PATCH", "/api/v1/trains/T01", False),
        ("read", "POST", "/api/v1/alarms/1/ack", False),
        ("ingest", "POST", "/api/v1/alarms/1/ack", False),
    ],
)
def test_roles(
    client: TestClient, keys: dict[str, str], role: str, method: str, path: str, allowed: bool
) -> None:
    body = {
        "/api/v1/windows": window_json(healthy(0)),
        "/api/v1/trains": train_body(),
        "/api/v1/axleboxes/T01-C1-B1-A1-L/bearing": {"catalogue": "mfpt-nice"},
        "/api/v1/trains/T01": {"name": "x"},
        "/api/v1/alarms/1/ack": {"by": "me"},
    }.get(path)
    response = client.request(method, path, json=body, headers=headers(keys[role]))
    if allowed:
        assert response.status_code not in (401, 403), response.text
    else:
        assert response.status_code == 403, response.text
        assert role in response.json()["error"]["message"]


def test_keys_are_stored_hashed_and_can_be_revoked(app: FastAPI, client: TestClient) -> None:
    ttl_s = 0.3
    app.state.key_cache = KeyCache(ttl_s)
    with transaction(app.state.sessions) as session:
        row, key = create_api_key(session, "read", "dashboard")
        key_id = row.id
    with app.state.sessions() as session:
        stored = session.scalars(select(ApiKey)).all()
        assert all(key not in (r.sha256, r.id, r.name) for r in stored)
        assert key.startswith(f"axw_{key_id}_")
    assert client.get("/api/v1/fleets", headers=headers(key)).status_code == 200
    tampered = key[:-2] + ("AA" if not key.endswith("AA") else "BB")
    assert client.get("/api/v1/fleets", headers=headers(tampered)).status_code == 401
    with transaction(app.state.sessions) as session:
        assert revoke_api_key(session, key_id)
        assert not revoke_api_key(session, key_id)
    revoked_at = time.monotonic()
    still_cached = client.get("/api/v1/fleets", headers=headers(key)).status_code
    time.sleep(max(0.0, revoked_at + ttl_s + 0.05 - time.monotonic()))
    assert client.get("/api/v1/fleets", headers=headers(key)).status_code == 401
    assert still_cached == 200 or time.monotonic() - revoked_at > ttl_s


def test_unknown_role_is_refused(app: FastAPI) -> None:
    with transaction(app.state.sessions) as session, pytest.raises(ValueError, match="role"):
        create_api_key(session, "root")
