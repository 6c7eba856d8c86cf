"""Where a real-time run stands, kept beside its queue so a restarted worker resumes it.

A real-time run is a function of the wall clock: run time t = now − epoch. The epoch is
saved in ``run.json`` in the queue directory; a worker started again with the same fleet
before the run's end takes the same epoch and goes on with the first window not yet begun,
so defects keep growing where they were and the windows of the time it was down are simply
not recorded (as on a train whose sensor unit was off). ``--fast`` runs always start anew.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

from simulator.worker.fleet import Fleet
from simulator.worker.pacing import RunClock

RUN_FILE = "run.json"


def resume_or_start(
    fleet: Fleet, queue_root: Path, realtime: bool, now_s: float | None = None
) -> tuple[RunClock, int]:
    """The run's clock and the index of its first window still to simulate."""
    now = time.time() if now_s is None else now_s
    path = queue_root / RUN_FILE
    if realtime and path.is_file():
        saved = json.loads(path.read_text())
        epoch = float(saved["epoch_s"])
        if saved.get("fleet") == fleet.name and now < epoch + fleet.duration_s:
            next_index = max(0, math.ceil((now - epoch) / fleet.sensor.period_s))
            return RunClock(epoch, realtime=True), next_index
    clock = RunClock.start(fleet.duration_s, realtime, now_s=now)
    if realtime:
        queue_root.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps({"fleet": fleet.name, "epoch_s": clock.epoch_s}) + "\n")
    else:
        path.unlink(missing_ok=True)
    return clock, 0
