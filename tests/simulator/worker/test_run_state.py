"""A restarted real-time run resumes on the same clock; --fast and finished runs start anew."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from simulator.worker.fleet import load_fleet
from simulator.worker.run_state import RUN_FILE, resume_or_start

NOW = 1_800_000_000.0


def test_a_restart_within_the_run_keeps_the_epoch_and_skips_the_time_it_was_down(
    tmp_path: Path,
) -> None:
    fleet = replace(load_fleet("demo"), duration_s=1800.0)  # a window every 10 s
    clock, first = resume_or_start(fleet, tmp_path, realtime=True, now_s=NOW)
    assert (clock.epoch_s, first) == (NOW, 0)
    clock, first = resume_or_start(fleet, tmp_path, realtime=True, now_s=NOW + 125.0)
    assert clock.epoch_s == NOW and first == 13  # t0 = 130 s, the first not yet begun


def test_a_finished_run_or_another_fleet_starts_a_new_run(tmp_path: Path) -> None:
    fleet = replace(load_fleet("demo"), duration_s=1800.0)
    resume_or_start(fleet, tmp_path, realtime=True, now_s=NOW)
    clock, first = resume_or_start(fleet, tmp_path, realtime=True, now_s=NOW + 1800.0)
    assert (clock.epoch_s, first) == (NOW + 1800.0, 0)
    other = replace(fleet, name="other")
    clock, first = resume_or_start(other, tmp_path, realtime=True, now_s=NOW + 1900.0)
    assert (clock.epoch_s, first) == (NOW + 1900.0, 0)


def test_a_fast_run_starts_anew_and_forgets_the_real_time_one(tmp_path: Path) -> None:
    fleet = replace(load_fleet("demo"), duration_s=1800.0)
    resume_or_start(fleet, tmp_path, realtime=True, now_s=NOW)
    clock, first = resume_or_start(fleet, tmp_path, realtime=False, now_s=NOW + 10.0)
    assert (clock.epoch_s, first) == (NOW + 10.0 - 1800.0, 0)
    assert not (tmp_path / RUN_FILE).exists()
