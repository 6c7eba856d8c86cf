"""The run's clock: run time (s from the start of the run) against wall-clock POSIX time.

Real time: run time 0 is the moment the run starts, so a window is sent when a train would
have finished recording it. ``--fast``: the whole run is placed just before the start
(run time 0 = start − duration), so every window is due at once and carries a past
timestamp, as if the run had been recorded and was being uploaded.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass
from datetime import UTC, datetime


@dataclass(frozen=True)
class RunClock:
    """``epoch_s``: the POSIX time of run time 0."""

    epoch_s: float
    realtime: bool

    @classmethod
    def start(cls, duration_s: float, realtime: bool, now_s: float | None = None) -> RunClock:
        now = time.time() if now_s is None else now_s
        return cls(now if realtime else now - duration_s, realtime)

    def posix_s(self, run_t_s: float) -> float:
        return self.epoch_s + run_t_s

    def iso(self, run_t_s: float) -> str:
        """ISO 8601 UTC time of run time ``run_t_s``, to the microsecond."""
        moment = datetime.fromtimestamp(self.posix_s(run_t_s), tz=UTC)
        return moment.isoformat(timespec="microseconds").replace("+00:00", "Z")


def wait_until(posix_s: float, stop: threading.Event) -> bool:
    """Sleep until ``posix_s``; returns False at once if ``stop`` is set before then."""
    while True:
        remaining = posix_s - time.time()
        if remaining <= 0:
            return True
        if stop.wait(min(remaining, 1.0)):
            return False
