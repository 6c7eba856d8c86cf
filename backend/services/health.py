"""Health of an axlebox after each diagnosed window: baseline learning, alarms, state.

Every diagnosed window votes: for each fault type, "in alarm with this fault"; for the
warning, "at warning or above". The health row keeps the votes of the current bearing's
newest K windows (by recording time, so late windows fall into place);
:mod:`backend.services.hysteresis` turns them into raised/cleared alarms and an
active/inactive warning. All of it happens under a lock on the health row.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session

from backend.models import (
    Alarm,
    Axlebox,
    AxleboxHealth,
    BearingInstallation,
    DiagnosisRecord,
    Window,
    utc_now,
)
from backend.services.baseline import update_statistics
from backend.services.hysteresis import HysteresisPolicy, next_active

FAULT_TYPES = ("outer", "inner")
LEVEL = {"ok": 0, "warning": 1, "alarm": 2}

Vote = tuple[str, str, str]  # window id, status, fault


@dataclass(frozen=True)
class HealthPolicy:
    """Hysteresis of alarms and warnings, and the size of the baseline."""

    hysteresis: HysteresisPolicy = field(default_factory=HysteresisPolicy)
    baseline_windows: int = 10


def scores_of(indicators: dict[str, Any]) -> dict[str, float]:
    """Indicator name -> score."""
    return {name: float(ind["score"]) for name, ind in indicators.items()}


def _evidence(record: DiagnosisRecord) -> dict[str, Any]:
    scores = scores_of(record.indicators)
    return {
        "status": record.status,
        "confidence": record.confidence,
        "indicators": record.indicators,
        "max_score": max(scores.values(), default=0.0),
    }


def _learn_baseline(bearing: BearingInstallation, record: DiagnosisRecord, target: int) -> None:
    if record.status != "ok" or bearing.baseline_n >= target:
        return
    bearing.baseline_statistics = update_statistics(
        bearing.baseline_statistics,
        bearing.baseline_n,
        record.features,
        scores_of(record.indicators),
    )
    bearing.baseline_n += 1


def _add_vote(health: AxleboxHealth, window: Window, record: DiagnosisRecord, k: int) -> list[Vote]:
    """Insert this window's vote by recording time, keep the newest ``k``; newest first."""
    entry = [window.recorded_at.timestamp(), window.id, record.status, record.fault]
    recent = sorted([*health.recent, entry], key=lambda v: (v[0], v[1]), reverse=True)[:k]
    health.recent = recent
    return [(v[1], v[2], v[3]) for v in recent]


def _next_alarm(
    session: Session,
    alarm: Alarm | None,
    fault: str,
    votes: list[Vote],
    train_id: str,
    window: Window,
    record: DiagnosisRecord,
    policy: HysteresisPolicy,
) -> Alarm | None:
    """The open alarm of ``fault`` after this window: raised, updated, kept, or None (cleared)."""
    exceeded = [status == "alarm" and f == fault for _, status, f in votes]
    active = next_active(exceeded, alarm is not None, policy)
    now = utc_now()
    if alarm is None and active:
        exceeding = [wid for (wid, _, _), e in zip(votes, exceeded, strict=True) if e]
        alarm = Alarm(
            axlebox_id=window.axlebox_id,
            train_id=train_id,
            fault=fault,
            state="open",
            raised_at=now,
            first_window_id=exceeding[-1],
            last_window_id=exceeding[0],
            n_windows=len(exceeding),
            evidence=_evidence(record),
        )
        session.add(alarm)
    elif alarm is not None and not active:
        alarm.state, alarm.cleared_at, alarm.clear_reason = "cleared", now, "recovered"
        return None
    elif alarm is not None and record.status == "alarm" and record.fault == fault:
        alarm.last_window_id = window.id
        alarm.n_windows += 1
        evidence = _evidence(record)
        evidence["max_score"] = max(evidence["max_score"], alarm.evidence.get("max_score", 0.0))
        alarm.evidence = evidence
    return alarm


def update_health(
    session: Session, window: Window, record: DiagnosisRecord, policy: HealthPolicy
) -> tuple[str, list[int]]:
    """Fold one newly stored diagnosis into baseline, alarms and health state.

    Returns the axlebox's health state and the ids of its open alarms. A window of a
    bearing that has been replaced meanwhile is stored but changes neither.
    """
    health, bearing, train_id = session.execute(
        select(AxleboxHealth, BearingInstallation, Axlebox.train_id)
        .join(Axlebox, Axlebox.id == AxleboxHealth.axlebox_id)
        .join(BearingInstallation, BearingInstallation.id == window.bearing_id)
        .where(AxleboxHealth.axlebox_id == window.axlebox_id)
        .with_for_update(of=AxleboxHealth)
    ).one()
    open_alarms: dict[str, Alarm] = {}
    if health.state == "alarm":  # the state is "alarm" exactly while alarms are open
        query = select(Alarm).where(Alarm.axlebox_id == window.axlebox_id, Alarm.state == "open")
        open_alarms = {a.fault: a for a in session.scalars(query)}
    if bearing.removed_at is not None:
        return health.state, sorted(a.id for a in open_alarms.values())
    _learn_baseline(bearing, record, policy.baseline_windows)
    votes = _add_vote(health, window, record, policy.hysteresis.k)
    for fault in FAULT_TYPES:
        alarm = _next_alarm(
            session,
            open_alarms.pop(fault, None),
            fault,
            votes,
            train_id,
            window,
            record,
            policy.hysteresis,
        )
        if alarm is not None:
            open_alarms[fault] = alarm
    warnings = [LEVEL[status] >= 1 for _, status, _ in votes]
    health.warning_active = next_active(warnings, health.warning_active, policy.hysteresis)
    state = "alarm" if open_alarms else "warning" if health.warning_active else "ok"
    if state != health.state:
        health.state, health.since = state, utc_now()
    if health.last_window_at is None or window.recorded_at >= health.last_window_at:
        health.last_window_id = window.id
        health.last_window_at = window.recorded_at
        health.last_status = record.status
        health.last_fault = record.fault
        health.last_scores = scores_of(record.indicators)
        health.last_features = record.features
    session.flush()
    return health.state, sorted(a.id for a in open_alarms.values())


def open_alarm_ids(session: Session, axlebox_id: str) -> list[int]:
    """Ids of the axlebox's open alarms."""
    return list(
        session.scalars(
            select(Alarm.id)
            .where(Alarm.axlebox_id == axlebox_id, Alarm.state == "open")
            .order_by(Alarm.id)
        )
    )
