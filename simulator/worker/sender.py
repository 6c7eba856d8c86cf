"""Delivery of one car's queue: oldest windows first, each when it is due, never dropped.

A sender thread posts the windows at the head of its queue once they are due, in one batch
(the car's 8 axleboxes are recorded at the same instant, so they come due together; at most
``BATCH_WINDOWS``), removes each window the backend has (201, or 200 for a re-send), sets
aside each it refuses for good, and keeps them all on disk while the backend is unreachable
(the client retries the batch; the window ids make that idempotent).

Stopping, in two steps: after ``stop`` the sender still delivers every window already due
at the stop (windows simulated ahead of it never happened and are discarded); ``abort``
ends the delivery at once and leaves the rest on disk for the next start.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from pathlib import Path

from simulator.worker.delivery import BackendClient, BackendRefused, Outcome, Stopped
from simulator.worker.disk_queue import DiskQueue, SensorWindow
from simulator.worker.pacing import wait_until
from simulator.worker.progress import DeliveryStats

log = logging.getLogger("axlewatch.worker")

IDLE_POLL_S = 0.05
BATCH_WINDOWS = 64  # the backend's limit per batch


class StopSignal:
    """The two stop steps shared by the run: ``stop`` (with its time) and ``abort``."""

    def __init__(self) -> None:
        self.stop = threading.Event()
        self.abort = threading.Event()
        self.stopped_at = float("inf")

    def request_stop(self) -> None:
        if not self.stop.is_set():
            self.stopped_at = time.time()
            self.stop.set()


def deliver(
    queue: DiskQueue,
    client: BackendClient,
    stats: DeliveryStats,
    signals: StopSignal,
    production_done: Callable[[], bool],
) -> None:
    """Deliver ``queue`` until it is empty and production has ended, or until aborted."""
    while not signals.abort.is_set():
        head = queue.peek(BATCH_WINDOWS)
        if not head:
            if production_done():
                return
            signals.abort.wait(IDLE_POLL_S)
            continue
        path, window = head[0]
        if window.due_at > signals.stopped_at:
            queue.remove(path)
            stats.add("discarded")
            continue
        if not wait_until(window.due_at, signals.stop):
            continue  # stopped while waiting: re-check the head against the stop time
        due = _due(head, min(time.time(), signals.stopped_at))
        try:
            try:
                outcomes = client.post_windows([w for _, w in due])
            except BackendRefused as exc:  # the batch as a whole: each window is tried alone
                log.error("backend refused a batch of %d windows: %s", len(due), exc)
                outcomes = [_post_one(client, w) for _, w in due]
        except Stopped:
            return
        for (path, window), outcome in zip(due, outcomes, strict=True):
            if isinstance(outcome, BackendRefused):
                kept = queue.set_aside(path)
                stats.add("failed")
                log.error(
                    "backend refused window %s of %s: %s (kept in %s)",
                    window.window_id,
                    window.axlebox_id,
                    outcome,
                    kept,
                )
                continue
            queue.remove(path)
            stats.add("sent" if outcome is Outcome.STORED else "duplicates")


def _due(head: list[tuple[Path, SensorWindow]], until: float) -> list[tuple[Path, SensorWindow]]:
    """The leading windows of ``head`` due by ``until`` (POSIX s); the first always is."""
    due = head[:1]
    for item in head[1:]:
        if item[1].due_at > until:
            break
        due.append(item)
    return due


def _post_one(client: BackendClient, window: SensorWindow) -> Outcome | BackendRefused:
    try:
        return client.post_window(window)
    except BackendRefused as exc:
        return exc
