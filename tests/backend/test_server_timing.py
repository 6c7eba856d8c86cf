"""The Server-Timing header of the ingestion routes: the thread CPU time of the request's
work and of its diagnoses (``backend.services.timing``)."""

from __future__ import annotations

import re
import threading

import numpy as np
import pytest
from fastapi.testclient import TestClient

from backend.services.timing import CpuTimings, cpu_timings, detection_timed
from tests.backend.conftest import headers, window_json
from tests.backend.signals import healthy
from tests.backend.test_batch_ingestion import BOXES, binary_batch, car, meta, post_batch
from tests.backend.test_ingestion import WINDOWS

ENTRY = re.compile(r'^(\w+);dur=([0-9.]+);desc="[^"]*"$')


def timings_of(header: str) -> dict[str, float]:
    """The durations (ms) of a Server-Timing header, by metric name."""
    out = {}
    for entry in header.split(", "):
        match = ENTRY.match(entry)
        assert match, f"malformed Server-Timing entry {entry!r} in {header!r}"
        out[match.group(1)] = float(match.group(2))
    return out


def test_a_diagnosed_window_reports_its_diagnosis_cpu_within_the_work(
    client: TestClient, keys: dict[str, str], train: dict
) -> None:
    body = window_json(healthy(1))
    response = client.post(WINDOWS, json=body, headers=headers(keys["ingest"]))
    assert response.status_code == 201, response.text
    timings = timings_of(response.headers["Server-Timing"])
    assert set(timings) == {"work", "detect"}
    assert 0 < timings["detect"] <= timings["work"]
    again = client.post(WINDOWS, json=body, headers=headers(keys["ingest"]))
    assert again.status_code == 200, again.text
    timings = timings_of(again.headers["Server-Timing"])
    assert 0 <= timings["detect"] <= timings["work"] and timings["work"] > 0


def test_a_batch_reports_the_cpu_of_all_its_diagnoses_and_none_when_none_ran(
    client: TestClient, keys: dict[str, str], train: dict
) -> None:
    stored = post_batch(client, keys["ingest"], binary_batch(car()))
    assert stored.status_code == 200, stored.text
    timings = timings_of(stored.headers["Server-Timing"])
    assert 0 < timings["detect"] <= timings["work"]
    unknown = [(meta(box.replace("T01", "T99")), healthy(i)) for i, box in enumerate(BOXES)]
    refused = post_batch(client, keys["ingest"], binary_batch(unknown))
    assert refused.status_code == 200, refused.text
    assert {r["status_code"] for r in refused.json()["results"]} == {404}
    timings = timings_of(refused.headers["Server-Timing"])
    assert timings["detect"] == 0 and timings["work"] > 0


def busy() -> None:
    """Some CPU work (a diagnosis stand-in)."""
    np.sort(np.random.default_rng(0).normal(size=200_000))


def diagnosis_elsewhere() -> None:
    with detection_timed():
        busy()


def test_a_diagnosis_counts_in_the_innermost_timings_of_its_own_thread_only() -> None:
    outer, inner = CpuTimings(), CpuTimings()
    with cpu_timings(outer):
        with cpu_timings(inner), detection_timed():
            busy()
        other = threading.Thread(target=diagnosis_elsewhere)
        other.start()
        other.join()
        assert outer.detect_s == 0  # neither the inner block's nor the other thread's
        diagnosis_elsewhere()
    assert 0 < inner.detect_s <= inner.work_s <= outer.work_s
    assert 0 < outer.detect_s <= outer.work_s
    seen = (CpuTimings(**vars(inner)), CpuTimings(**vars(outer)))
    diagnosis_elsewhere()  # outside any cpu_timings: counted nowhere, no error
    assert (inner, outer) == seen
    assert CpuTimings().header() == (
        'work;dur=0.000;desc="ingestion thread CPU", detect;dur=0.000;desc="diagnosis CPU"'
    )


def test_a_failing_block_still_counts_its_work_and_restores_the_enclosing_timings() -> None:
    outer, failed = CpuTimings(), CpuTimings()
    with cpu_timings(outer):
        with pytest.raises(ValueError), cpu_timings(failed):
            busy()
            raise ValueError("refused")
        diagnosis_elsewhere()
    assert failed.work_s > 0 and failed.detect_s == 0
    assert outer.detect_s > 0  # counted in the enclosing timings again after the failure
