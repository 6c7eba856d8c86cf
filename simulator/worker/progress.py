"""Counters of a worker run and its one-line progress report."""

from __future__ import annotations

import threading
from dataclasses import dataclass, field


@dataclass
class DeliveryStats:
    """What happened to the windows (one axlebox window each), updated by the senders."""

    sent: int = 0  # stored by the backend (201)
    duplicates: int = 0  # the backend had them already (200): idempotent re-sends
    failed: int = 0  # refused for good (4xx), set aside in failed/
    discarded: int = 0  # simulated ahead of a stop, never due
    retries: int = 0
    lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    def add(self, name: str, n: int = 1) -> None:
        with self.lock:
            setattr(self, name, getattr(self, name) + n)


@dataclass(frozen=True)
class Snapshot:
    """The state of a run at one moment."""

    simulated: int  # axlebox windows simulated
    run_s: float  # run time simulated by every car since this start (s)
    wall_s: float  # wall time since the start (s)
    sent: int
    duplicates: int
    queued: int
    failed: int
    discarded: int
    retries: int


def progress_line(s: Snapshot) -> str:
    """``simulated 96 windows (run 120 s in 31 s wall, 3.87× real time) | sent 88 ...``."""
    ratio = s.run_s / s.wall_s if s.wall_s > 0 else 0.0
    line = (
        f"simulated {s.simulated} windows (run {s.run_s:.0f} s in {s.wall_s:.0f} s wall, "
        f"{ratio:.2f}× real time) | sent {s.sent} | queued {s.queued} | failed {s.failed}"
    )
    if s.duplicates:
        line += f" | re-sent {s.duplicates}"
    if s.retries:
        line += f" | retries {s.retries}"
    if s.discarded:
        line += f" | discarded {s.discarded}"
    return line
