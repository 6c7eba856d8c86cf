"""Delivery of one car's queue: oldest window first, each when it is due, never dropped.

A sender thread posts the head of its queue once its ``due_at`` has come, removes it when
the backend has it (201, or 200 for a re-send), sets it aside when the backend refuses it
for good, and keeps it on disk while the backend is unreachable (the client retries).

Stopping, in two steps: after ``stop`` the sender still delivers every window already due
at the stop (windows simulated ahead of it never happened and are discarded); ``abort``
ends the delivery at once and leaves the rest on disk for the next start.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable

from simulator.worker.delivery import BackendClient, BackendRefused, Outcome, Stopped
from simulator.worker.disk_queue import DiskQueue
from simulator.worker.pacing import wait_until
from simulator.worker.progress import DeliveryStats

log = logging.getLogger("axlewatch.worker")

IDLE_POLL_S = 0.05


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
        head = queue.peek()
        if head is None:
            if production_done():
                return
            signals.abort.wait(IDLE_POLL_S)
            continue
        path, window = head
        if window.due_at > signals.stopped_at:
            queue.remove(path)
            stats.add("discarded")
            continue
        if not wait_until(window.due_at, signals.stop):
            continue  # stopped while waiting: re-check the head against the stop time
        try:
            outcome = client.post_window(window)
        except Stopped:
            return
        except BackendRefused as exc:
            kept = queue.set_aside(path)
            stats.add("failed")
            log.error(
                "backend refused window %s of %s: %s (kept in %s)",
                window.window_id,
                window.axlebox_id,
                exc,
                kept,
            )
            continue
        queue.remove(path)
        stats.add("sent" if outcome is Outcome.STORED else "duplicates")
