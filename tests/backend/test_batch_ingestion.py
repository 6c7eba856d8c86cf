"""POST /api/v1/windows/batch: each window answered as by POST /api/v1/windows, both
encodings, idempotent retries, per-window errors that cost the others nothing, and whole
refusals (nothing stored) for a malformed batch."""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import pytest
from fastapi import FastAPI
from fastapi.testclient import TestClient
from sqlalchemy import select

from backend.models import AxleboxHealth, BearingInstallation, DiagnosisRecord
from backend.services.batch import MAX_BATCH_WINDOWS
from tests.backend.conftest import headers, window_json
from tests.backend.signals import healthy, outer_race_fault
from tests.backend.test_ingestion import WINDOWS, row_counts

BATCH = "/api/v1/windows/batch"
BOXES = [f"T01-C1-B{b}-A{a}-{s}" for b in (1, 2) for a in (1, 2) for s in "LR"]


def meta(axlebox_id: str, index: int = 0, window_id: str | None = None) -> dict[str, Any]:
    """The metadata of a window (as ``window_json`` has it, without the samples)."""
    body = window_json(np.zeros(0), axlebox_id, index, window_id)
    del body["samples"]
    return body


def binary_batch(windows: list[tuple[dict[str, Any], np.ndarray]]) -> bytes:
    """The framed binary body: header length, JSON header, float32 samples."""
    header = json.dumps(
        {"windows": [{**m, "n_samples": int(np.asarray(x).size)} for m, x in windows]}
    ).encode()
    samples = b"".join(np.asarray(x, dtype="<f4").tobytes() for _, x in windows)
    return len(header).to_bytes(4, "little") + header + samples


def post_batch(client: TestClient, key: str, body: bytes) -> Any:
    return client.post(
        BATCH,
        content=body,
        headers={**headers(key), "Content-Type": "application/octet-stream"},
    )


def car(index: int = 0) -> list[tuple[dict[str, Any], np.ndarray]]:
    """One window of each of the car's 8 axleboxes, recorded at the same instant."""
    return [(meta(box, index), healthy(10 * index + i)) for i, box in enumerate(BOXES)]


def test_a_car_in_one_request_is_stored_once_and_answered_per_window(
    app: FastAPI, client: TestClient, keys: dict[str, str], train: dict
) -> None:
    windows = car()
    response = post_batch(client, keys["ingest"], binary_batch(windows))
    assert response.status_code == 200, response.text
    results = response.json()["results"]
    assert [r["index"] for r in results] == list(range(8))
    assert [r["status_code"] for r in results] == [201] * 8
    for (m, _), r in zip(windows, results, strict=True):
        assert r["window"]["window_id"] == m["window_id"]
        assert r["window"]["axlebox_id"] == m["axlebox_id"]
        assert r["window"]["status"] == "ok" and r["window"]["health"] == "ok"
        assert r["error"] is None
    assert row_counts(app) == {"windows": 8, "raw": 8, "diagnoses": 8}
    with app.state.sessions() as session:
        rows = session.execute(select(AxleboxHealth.axlebox_id, AxleboxHealth.last_window_id))
        last = {box: window_id for box, window_id in rows}
    assert last == {m["axlebox_id"]: m["window_id"] for m, _ in windows}

    retry = post_batch(client, keys["ingest"], binary_batch(windows))
    assert [r["status_code"] for r in retry.json()["results"]] == [200] * 8
    assert [r["window"] for r in retry.json()["results"]] == [r["window"] for r in results]
    assert row_counts(app) == {"windows": 8, "raw": 8, "diagnoses": 8}


def test_a_batch_window_is_diagnosed_and_stored_as_a_single_window_is(
    client: TestClient, keys: dict[str, str], train: dict
) -> None:
    samples = outer_race_fault(3).astype("<f4")
    batch = post_batch(client, keys["ingest"], binary_batch([(meta(BOXES[0]), samples)]))
    single = window_json(samples.astype(float), axlebox_id=BOXES[1])
    assert client.post(WINDOWS, json=single, headers=headers(keys["ingest"])).status_code == 201
    batch_id = batch.json()["results"][0]["window"]["window_id"]
    read = headers(keys["read"])
    a = client.get(f"{WINDOWS}/{batch_id}", headers=read).json()
    b = client.get(f"{WINDOWS}/{single['window_id']}", headers=read).json()
    assert a["diagnosis"] == b["diagnosis"] and a["diagnosis"]["fault"] == "outer"
    assert a["spectrum"] == b["spectrum"] and a["envelope_spectrum"] == b["envelope_spectrum"]
    raw = client.get(f"{WINDOWS}/{batch_id}/samples", headers=read).json()["samples"]
    np.testing.assert_array_equal(np.asarray(raw, dtype="<f4"), samples)


