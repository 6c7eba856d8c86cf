"""Health: hysteresis, alarms raised/updated/cleared with evidence, acknowledgement, baseline."""

from __future__ import annotations

import itertools
from collections.abc import Callable

import pytest
from fastapi.testclient import TestClient

from backend.services.hysteresis import HysteresisPolicy, WarningPolicy, next_active, next_warning
from tests.backend.conftest import headers, window_json
from tests.backend.signals import healthy, outer_race_fault

POLICY = HysteresisPolicy(n=3, m=4, k=6)
BOX = "T01-C1-B1-A1-L"


def states_after(flags: list[bool], step: Callable[[list[bool], bool], bool]) -> list[bool]:
    """State after each window of ``flags`` (oldest first), ``step(newest_first, active)``."""
    active, states = False, []
    for i in range(len(flags)):
        active = step(flags[i::-1], active)
        states.append(active)
    return states


def run(flags: list[bool], policy: HysteresisPolicy = POLICY) -> list[bool]:
    """Alarm state after each window of ``flags`` (oldest first)."""
    return states_after(flags, lambda recent, active: next_active(recent, active, policy))


def test_hysteresis_raises_after_n_consecutive_and_clears_the_same_way() -> None:
    assert run([True, True, False]) == [False, False, False]
    assert run([True, True, True]) == [False, False, True]
    assert run([True] * 3 + [False] * 3) == [False, False, True, True, True, False]


def test_hysteresis_m_of_k() -> None:
    # 4 of the last 6 exceed without 3 in a row
    assert run([True, False, True, True, False, True])[-1] is True


def test_one_noisy_window_never_changes_the_state() -> None:
    for length in range(1, 15):
        for noisy in range(length):
            flags = [i == noisy for i in range(length)]
            assert not any(run(flags)), "one exceeding window raised the alarm"
            established = [True] * 6 + [i != noisy for i in range(length)]
            assert all(run(established)[6:]), "one clean window cleared the alarm"


def test_raising_and_clearing_cannot_both_hold() -> None:
    for flags in itertools.product([False, True], repeat=6):
        newest_first = list(flags)
        raised = next_active(newest_first, False, POLICY)
        cleared = not next_active(newest_first, True, POLICY)
        assert not (raised and cleared), flags


WARNING = WarningPolicy(m=3, k=6)


def run_warning(flags: list[bool], policy: WarningPolicy = WARNING) -> list[bool]:
    """Warning state after each window of ``flags`` (oldest first)."""
    return states_after(flags, lambda recent, active: next_warning(recent, active, policy))


def test_warning_rises_on_sporadic_evidence_before_an_alarm_would() -> None:
    """3 of 6 at warning or above, none of them adjacent: a warning, and no alarm."""
    flags = [True, False, True, False, True, False]
    assert run_warning(flags) == [False, False, False, False, True, True]
    assert not any(run(flags))  # the alarm's 3 in a row or 4 of 6: not yet


def test_warning_clears_only_after_k_clean_windows_in_a_row() -> None:
    states = run_warning([True] * 3 + [False] * 5 + [True] + [False] * 6)
    assert states[2:9] == [True] * 7  # 5 clean windows, then a hit: still active
    assert states[-2:] == [True, False]  # cleared by the 6th clean window in a row


def test_warning_ignores_one_or_two_noisy_windows() -> None:
    for length in range(1, 13):
        for first, second in itertools.combinations(range(length), 2):
            flags = [i in (first, second) for i in range(length)]
            assert not any(run_warning(flags)), flags


def ingest(client: TestClient, key: str, samples, index: int, box: str = BOX) -> dict:
    response = client.post(
        "/api/v1/windows",
        json=window_json(samples, axlebox_id=box, index=index),
        headers=headers(key),
    )
    assert response.status_code == 201, response.text
    return response.json()


def test_single_fault_window_pages_nobody(
    client: TestClient, keys: dict[str, str], train: dict
) -> None:
    signals = [healthy(0), healthy(1), outer_race_fault(2), healthy(3), healthy(4)]
    results = [ingest(client, keys["ingest"], x, i) for i, x in enumerate(signals)]
    assert results[2]["status"] == "alarm"
    assert all(r["health"] == "ok" for r in results)
    assert client.get("/api/v1/alarms", headers=headers(keys["read"])).json()["total"] == 0


