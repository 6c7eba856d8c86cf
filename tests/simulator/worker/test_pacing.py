"""The run clock: real time starts now, --fast places the whole run in the past."""

from __future__ import annotations

import threading
import time

from simulator.worker.pacing import RunClock, wait_until


def test_real_time_run_starts_now_and_fast_run_ends_now() -> None:
    now = 1_800_000_000.0
    realtime = RunClock.start(600.0, realtime=True, now_s=now)
    fast = RunClock.start(600.0, realtime=False, now_s=now)
    assert realtime.posix_s(10.0) == now + 10.0
    assert fast.posix_s(600.0) == now
    assert realtime.iso(0.5) == "2027-01-15T08:00:00.500000Z"


def test_wait_until_returns_early_on_stop() -> None:
    stop = threading.Event()
    threading.Timer(0.05, stop.set).start()
    started = time.monotonic()
    assert wait_until(time.time() + 30.0, stop) is False
    assert time.monotonic() - started < 5.0
    assert wait_until(time.time() - 1.0, stop) is True
