"""The dashboard in headless Chromium against a real backend holding real diagnoses."""

from __future__ import annotations

from datetime import UTC, datetime
from pathlib import Path
from urllib.parse import parse_qs, urlparse

import numpy as np
import pytest
from selenium.webdriver.common.by import By
from selenium.webdriver.remote.webdriver import WebDriver

from tests.dashboard import fleet_data
from tests.dashboard.browser import (
    FLEET_CELLS_CSS,
    graphs_drawn,
    plotly_data,
    serve_dashboard,
    wait_for,
)
from tests.dashboard.conftest import Backend, free_port

pytestmark = [pytest.mark.browser, pytest.mark.xdist_group("dashboard")]

N_AXLEBOXES = 8 * fleet_data.CARS


def cell_states(driver: WebDriver) -> dict[str, str]:
    cells = driver.find_elements(By.CSS_SELECTOR, FLEET_CELLS_CSS)
    return {c.get_attribute("data-axlebox"): c.get_attribute("data-state") for c in cells}


def query_of(driver: WebDriver) -> dict[str, list[str]]:
    return parse_qs(urlparse(driver.current_url).query)


def test_fleet_page_shows_every_axlebox_with_its_state_worst_first(
    browser: WebDriver, dashboard_url: str, screenshot
) -> None:
    browser.get(f"{dashboard_url}/?train={fleet_data.TRAIN}")
    wait_for(browser, lambda d: len(cell_states(d)) == N_AXLEBOXES)
    states = cell_states(browser)
    assert states.pop(fleet_data.DEFECTIVE) == "alarm"
    assert states.pop(fleet_data.SILENT) == "no data"
    assert set(states.values()) == {"ok"}
    badges = browser.find_element(By.ID, "fleet-count-badges")
    assert badges.get_attribute("data-alarm") == "1"
    assert badges.get_attribute("data-ok") == str(N_AXLEBOXES - 1)
    rows = browser.find_elements(By.CSS_SELECTOR, "#fleet-worst tbody tr")
    assert rows[0].get_attribute("data-axlebox") == fleet_data.DEFECTIVE
    assert rows[-1].get_attribute("data-axlebox") == fleet_data.SILENT
    screenshot("fleet")


def test_fleet_state_filter_is_a_deep_link(browser: WebDriver, dashboard_url: str) -> None:
    browser.get(f"{dashboard_url}/?train={fleet_data.TRAIN}&state=alarm")
    wait_for(browser, lambda d: cell_states(d) == {fleet_data.DEFECTIVE: "alarm"})
    ok_box = browser.find_element(By.CSS_SELECTOR, "#fleet-states input[value='ok']")
    browser.execute_script("arguments[0].click()", ok_box)
    wait_for(browser, lambda d: query_of(d).get("state") == ["alarm,ok"])
    wait_for(browser, lambda d: set(cell_states(d).values()) == {"alarm", "ok"})


def test_defective_axlebox_shows_its_trend_and_bpfo_on_the_envelope_peak(
    browser: WebDriver, dashboard_url: str, screenshot
) -> None:
    browser.get(f"{dashboard_url}/?train={fleet_data.TRAIN}")
    wait_for(browser, lambda d: len(cell_states(d)) == N_AXLEBOXES)
    browser.find_element(
        By.CSS_SELECTOR, f"[data-axlebox='{fleet_data.DEFECTIVE}'] a.axlebox-cell"
    ).click()
    wait_for(browser, lambda d: urlparse(d.current_url).path == f"/axlebox/{fleet_data.DEFECTIVE}")
    wait_for(browser, lambda d: graphs_drawn(d, "page", 5))

    health = browser.find_element(By.CSS_SELECTOR, "#axlebox-health-state [data-state]")
    assert health.get_attribute("data-state") == "alarm"
    trend = {t["name"]: t for t in plotly_data(browser, "axlebox-trend-graph")}
    scores, thresholds = trend["BPFO score"]["y"], trend["BPFO threshold"]["y"]
    assert len(scores) == 8
    assert all(s < t for s, t in zip(scores[:4], thresholds[:4], strict=True))
    assert all(s > t for s, t in zip(scores[4:], thresholds[4:], strict=True))

    diagnosis = browser.find_element(By.ID, "axlebox-diagnosis")
    assert diagnosis.get_attribute("data-status") == "alarm"
    envelope = {t["name"]: t for t in plotly_data(browser, "axlebox-envelope-graph")}
    bpfo_hz = min(x for x in envelope["BPFO"]["x"] if x is not None)
    assert bpfo_hz == pytest.approx(fleet_data.MFPT_BPFO_HZ, rel=1e-3)
    frequency = np.array(envelope["SES"]["x"])
    amplitude = np.array(envelope["SES"]["y"])
    near = (frequency > 0.5 * bpfo_hz) & (frequency < 1.5 * bpfo_hz)
    peak_hz = frequency[near][np.argmax(amplitude[near])]
    resolution_hz = float(np.median(np.diff(frequency)))
    assert abs(peak_hz - bpfo_hz) <= resolution_hz
    assert envelope["BPFO labels"]["text"][0] == "BPFO"
    screenshot("axlebox", height=2900)