def test_json_batch_gives_the_same_answers(
    app: FastAPI, client: TestClient, keys: dict[str, str], train: dict
) -> None:
    body = {"windows": [window_json(healthy(i), axlebox_id=box) for i, box in enumerate(BOXES)]}
    response = client.post(BATCH, json=body, headers=headers(keys["ingest"]))
    assert response.status_code == 200, response.text
    assert [r["status_code"] for r in response.json()["results"]] == [201] * 8
    assert row_counts(app)["diagnoses"] == 8


def test_bad_windows_get_their_own_errors_and_cost_the_others_nothing(
    app: FastAPI, client: TestClient, keys: dict[str, str], train: dict
) -> None:
    stored = meta(BOXES[0])
    first = post_batch(client, keys["ingest"], binary_batch([(stored, healthy(1))]))
    assert first.json()["results"][0]["status_code"] == 201
    nan = healthy(2)
    nan[100] = np.nan
    repeated = meta(BOXES[3])
    windows = [
        (meta(BOXES[1]), healthy(3)),  # fine
        (meta(BOXES[2]), nan),  # a NaN sample
        (meta("T09-C1-B1-A1-L"), healthy(4)),  # unknown axlebox
        (stored, healthy(1) + 0.5),  # stored before with other content
        (stored, healthy(1)),  # stored before, same content: a retry
        (repeated, healthy(5)),  # sent twice in this batch
        (repeated, healthy(5)),
        ({**meta(BOXES[4]), "sample_rate_hz": 10.0}, healthy(6)),  # rate out of bounds
        ({**meta(BOXES[5]), "speed_kmh": None}, healthy(7)),  # neither speed nor shaft rate
        (meta(BOXES[6]), healthy(8)[:100]),  # too short
    ]
    response = post_batch(client, keys["ingest"], binary_batch(windows))
    assert response.status_code == 200, response.text
    results = response.json()["results"]
    codes = [r["status_code"] for r in results]
    assert codes == [201, 422, 404, 409, 200, 201, 200, 422, 422, 422]
    errors = {r["index"]: r["error"] for r in results if r["error"]}
    assert errors[1]["details"][0]["field"] == "samples" and "NaN" in errors[1]["message"]
    assert errors[2]["code"] == "not_found" and "T09-C1-B1-A1-L" in errors[2]["message"]
    assert errors[3]["details"][0]["field"] == "window_id"
    assert errors[7]["details"][0]["field"] == "sample_rate_hz"
    assert "speed_kmh" in errors[8]["message"]
    assert errors[9]["details"][0]["field"] == "samples" and "too short" in errors[9]["message"]
    assert results[5]["window"] == results[6]["window"]
    assert row_counts(app) == {"windows": 3, "raw": 3, "diagnoses": 3}


def test_a_window_sent_twice_in_one_batch_with_other_content_is_a_conflict(
    app: FastAPI, client: TestClient, keys: dict[str, str], train: dict
) -> None:
    twice = meta(BOXES[0])
    body = binary_batch([(twice, healthy(1)), (twice, healthy(2))])
    codes = [r["status_code"] for r in post_batch(client, keys["ingest"], body).json()["results"]]
    assert codes == [201, 409]
    assert row_counts(app)["windows"] == 1


def test_windows_of_one_axlebox_fold_into_health_in_recording_order(
    app: FastAPI, client: TestClient, keys: dict[str, str], train: dict
) -> None:
    """Sent newest first, they are folded oldest first: the last window is the newest, and
    three outer-race windows in a row raise the alarm as they would one request at a time."""
    windows = [(meta(BOXES[0], index=i), outer_race_fault(i)) for i in (2, 1, 0)]
    results = post_batch(client, keys["ingest"], binary_batch(windows)).json()["results"]
    assert [r["status_code"] for r in results] == [201] * 3
    assert results[0]["window"]["health"] == "alarm"  # the newest, folded last
    with app.state.sessions() as session:
        health = session.get(AxleboxHealth, BOXES[0])
        assert health is not None
        assert health.state == "alarm" and health.last_window_id == windows[0][0]["window_id"]
        faults = session.scalars(select(DiagnosisRecord.fault)).all()
    assert faults == ["outer"] * 3


@pytest.mark.parametrize(
    ("body", "field"),
    [
        (b"\x01\x00", "body"),
        ((100).to_bytes(4, "little") + b'{"windows": []}', "body"),
        ((5).to_bytes(4, "little") + b"{nope", "header"),
        ((2).to_bytes(4, "little") + b"[]", "header.windows"),
        ((15).to_bytes(4, "little") + b'{"windows": []}', "header.windows"),
        (
            (32).to_bytes(4, "little") + b'{"windows": [{"n_samples": -1}]}',
            "header.windows.0.n_samples",
        ),
    ],
)
def test_malformed_binary_batches_are_refused_whole(
    app: FastAPI, client: TestClient, keys: dict[str, str], train: dict, body: bytes, field: str
) -> None:
    response = post_batch(client, keys["ingest"], body)
    assert response.status_code == 422, response.text
    assert response.json()["error"]["details"][0]["field"] == field
    assert row_counts(app)["windows"] == 0


