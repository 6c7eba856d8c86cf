"""Health of an axlebox after each diagnosed window: baseline learning, alarms, state.

Every diagnosed window votes: for each fault type, "in alarm with this fault"; for the
warning, "at warning or above". The health row keeps the votes of the current bearing's
newest K windows (by recording time, so late windows fall into place);
:mod:`backend.services.hysteresis` turns them into raised/cleared alarms and an
active/inactive warning. All of it happens under a lock on the health row.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, cast

from sqlalchemy import Connection, Table, bindparam, insert, select, update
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
from backend.services.hysteresis import HysteresisPolicy, WarningPolicy, next_active, next_warning

FAULT_TYPES = ("outer", "inner")
LEVEL = {"ok": 0, "warning": 1, "alarm": 2}

Vote = tuple[str, str, str]  # window id, status, fault
HEALTH = cast(Table, AxleboxHealth.__table__)
BEARINGS = cast(Table, BearingInstallation.__table__)
AXLEBOXES = cast(Table, Axlebox.__table__)
ALARMS = cast(Table, Alarm.__table__)


@dataclass(frozen=True)
class HealthPolicy:
    """Hysteresis of alarms (``hysteresis``) and of the warning (``warning``), and the size of
    the baseline."""

    hysteresis: HysteresisPolicy = field(default_factory=HysteresisPolicy)
    warning: WarningPolicy = field(default_factory=WarningPolicy)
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


def _baseline_values(
    baseline_n: int, statistics: dict[str, Any], record: DiagnosisRecord, target: int
) -> dict[str, Any]:
    """The bearing's new baseline columns after this window (none once it has ``target``)."""
    if record.status != "ok" or baseline_n >= target:
        return {}
    scores = scores_of(record.indicators)
    return {
        "baseline_statistics": update_statistics(statistics, baseline_n, record.features, scores),
        "baseline_n": baseline_n + 1,
    }


def _add_vote(recent: list[list[Any]], window: Window, record: DiagnosisRecord, k: int) -> list:
    """``recent`` with this window's vote inserted by recording time, the newest ``k``,
    newest first."""
    entry = [window.recorded_at.timestamp(), window.id, record.status, record.fault]
    return sorted([*recent, entry], key=lambda v: (v[0], v[1]), reverse=True)[:k]


@dataclass(frozen=True)
class OpenAlarm:
    """What the health update needs of an open alarm."""

    id: int
    n_windows: int
    evidence: dict[str, Any]


# Statements built once: building and hashing a statement costs more than running it.
LOCK_HEALTH = (
    select(
        HEALTH.c.state,
        HEALTH.c.warning_active,
        HEALTH.c.recent,
        HEALTH.c.last_window_at,
        BEARINGS.c.removed_at,
        BEARINGS.c.baseline_n,
        BEARINGS.c.baseline_statistics,
        AXLEBOXES.c.train_id,
    )
    .select_from(HEALTH)
    .join(AXLEBOXES, AXLEBOXES.c.id == HEALTH.c.axlebox_id)
    .join(BEARINGS, BEARINGS.c.id == bindparam("bearing_id"))
    .where(HEALTH.c.axlebox_id == bindparam("axlebox_id"))
    .with_for_update(of=HEALTH)
)
OPEN_ALARMS = select(ALARMS.c.fault, ALARMS.c.id, ALARMS.c.n_windows, ALARMS.c.evidence).where(
    ALARMS.c.axlebox_id == bindparam("axlebox_id"), ALARMS.c.state == "open"
)
RAISE_ALARM = insert(ALARMS).returning(ALARMS.c.id)
# the SET clause is made of the other parameters of each execution
UPDATE_ALARM = update(ALARMS).where(ALARMS.c.id == bindparam("key"))
UPDATE_HEALTH = update(HEALTH).where(HEALTH.c.axlebox_id == bindparam("key"))
UPDATE_BEARING = update(BEARINGS).where(BEARINGS.c.id == bindparam("key"))


