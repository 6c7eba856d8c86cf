"""Fixtures shared by the whole suite: databases, the shared recordings, settings.

- ``sqlite_url``: a fresh SQLite file per test.
- ``postgres_url``: a fresh schema in the PostgreSQL server on 127.0.0.1 per test,
  dropped afterwards. Under CI (``CI=true``) an unreachable server fails the test;
  elsewhere it skips with the reason.
- ``database_url``: parametrised over both, so a test written once runs on both.
- ``shared_data``/``bearing_manifest``: ``../shared/data`` beside the repository
  (or ``$AXLEWATCH_SHARED_DATA``); tests skip with a clear reason where it is absent.
"""

from __future__ import annotations

import json
import os
import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import Any
from urllib.parse import quote

import pytest

REPO_ROOT = Path(__file__).resolve().parent.parent
POSTGRES_ADMIN_URL = os.environ.get(
    "AXLEWATCH_TEST_POSTGRES_URL", "postgresql://postgres@127.0.0.1:5432/test"
)


def shared_data_path() -> Path:
    """Where the shared recordings are expected: ``$AXLEWATCH_SHARED_DATA`` or ../shared/data."""
    env = os.environ.get("AXLEWATCH_SHARED_DATA")
    return Path(env) if env else REPO_ROOT.parent / "shared" / "data"


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """The shared data directory; skips the test where it is absent."""
    path = shared_data_path()
    if not (path / "bearings" / "MANIFEST.json").is_file():
        pytest.skip(f"shared recordings absent: no {path / 'bearings' / 'MANIFEST.json'}")
    return path


@pytest.fixture(scope="session")
def bearing_manifest(shared_data: Path) -> dict[str, Any]:
    """The parsed ``bearings/MANIFEST.json`` of the shared recordings."""
    return json.loads((shared_data / "bearings" / "MANIFEST.json").read_text())


@pytest.fixture
def sqlite_url(tmp_path: Path) -> str:
    """SQLAlchemy URL of a new, empty SQLite file."""
    return f"sqlite:///{tmp_path / 'axlewatch-test.db'}"


def _postgres_connect() -> Any:
    import psycopg

    try:
        return psycopg.connect(POSTGRES_ADMIN_URL, autocommit=True, connect_timeout=5)
    except psycopg.OperationalError as exc:
        reason = f"PostgreSQL not reachable at {POSTGRES_ADMIN_URL}: {exc}"
        if os.environ.get("CI"):
            pytest.fail(reason)
        pytest.skip(reason)


@pytest.fixture
def postgres_url() -> Iterator[str]:
    """SQLAlchemy URL of a fresh, empty schema in the test PostgreSQL database."""
    schema = f"axlewatch_test_{uuid.uuid4().hex[:12]}"
    with _postgres_connect() as conn:
        conn.execute(f'CREATE SCHEMA "{schema}"')
    base = POSTGRES_ADMIN_URL.replace("postgresql://", "postgresql+psycopg://", 1)
    sep = "&" if "?" in base else "?"
    yield f"{base}{sep}options={quote(f'-csearch_path={schema}')}"
    with _postgres_connect() as conn:
        conn.execute(f'DROP SCHEMA IF EXISTS "{schema}" CASCADE')


@pytest.fixture(params=["sqlite", "postgresql"])
def database_url(request: pytest.FixtureRequest) -> str:
    """A fresh database of each kind in turn: the same test runs on SQLite and PostgreSQL."""
    name = "sqlite_url" if request.param == "sqlite" else "postgres_url"
    return str(request.getfixturevalue(name))


@pytest.fixture
def clean_env(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> Path:
    """Remove every AXLEWATCH_* variable and point the data directory at a temp dir."""
    for key in list(os.environ):
        if key.startswith("AXLEWATCH_") and key not in {
            "AXLEWATCH_TEST_POSTGRES_URL",
            "AXLEWATCH_SHARED_DATA",
        }:
            monkeypatch.delenv(key)
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "xdg"))
    monkeypatch.chdir(tmp_path)
    return tmp_path
