"""Fixtures of the dashboard tests: a real backend on loopback, a dashboard, headless Chromium.

The backend is the real service (``uvicorn backend.app:app_from_environment``) in a
subprocess on a free port with a temporary SQLite database, migrated, with real keys; the
fleet of ``fleet_data`` is posted to it over HTTP, so the states and alarms the dashboard
shows are real diagnoses. Tests that use these session fixtures carry
``xdist_group("dashboard")`` so that one worker starts them once.

Set ``AXLEWATCH_SCREENSHOT_DIR`` (e.g. ``docs/images``) to save a screenshot of each page.
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import httpx
import pytest
from selenium.webdriver.remote.webdriver import WebDriver

from tests.dashboard import fleet_data
from tests.dashboard.browser import chromium, chromium_available, serve_dashboard
from tests.live_backend import BackendProcess

STARTUP_TIMEOUT_S = 30.0


@dataclass(frozen=True)
class Backend:
    """A running backend: base URL, database and one key of each role."""

    url: str
    database_url: str
    read_key: str
    ingest_key: str
    admin_key: str

    def http(self, key: str | None = None) -> httpx.Client:
        """An HTTP client of the backend sending ``key`` (the admin key by default)."""
        return httpx.Client(
            base_url=self.url, headers={"X-API-Key": key or self.admin_key}, timeout=30.0
        )


@pytest.fixture(scope="session")
def backend(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Backend]:
    """The real backend in a subprocess on a free port, with a migrated temporary SQLite."""
    from backend.migrate import upgrade_database
    from backend.security import create_key

    directory = tmp_path_factory.mktemp("dashboard-backend")
    database_url = f"sqlite:///{directory / 'axlewatch.db'}"
    upgrade_database(database_url)
    keys = {
        role: create_key(database_url, role, f"dashboard-test-{role}")
        for role in ("read", "ingest", "admin")
    }
    server = BackendProcess(database_url, directory, workers=1).start(STARTUP_TIMEOUT_S)
    try:
        yield Backend(server.url, database_url, keys["read"], keys["ingest"], keys["admin"])
    finally:
        server.stop()


@pytest.fixture(scope="session")
def fleet(backend: Backend, shared_data: Path) -> Backend:
    """The backend holding ``fleet_data``'s train: one axlebox in alarm, one healthy."""
    with backend.http(backend.ingest_key) as http:
        fleet_data.register_train(http)
        fleet_data.populate(http, fleet_data.mfpt_outer_race(shared_data))
    return backend


@pytest.fixture(scope="session")
def browser() -> Iterator[WebDriver]:
    """One headless Chromium for the session (skips where Chromium is absent, except in CI)."""
    if not chromium_available():
        reason = "Debian's chromium and chromium-driver are not installed"
        if os.environ.get("CI"):
            pytest.fail(reason)
        pytest.skip(reason)
    with chromium() as driver:
        driver.set_page_load_timeout(30)
        yield driver


@pytest.fixture(scope="session")
def dashboard_url(fleet: Backend) -> Iterator[str]:
    """A dashboard of the populated backend, reading with the ``read`` key."""
    with serve_dashboard(fleet.url, fleet.read_key) as url:
        yield url


@pytest.fixture
def screenshot(browser: WebDriver):
    """``screenshot(name, height=None)``: save the page to $AXLEWATCH_SCREENSHOT_DIR if set."""
    directory = os.environ.get("AXLEWATCH_SCREENSHOT_DIR")

    def save(name: str, height: int | None = None) -> None:
        if not directory:
            return
        size = browser.get_window_size()
        if height:
            browser.set_window_size(size["width"], height)
            time.sleep(0.5)  # let plotly re-lay out its graphs at the new size
        Path(directory).mkdir(parents=True, exist_ok=True)
        browser.save_screenshot(str(Path(directory) / f"dashboard_{name}.png"))
        if height:
            browser.set_window_size(size["width"], size["height"])

    return save
