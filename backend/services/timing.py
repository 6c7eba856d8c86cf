"""Where an ingestion request's CPU time goes, for its ``Server-Timing`` header (W3C Server
Timing): ``work`` is the thread CPU time of the request's work in its ingestion thread
(parsing, diagnosis, storage), ``detect`` the part spent in ``backend.detection.diagnose``,
both in ms. Thread CPU time, not wall time: waiting for the database or for the GIL does not
count, so the two can be compared with each other and with the process's CPU time.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

_active = threading.local()


@dataclass
class CpuTimings:
    """Thread CPU seconds of one request's work and of its diagnoses."""

    work_s: float = 0.0
    detect_s: float = 0.0

    def header(self) -> str:
        """The ``Server-Timing`` header value (durations in ms)."""
        return (
            f'work;dur={self.work_s * 1e3:.3f};desc="ingestion thread CPU", '
            f'detect;dur={self.detect_s * 1e3:.3f};desc="diagnosis CPU"'
        )


@contextmanager
def cpu_timings(timings: CpuTimings) -> Iterator[CpuTimings]:
    """Add to ``timings`` the thread CPU time of the block and of the diagnoses run in it on
    this thread; a nested ``cpu_timings`` block's diagnoses count in the nested timings only
    (its work counts in both)."""
    outer = getattr(_active, "timings", None)
    _active.timings = timings
    started = time.thread_time()
    try:
        yield timings
    finally:
        timings.work_s += time.thread_time() - started
        _active.timings = outer


@contextmanager
def detection_timed() -> Iterator[None]:
    """Count the block's thread CPU time as diagnosis in the innermost enclosing
    ``cpu_timings`` of this thread (nowhere if there is none)."""
    timings = getattr(_active, "timings", None)
    started = time.thread_time()
    try:
        yield
    finally:
        if timings is not None:
            timings.detect_s += time.thread_time() - started
