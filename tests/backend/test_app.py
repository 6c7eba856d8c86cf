"""Operations: one structured log line per request, request ids, readiness without a database,
the OpenAPI description of both window encodings."""

from __future__ import annotations

import logging
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from backend.app import create_app
from tests.backend.conftest import headers, make_settings


def test_each_request_is_logged_once_with_its_fields(
    client: TestClient, keys: dict[str, str], caplog: pytest.LogCaptureFixture
) -> None:
    with caplog.at_level(logging.INFO, logger="axlewatch.backend.access"):
        response = client.get(
            "/api/v1/fleets", headers={**headers(keys["read"]), "X-Request-ID": "abc123"}
        )
    assert response.headers["x-request-id"] == "abc123"
    lines = [r.getMessage() for r in caplog.records if r.name == "axlewatch.backend.access"]
    assert len(lines) == 1
    for field in ("method=GET", "path=/api/v1/fleets", "status=200", "request_id=abc123"):
        assert field in lines[0]
    assert "key=test-read" in lines[0] and "duration_ms=" in lines[0]


def test_readyz_reports_an_unreachable_database(clean_env: Path) -> None:
    settings = make_settings("postgresql+psycopg://nobody@127.0.0.1:1/none", clean_env)
    app = create_app(settings)
    with TestClient(app) as client:
        assert client.get("/healthz").status_code == 200
        response = client.get("/readyz")
    assert response.status_code == 503
    assert response.json()["error"]["code"] == "not_ready"


def test_openapi_documents_both_window_encodings(client: TestClient) -> None:
    spec = client.get("/openapi.json").json()
    operation = spec["paths"]["/api/v1/windows"]["post"]
    content = operation["requestBody"]["content"]
    assert set(content) == {"application/json", "application/octet-stream"}
    assert content["application/json"]["example"]["axlebox_id"] == "T01-C1-B1-A1-L"
    assert {p["name"] for p in operation["parameters"]} >= {"window_id", "sample_rate_hz"}
    assert spec["components"]["securitySchemes"]["APIKeyHeader"]["name"] == "X-API-Key"