def test_samples_that_do_not_match_the_header_refuse_the_whole_batch(
    app: FastAPI, client: TestClient, keys: dict[str, str], train: dict
) -> None:
    body = binary_batch(car())
    for wrong in (body[:-4], body + b"\x00\x00\x00\x00", body[:-2]):
        response = post_batch(client, keys["ingest"], wrong)
        assert response.status_code == 422
        assert "bytes follow it" in response.json()["error"]["message"]
    assert row_counts(app)["windows"] == 0


def test_batch_size_content_type_query_and_key_are_checked(
    app: FastAPI, client: TestClient, keys: dict[str, str], train: dict
) -> None:
    too_many = [
        (meta(BOXES[i % 8], index=i), healthy(i, 0.05)) for i in range(MAX_BATCH_WINDOWS + 1)
    ]
    response = post_batch(client, keys["ingest"], binary_batch(too_many))
    assert response.status_code == 422 and str(MAX_BATCH_WINDOWS) in response.text
    empty = client.post(BATCH, json={"windows": []}, headers=headers(keys["ingest"]))
    assert empty.status_code == 422
    extra = client.post(BATCH, json={"windows": [], "x": 1}, headers=headers(keys["ingest"]))
    assert extra.status_code == 422 and extra.json()["error"]["details"][0]["field"] == "x"
    text = client.post(
        BATCH, content=b"x", headers={**headers(keys["ingest"]), "Content-Type": "text/plain"}
    )
    assert text.status_code == 415
    query = client.post(
        BATCH,
        params={"axlebox_id": BOXES[0]},
        content=binary_batch(car()),
        headers={**headers(keys["ingest"]), "Content-Type": "application/octet-stream"},
    )
    assert query.status_code == 422
    assert query.json()["error"]["details"][0]["field"] == "query.axlebox_id"
    assert post_batch(client, keys["read"], binary_batch(car())).status_code == 403
    assert client.post(BATCH, content=binary_batch(car())).status_code == 401
    assert row_counts(app)["windows"] == 0


def test_windows_of_one_bearing_in_one_batch_all_teach_its_baseline(
    app: FastAPI, client: TestClient, keys: dict[str, str], train: dict
) -> None:
    windows = [(meta(BOXES[0], index=i), healthy(20 + i)) for i in range(4)]
    results = post_batch(client, keys["ingest"], binary_batch(windows)).json()["results"]
    assert [r["status_code"] for r in results] == [201] * 4
    with app.state.sessions() as session:
        health = session.get(AxleboxHealth, BOXES[0])
        bearing = session.scalars(
            select(BearingInstallation).where(BearingInstallation.axlebox_id == BOXES[0])
        ).one()
        assert health is not None
        assert [v[1] for v in health.recent] == [m["window_id"] for m, _ in reversed(windows)]
        assert bearing.baseline_n == 4


def test_a_copy_refused_first_does_not_decide_for_a_later_valid_copy(
    app: FastAPI, client: TestClient, keys: dict[str, str], train: dict
) -> None:
    """The same id first for an unknown axlebox (404), then for a known one: the second copy
    is taken as its own request would be."""
    twice = meta("T09-C1-B1-A1-L")
    body = binary_batch([(twice, healthy(1)), ({**twice, "axlebox_id": BOXES[0]}, healthy(1))])
    codes = [r["status_code"] for r in post_batch(client, keys["ingest"], body).json()["results"]]
    assert codes == [404, 201]
    assert row_counts(app)["windows"] == 1


def test_an_id_stored_meanwhile_with_other_content_fails_alone(
    app: FastAPI,
    client: TestClient,
    keys: dict[str, str],
    train: dict,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Another request stores one of the batch's ids (with other samples) while the batch is
    being diagnosed: the shared transaction fails on the key, and each window is then stored
    on its own: that one answers 409, the others 201."""
    from backend.services import batch
    from backend.services.health import HealthPolicy
    from backend.services.ingestion import Limits, ingest_window, parse_binary_window

    windows = car()
    raced = windows[3][0]
    diagnose = batch.diagnose_window

    def racing_diagnosis(data: Any, slot: Any, shaft_hz: float) -> Any:
        if str(data.meta.window_id) == raced["window_id"]:
            other = parse_binary_window(
                {k: str(v) for k, v in raced.items()},
                (healthy(99) + 1.0).astype("<f4").tobytes(),
                Limits(),
            )
            ingest_window(app.state.sessions, other, HealthPolicy())
        return diagnose(data, slot, shaft_hz)

    monkeypatch.setattr(batch, "diagnose_window", racing_diagnosis)
    results = post_batch(client, keys["ingest"], binary_batch(windows)).json()["results"]
    assert [r["status_code"] for r in results] == [201, 201, 201, 409, 201, 201, 201, 201]
    assert results[3]["error"]["details"][0]["field"] == "window_id"
    assert row_counts(app) == {"windows": 8, "raw": 8, "diagnoses": 8}
