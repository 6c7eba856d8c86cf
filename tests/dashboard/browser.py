"""Headless Chromium (Debian's ``chromium`` + ``chromedriver``) and an in-thread dashboard.

Shared by the browser tests and ``bench/bench_dashboard.py``. Chromium runs headless as root:
``--no-sandbox``, a fresh profile, no background networking, no GPU.
"""

from __future__ import annotations

import shutil
import tempfile
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.remote.webdriver import WebDriver
from selenium.webdriver.support.ui import WebDriverWait
from waitress.server import create_server
from waitress.wasyncore import close_all

from dashboard.app import create_app

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"
WINDOW_SIZE = (1400, 1000)

# Every plotly graph inside the element with this id has drawn its data.
GRAPHS_DRAWN_JS = """
const root = document.getElementById(arguments[0]);
if (!root) return false;
const plots = root.querySelectorAll('.js-plotly-plot');
if (plots.length < arguments[1]) return false;
return Array.from(plots).every(p => p._fullLayout && p.data && p.data.length > 0);
"""


def chromium_available() -> bool:
    """Whether Debian's chromium and chromedriver are installed."""
    return bool(shutil.which(CHROMIUM) and shutil.which(CHROMEDRIVER))


@contextmanager
def chromium() -> Iterator[WebDriver]:
    """A headless Chromium driven by chromedriver, closed afterwards."""
    profile = tempfile.mkdtemp(prefix="axlewatch-chromium-")
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for argument in (
        "--headless=new",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-dev-shm-usage",
        "--disable-background-networking",
        "--disable-extensions",
        "--no-first-run",
        f"--user-data-dir={profile}",
        f"--window-size={WINDOW_SIZE[0]},{WINDOW_SIZE[1]}",
    ):
        options.add_argument(argument)
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    try:
        yield driver
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)


@contextmanager
def serve_dashboard(backend_url: str, api_key: str, admin_key: str = "") -> Iterator[str]:
    """Serve a dashboard with waitress on a free loopback port; yields its base URL."""
    app = create_app(backend_url, api_key, admin_key=admin_key)
    socket_map: dict[int, Any] = {}
    server = create_server(app.server, map=socket_map, host="127.0.0.1", port=0, threads=8)
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.effective_port}"
    finally:
        server.task_dispatcher.shutdown(cancel_pending=True, timeout=5)
        close_all(socket_map, ignore_all=True)  # listener, open connections: run() returns
        thread.join(timeout=5)


def wait_for(driver: WebDriver, condition: Callable[[WebDriver], Any], timeout_s: float = 15.0):
    """The first truthy value of ``condition(driver)`` within ``timeout_s``."""
    return WebDriverWait(driver, timeout_s, poll_frequency=0.05).until(condition)


def graphs_drawn(driver: WebDriver, container_id: str, n_graphs: int) -> bool:
    """Whether ``n_graphs`` plotly graphs inside ``container_id`` have drawn their data."""
    return bool(driver.execute_script(GRAPHS_DRAWN_JS, container_id, n_graphs))


def plotly_data(driver: WebDriver, graph_id: str) -> list[dict[str, Any]]:
    """The traces plotly drew in the ``dcc.Graph`` with id ``graph_id`` (decoded arrays)."""
    return driver.execute_script(
        "const p = document.querySelector('#' + arguments[0] + ' .js-plotly-plot');"
        "return p ? p._fullData.map(t => ({name: t.name, x: Array.from(t.x || []),"
        " y: Array.from(t.y || []), text: Array.isArray(t.text) ? Array.from(t.text) : null}))"
        " : null;",
        graph_id,
    )
