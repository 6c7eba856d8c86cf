"""Headless Chromium (Debian's ``chromium`` + ``chromedriver``) and an in-thread dashboard.

Shared by the browser tests and ``bench/bench_dashboard.py``. Chromium runs headless as root:
``--no-sandbox``, a fresh profile, no background networking, no GPU.
"""

from __future__ import annotations

import shutil
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from selenium import webdriver
from selenium.common.exceptions import NoSuchElementException, StaleElementReferenceException
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By
from selenium.webdriver.remote.webdriver import WebDriver
from selenium.webdriver.support.ui import WebDriverWait

from dashboard.app import start

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"
WINDOW_SIZE = (1400, 1000)

FLEET_CELLS_CSS = "#fleet-grid [data-axlebox][data-state]"
"""The axlebox cells of the fleet page's vehicle layout."""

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
    """A dashboard on a free loopback port (``dashboard.app.start``); yields its base URL."""
    running = start(backend_url, api_key, admin_key=admin_key)
    try:
        yield running.url
    finally:
        running.stop()


def wait_for(driver: WebDriver, condition: Callable[[WebDriver], Any], timeout_s: float = 15.0):
    """The first truthy value of ``condition(driver)`` within ``timeout_s``.

    Pages refresh themselves, so an element found in one poll may be replaced before it is
    read: such a stale element only means "poll again".
    """
    wait = WebDriverWait(
        driver,
        timeout_s,
        poll_frequency=0.05,
        ignored_exceptions=(NoSuchElementException, StaleElementReferenceException),
    )
    return wait.until(condition)


def click(driver: WebDriver, css: str, timeout_s: float = 15.0) -> None:
    """Click the element at ``css`` once it is there (again, if a refresh replaced it)."""
    wait_for(driver, lambda d: d.find_element(By.CSS_SELECTOR, css).click() is None, timeout_s)


def datasets(driver: WebDriver, css: str) -> list[dict[str, str]]:
    """The ``data-*`` attributes of every element at ``css``, read in one script."""
    return driver.execute_script(
        "return Array.from(document.querySelectorAll(arguments[0]), e => ({...e.dataset}));", css
    )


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
