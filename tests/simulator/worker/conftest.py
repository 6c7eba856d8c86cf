"""A real backend on loopback for the worker's tests: ``axlewatch serve`` in a subprocess
on a free port and a temporary SQLite file, with keys of every role. It can be stopped and
started again on the same port and database (the "backend down for a while" tests)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest

from tests.live_backend import BackendProcess


class LiveBackend(BackendProcess):
    """``axlewatch serve`` (one worker) on a temporary SQLite file, with ingest and read keys;
    ``settings`` are extra ``AXLEWATCH_*`` values (lower-case names without the prefix)."""

    def __init__(self, tmp_path: Path, **settings: str) -> None:
        from backend.security import create_key

        data_dir = tmp_path / "backend-data"
        data_dir.mkdir(parents=True, exist_ok=True)
        super().__init__(
            f"sqlite:///{tmp_path / 'backend.db'}",
            data_dir,
            workers=1,
            env={f"AXLEWATCH_{k.upper()}": v for k, v in settings.items()},
        )
        self.keys = {role: create_key(self.database_url, role, role) for role in ("ingest", "read")}

    def get(self, path: str, **params: Any) -> Any:
        response = httpx.get(
            f"{self.url}{path}", params=params, headers={"X-API-Key": self.keys["read"]}, timeout=30
        )
        response.raise_for_status()
        return response.json()

    def window_ids(self, axlebox_id: str) -> list[str]:
        """Every stored window id of an axlebox, oldest first (all pages)."""
        ids: list[str] = []
        cursor = None
        while True:
            params: dict[str, Any] = {"limit": 1000, **({"cursor": cursor} if cursor else {})}
            page = self.get(f"/api/v1/axleboxes/{axlebox_id}/windows", **params)
            ids += [item["window_id"] for item in page["items"]]
            cursor = page.get("next_cursor")
            if not cursor:
                return ids

    def all_window_ids(self) -> list[str]:
        """Every stored window id over every axlebox of the backend."""
        boxes = self.get("/api/v1/axleboxes")["items"]
        return [w for box in boxes for w in self.window_ids(box["id"])]


def running_backend(folder: Path) -> Iterator[LiveBackend]:
    backend = LiveBackend(
        folder, baseline_windows="3", health_consecutive="2", health_m="2", health_k="3"
    )
    backend.start()
    yield backend
    backend.stop()


@pytest.fixture
def live_backend(tmp_path: Path) -> Iterator[LiveBackend]:
    """A running backend of its own (baseline of 3 windows, alarms after 2 of 3)."""
    yield from running_backend(tmp_path)


@pytest.fixture(scope="module")
def shared_backend(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveBackend]:
    """One running backend for a whole module; tests that stop it start it again."""
    yield from running_backend(tmp_path_factory.mktemp("backend"))
