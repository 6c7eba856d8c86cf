"""`axlewatch keys` and the migration entry points."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from sqlalchemy import inspect

from axlewatch.cli import main
from backend.db import make_engine
from backend.migrate import upgrade_database
from backend.security import create_key


def test_keys_create_list_revoke(
    database_url: str, clean_env: Path, monkeypatch: pytest.MonkeyPatch, capsys
) -> None:
    monkeypatch.setenv("AXLEWATCH_DATABASE_URL", database_url)
    assert main(["keys", "create", "--role", "ingest", "--name", "sensor-1", "--json"]) == 0
    created = json.loads(capsys.readouterr().out)
    assert created["role"] == "ingest" and created["key"].startswith(f"axw_{created['id']}_")
    assert main(["keys", "create", "--role", "read"]) == 0
    plain = capsys.readouterr().out.strip()
    assert plain.startswith("axw_")
    assert main(["keys", "list", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)
    assert [k["role"] for k in listed] == ["ingest", "read"]
    assert created["key"] not in json.dumps(listed)
    assert main(["keys", "revoke", created["id"]]) == 0
    assert main(["keys", "revoke", created["id"]]) == 1
    capsys.readouterr()
    assert main(["keys", "list"]) == 0
    assert "revoked" in capsys.readouterr().out


def test_keys_role_is_checked(clean_env: Path, capsys) -> None:
    with pytest.raises(SystemExit):
        main(["keys", "create", "--role", "root"])
    assert "invalid choice" in capsys.readouterr().err


def test_migrations_are_idempotent_and_create_every_table(database_url: str) -> None:
    upgrade_database(database_url)
    upgrade_database(database_url)
    engine = make_engine(database_url)
    try:
        tables = set(inspect(engine).get_table_names())
    finally:
        engine.dispose()
    assert {"windows", "diagnoses", "alarms", "api_keys", "axleboxes", "alembic_version"} <= tables


def test_create_key_migrates_a_fresh_database(database_url: str) -> None:
    key = create_key(database_url, "admin", "demo")
    assert key.startswith("axw_")


def test_keys_ensure_creates_once_and_refuses_a_changed_secret(
    database_url: str, clean_env: Path, monkeypatch: pytest.MonkeyPatch, capsys
) -> None:
    from fastapi.testclient import TestClient

    from backend.app import create_app
    from tests.backend.conftest import make_settings

    monkeypatch.setenv("AXLEWATCH_DATABASE_URL", database_url)
    secret = "compose-admin-secret-0123456789"
    ensure = ["keys", "ensure", "--role", "admin", "--name", "compose-admin"]
    assert main([*ensure, "--secret", secret]) == 0
    assert main([*ensure, "--secret", secret]) == 0  # idempotent
    assert main(["keys", "list", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)
    assert [(k["name"], k["role"]) for k in listed] == [("compose-admin", "admin")]
    assert secret not in json.dumps(listed)
    assert main([*ensure, "--secret", secret + "-changed"]) == 1
    assert "another secret or role" in capsys.readouterr().err
    role_changed = ["keys", "ensure", "--role", "read", "--name", "compose-admin"]
    assert main([*role_changed, "--secret", secret]) == 1
    assert main([*ensure[:-1], "other", "--secret", "too-short"]) == 2
    assert "at least 24 characters" in capsys.readouterr().err

    app = create_app(make_settings(database_url, clean_env))
    try:
        with TestClient(app) as client:
            ok = client.get("/api/v1/fleets", headers={"X-API-Key": secret})
            assert ok.status_code == 200
            wrong = client.get("/api/v1/fleets", headers={"X-API-Key": secret + "x"})
            assert wrong.status_code == 401
    finally:
        app.state.engine.dispose()
    assert main(["keys", "revoke", listed[0]["id"]]) == 0
    assert main([*ensure, "--secret", secret]) == 1  # a revoked key is not brought back


def test_process_refuses_a_non_positive_batch(clean_env: Path) -> None:
    assert main(["process", "--batch", "0"]) == 2