def _next_alarm(
    connection: Connection,
    alarm: OpenAlarm | None,
    fault: str,
    votes: list[Vote],
    train_id: str,
    window: Window,
    record: DiagnosisRecord,
    policy: HysteresisPolicy,
) -> OpenAlarm | None:
    """The open alarm of ``fault`` after this window: raised, updated, kept, or None (cleared)."""
    exceeded = [status == "alarm" and f == fault for _, status, f in votes]
    active = next_active(exceeded, alarm is not None, policy)
    if alarm is None and active:
        exceeding = [wid for (wid, _, _), e in zip(votes, exceeded, strict=True) if e]
        evidence = _evidence(record)
        alarm_id = connection.execute(
            RAISE_ALARM,
            {
                "axlebox_id": window.axlebox_id,
                "train_id": train_id,
                "fault": fault,
                "state": "open",
                "raised_at": utc_now(),
                "first_window_id": exceeding[-1],
                "last_window_id": exceeding[0],
                "n_windows": len(exceeding),
                "evidence": evidence,
            },
        ).scalar_one()
        return OpenAlarm(alarm_id, len(exceeding), evidence)
    if alarm is not None and not active:
        cleared = {"state": "cleared", "cleared_at": utc_now(), "clear_reason": "recovered"}
        connection.execute(UPDATE_ALARM, {"key": alarm.id, **cleared})
        return None
    if alarm is not None and record.status == "alarm" and record.fault == fault:
        evidence = _evidence(record)
        evidence["max_score"] = max(evidence["max_score"], alarm.evidence.get("max_score", 0.0))
        n_windows = alarm.n_windows + 1
        connection.execute(
            UPDATE_ALARM,
            {
                "key": alarm.id,
                "last_window_id": window.id,
                "n_windows": n_windows,
                "evidence": evidence,
            },
        )
        return OpenAlarm(alarm.id, n_windows, evidence)
    return alarm


def update_health(
    connection: Connection, window: Window, record: DiagnosisRecord, policy: HealthPolicy
) -> tuple[str, list[int]]:
    """Fold one newly stored diagnosis into baseline, alarms and health state.

    Returns the axlebox's health state and the ids of its open alarms. A window of a
    bearing that has been replaced meanwhile is stored but changes neither. Core statements
    (the ingestion hot path): one locking SELECT, the open alarms only while the state is
    ``alarm``, one UPDATE of the health row, one of the bearing while its baseline learns.
    """
    row = connection.execute(
        LOCK_HEALTH, {"axlebox_id": window.axlebox_id, "bearing_id": window.bearing_id}
    ).one()
    open_alarms: dict[str, OpenAlarm] = {}
    if row.state == "alarm":  # the state is "alarm" exactly while alarms are open
        rows = connection.execute(OPEN_ALARMS, {"axlebox_id": window.axlebox_id})
        open_alarms = {fault: OpenAlarm(i, n, evidence) for fault, i, n, evidence in rows}
    if row.removed_at is not None:
        return row.state, sorted(a.id for a in open_alarms.values())
    baseline = _baseline_values(
        row.baseline_n, row.baseline_statistics, record, policy.baseline_windows
    )
    if baseline:
        connection.execute(UPDATE_BEARING, {"key": window.bearing_id, **baseline})
    recent = _add_vote(row.recent, window, record, policy.hysteresis.k)
    votes: list[Vote] = [(v[1], v[2], v[3]) for v in recent]
    for fault in FAULT_TYPES:
        alarm = _next_alarm(
            connection,
            open_alarms.pop(fault, None),
            fault,
            votes,
            row.train_id,
            window,
            record,
            policy.hysteresis,
        )
        if alarm is not None:
            open_alarms[fault] = alarm
    warnings = [LEVEL[status] >= 1 for _, status, _ in votes]
    warning_active = next_warning(warnings, row.warning_active, policy.warning)
    state = "alarm" if open_alarms else "warning" if warning_active else "ok"
    values: dict[str, Any] = {"recent": recent, "warning_active": warning_active}
    if state != row.state:
        values.update(state=state, since=utc_now())
    if row.last_window_at is None or window.recorded_at >= row.last_window_at:
        values.update(
            last_window_id=window.id,
            last_window_at=window.recorded_at,
            last_status=record.status,
            last_fault=record.fault,
            last_scores=scores_of(record.indicators),
            last_features=record.features,
        )
    connection.execute(UPDATE_HEALTH, {"key": window.axlebox_id, **values})
    return state, sorted(a.id for a in open_alarms.values())


def open_alarm_ids(session: Session, axlebox_id: str) -> list[int]:
    """Ids of the axlebox's open alarms."""
    return list(
        session.scalars(
            select(Alarm.id)
            .where(Alarm.axlebox_id == axlebox_id, Alarm.state == "open")
            .order_by(Alarm.id)
        )
    )