def test_window_deep_link_shows_that_window(
    browser: WebDriver, dashboard_url: str, fleet: Backend
) -> None:
    with fleet.http(fleet.read_key) as http:
        windows = http.get(f"/api/v1/axleboxes/{fleet_data.DEFECTIVE}/windows").json()["items"]
    first = windows[0]
    assert first["status"] == "ok"
    browser.get(f"{dashboard_url}/axlebox/{fleet_data.DEFECTIVE}?window={first['window_id']}")
    wait_for(browser, lambda d: d.find_elements(By.ID, "axlebox-diagnosis"))
    diagnosis = browser.find_element(By.ID, "axlebox-diagnosis")
    assert diagnosis.get_attribute("data-window") == first["window_id"]
    assert diagnosis.get_attribute("data-status") == "ok"
    browser.find_element(By.ID, "axlebox-latest").click()
    wait_for(browser, lambda d: "window" not in query_of(d))
    wait_for(
        browser,
        lambda d: (
            d.find_element(By.ID, "axlebox-diagnosis").get_attribute("data-window")
            == windows[-1]["window_id"]
        ),
    )


def _alarm_row(driver: WebDriver, alarm_id: int):
    rows = driver.find_elements(By.CSS_SELECTOR, f"#alarms-list tr[data-alarm='{alarm_id}']")
    return rows[0] if rows else None


def test_acknowledging_an_alarm_changes_it_in_the_backend(
    browser: WebDriver, dashboard_url: str, fleet: Backend, screenshot
) -> None:
    with fleet.http(fleet.read_key) as http:
        alarm = http.get("/api/v1/alarms", params={"axlebox_id": fleet_data.DEFECTIVE}).json()[
            "items"
        ][0]
    assert alarm["state"] == "open" and not alarm["acknowledged"]
    browser.get(f"{dashboard_url}/alarms?ack=no")
    wait_for(browser, lambda d: _alarm_row(d, alarm["id"]))
    screenshot("alarms")

    browser.find_element(By.ID, "alarms-by").send_keys("j.doe")
    browser.find_element(By.ID, "alarms-admin-key").send_keys("axw_not_a_key")
    _alarm_row(browser, alarm["id"]).find_element(By.TAG_NAME, "button").click()
    wait_for(browser, lambda d: d.find_element(By.ID, "alarms-ack-comment").is_displayed())
    browser.find_element(By.ID, "alarms-ack-comment").send_keys("inspect at depot")
    browser.find_element(By.ID, "alarms-ack-confirm").click()
    error = wait_for(
        browser, lambda d: d.find_elements(By.CSS_SELECTOR, "#alarms-ack-error [data-error]")
    )
    assert "admin key" in error[0].text
    with fleet.http(fleet.read_key) as http:
        assert not http.get(f"/api/v1/alarms/{alarm['id']}").json()["acknowledged"]

    browser.find_element(By.ID, "alarms-ack-cancel").click()
    wait_for(browser, lambda d: not d.find_elements(By.ID, "alarms-ack-confirm"))
    key_field = browser.find_element(By.ID, "alarms-admin-key")
    key_field.clear()
    key_field.send_keys(fleet.admin_key)
    _alarm_row(browser, alarm["id"]).find_element(By.TAG_NAME, "button").click()
    wait_for(browser, lambda d: d.find_element(By.ID, "alarms-ack-confirm").is_displayed())
    browser.find_element(By.ID, "alarms-ack-confirm").click()
    wait_for(browser, lambda d: d.find_elements(By.ID, "alarms-ack-done"))
    with fleet.http(fleet.read_key) as http:
        stored = http.get(f"/api/v1/alarms/{alarm['id']}").json()
    assert stored["acknowledged"] and stored["acknowledged_by"] == "j.doe"
    assert stored["ack_comment"] == "inspect at depot"
    wait_for(browser, lambda d: _alarm_row(d, alarm["id"]) is None)  # filter: not acknowledged