def test_alarm_lifecycle_raise_update_clear_acknowledge(
    client: TestClient, keys: dict[str, str], train: dict
) -> None:
    read, admin, key = headers(keys["read"]), headers(keys["admin"]), keys["ingest"]
    results = [ingest(client, key, healthy(i), i) for i in range(3)]
    faults = [ingest(client, key, outer_race_fault(10 + i), 3 + i) for i in range(5)]
    assert [r["health"] for r in faults] == ["ok", "ok", "alarm", "alarm", "alarm"]
    alarms = client.get("/api/v1/alarms", headers=read).json()
    assert alarms["total"] == 1, "one open alarm per axlebox and fault, updated not duplicated"
    alarm = alarms["items"][0]
    assert alarm["fault"] == "outer" and alarm["state"] == "open" and alarm["axlebox_id"] == BOX
    assert alarm["first_window_id"] == faults[0]["window_id"]
    assert alarm["last_window_id"] == faults[-1]["window_id"]
    assert alarm["n_windows"] == 5
    bpfo = alarm["evidence"]["indicators"]["bpfo"]
    assert bpfo["exceeded"] and bpfo["score"] > bpfo["threshold"]
    assert faults[-1]["open_alarm_ids"] == [alarm["id"]]

    ack = client.post(
        f"/api/v1/alarms/{alarm['id']}/ack", json={"by": "j.doe", "comment": "depot"}, headers=admin
    )
    assert ack.status_code == 200
    acked = ack.json()
    assert acked["acknowledged"] and acked["acknowledged_by"] == "j.doe"
    assert acked["ack_comment"] == "depot" and acked["acknowledged_at"] is not None
    again = client.post(f"/api/v1/alarms/{alarm['id']}/ack", json={"by": "x"}, headers=admin)
    assert again.status_code == 409
    assert client.post("/api/v1/alarms/999/ack", json={"by": "x"}, headers=admin).status_code == 404

    # the alarm clears after 3 clean windows; the warning stays until 6 clean in a row
    recovery = [ingest(client, key, healthy(20 + i), 8 + i) for i in range(6)]
    assert [r["health"] for r in recovery] == ["alarm", "alarm"] + ["warning"] * 3 + ["ok"]
    cleared = client.get(f"/api/v1/alarms/{alarm['id']}", headers=read).json()
    assert cleared["state"] == "cleared" and cleared["clear_reason"] == "recovered"
    assert results[0]["health"] == "ok"


def test_alarm_filters(client: TestClient, keys: dict[str, str], train: dict) -> None:
    read = headers(keys["read"])
    for i in range(3):
        ingest(client, keys["ingest"], outer_race_fault(i), i)
    cases = {
        "state=open": 1,
        "state=cleared": 0,
        f"axlebox_id={BOX}": 1,
        "axlebox_id=T01-C1-B2-A1-L": 0,
        "train_id=T01": 1,
        "fault=outer": 1,
        "fault=inner": 0,
        "acknowledged=false": 1,
        "acknowledged=true": 0,
        "since=2000-01-01T00:00:00Z": 1,
        "until=2000-01-01T00:00:00Z": 0,
    }
    for query, total in cases.items():
        response = client.get(f"/api/v1/alarms?{query}", headers=read)
        assert response.status_code == 200
        assert response.json()["total"] == total, query
    assert client.get("/api/v1/alarms?state=maybe", headers=read).status_code == 422


def test_baseline_learns_from_healthy_windows_and_trend_is_relative(
    client: TestClient, keys: dict[str, str], train: dict
) -> None:
    for i in range(10):
        ingest(client, keys["ingest"], healthy(i), i)
    box = client.get(f"/api/v1/axleboxes/{BOX}", headers=headers(keys["read"])).json()
    baseline = box["baseline"]
    assert baseline["state"] == "ready" and baseline["n_windows"] == 10
    assert baseline["features"]["rms"]["mean"] == pytest.approx(1.0, rel=0.02)
    assert 0 < baseline["features"]["rms"]["std"] < 0.05
    ingest(client, keys["ingest"], 2 * healthy(50), 10)
    points = client.get(f"/api/v1/axleboxes/{BOX}/trend", headers=headers(keys["read"])).json()[
        "points"
    ]
    assert points[-1]["relative"]["rms"] == pytest.approx(2.0, rel=0.05)
    assert points[0]["relative"]["rms"] == pytest.approx(1.0, rel=0.05)


def test_late_windows_take_their_place_in_time(
    client: TestClient, keys: dict[str, str], train: dict
) -> None:
    key = keys["ingest"]
    results = [ingest(client, key, outer_race_fault(30 + i), 10 + i) for i in range(3)]
    assert results[-1]["health"] == "alarm"
    late = [ingest(client, key, healthy(40 + i), i) for i in range(3)]  # recorded earlier
    assert [r["health"] for r in late] == ["alarm", "alarm", "alarm"]
    box = client.get(f"/api/v1/axleboxes/{BOX}", headers=headers(keys["read"])).json()
    assert box["health"]["last_window_at"] == "2026-12-01T08:12:00Z"
    newer = [ingest(client, key, healthy(50 + i), 20 + i) for i in range(6)]
    assert [r["health"] for r in newer] == ["alarm", "alarm"] + ["warning"] * 3 + ["ok"]