def test_alarm_links_to_the_axlebox_at_the_alarming_window(
    browser: WebDriver, dashboard_url: str, fleet: Backend
) -> None:
    with fleet.http(fleet.read_key) as http:
        alarm = http.get("/api/v1/alarms", params={"axlebox_id": fleet_data.DEFECTIVE}).json()[
            "items"
        ][0]
    browser.get(f"{dashboard_url}/alarms?state=all")
    row = wait_for(browser, lambda d: _alarm_row(d, alarm["id"]))
    row.find_element(By.CSS_SELECTOR, "a.alarm-link").click()
    wait_for(browser, lambda d: query_of(d).get("window") == [alarm["last_window_id"]])
    wait_for(browser, lambda d: d.find_elements(By.ID, "axlebox-diagnosis"))
    diagnosis = browser.find_element(By.ID, "axlebox-diagnosis")
    assert diagnosis.get_attribute("data-window") == alarm["last_window_id"]
    assert diagnosis.get_attribute("data-status") == "alarm"


def test_new_windows_appear_without_reloading(
    browser: WebDriver, dashboard_url: str, fleet: Backend, shared_data: Path
) -> None:
    browser.get(f"{dashboard_url}/")
    wait_for(browser, lambda d: fleet_data.DEFECTIVE in cell_states(d))
    assert not any(k.startswith("T02-") for k in cell_states(browser))
    recording = fleet_data.mfpt_outer_race(shared_data)
    with fleet.http(fleet.ingest_key) as http:
        fleet_data.register_train(http, "T02", cars=1)
        n = int(0.5 * recording.sample_rate_hz)
        for j in range(5):  # 3 consecutive alarm windows raise the alarm; 5 leave a margin
            fleet_data.post_window(
                http,
                "T02-C1-B2-A2-R",
                datetime.now(UTC),
                recording.sample_rate_hz,
                recording.samples[j * n : (j + 1) * n],
            )
    wait_for(browser, lambda d: cell_states(d).get("T02-C1-B2-A2-R") == "alarm", timeout_s=20)
    assert sum(k.startswith("T02-") for k in cell_states(browser)) == 8


def test_unreachable_backend_and_wrong_key_give_a_clear_message(
    browser: WebDriver, fleet: Backend, screenshot
) -> None:
    dead = f"http://127.0.0.1:{free_port()}"
    with serve_dashboard(dead, "any-key") as url:
        browser.get(url + "/")
        alert = wait_for(browser, lambda d: d.find_elements(By.CSS_SELECTOR, "[data-error]"))
        assert alert[0].get_attribute("data-error") == "unreachable"
        assert "Backend unreachable" in alert[0].text and dead in alert[0].text
        screenshot("error")
        browser.get(url + f"/axlebox/{fleet_data.DEFECTIVE}")
        wait_for(browser, lambda d: len(d.find_elements(By.CSS_SELECTOR, "[data-error]")) == 4)
    with serve_dashboard(fleet.url, "axw_wrong_key") as url:
        browser.get(url + "/alarms")
        alert = wait_for(browser, lambda d: d.find_elements(By.CSS_SELECTOR, "[data-error]"))
        assert alert[0].get_attribute("data-error") == "unauthorized"
        assert "--api-key" in alert[0].text
