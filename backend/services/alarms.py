"""Listing and acknowledging alarms."""

from __future__ import annotations

from dataclasses import dataclass
from datetime import datetime
from typing import Any

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from backend.errors import ApiError, not_found
from backend.models import Alarm, utc_now


@dataclass(frozen=True)
class AlarmFilter:
    state: str | None = None
    axlebox_id: str | None = None
    train_id: str | None = None
    fault: str | None = None
    acknowledged: bool | None = None
    since: datetime | None = None
    until: datetime | None = None


def alarm_view(alarm: Alarm) -> dict[str, Any]:
    return {
        "id": alarm.id,
        "axlebox_id": alarm.axlebox_id,
        "train_id": alarm.train_id,
        "fault": alarm.fault,
        "state": alarm.state,
        "raised_at": alarm.raised_at,
        "cleared_at": alarm.cleared_at,
        "clear_reason": alarm.clear_reason,
        "first_window_id": alarm.first_window_id,
        "last_window_id": alarm.last_window_id,
        "n_windows": alarm.n_windows,
        "evidence": alarm.evidence,
        "acknowledged": alarm.acknowledged_at is not None,
        "acknowledged_by": alarm.acknowledged_by,
        "acknowledged_at": alarm.acknowledged_at,
        "ack_comment": alarm.ack_comment,
    }


def list_alarms(
    session: Session, where: AlarmFilter, limit: int, offset: int
) -> tuple[list[Alarm], int]:
    """Alarms matching ``where``, newest first, and the total count."""
    conditions = []
    for column, value in (
        (Alarm.state, where.state),
        (Alarm.axlebox_id, where.axlebox_id),
        (Alarm.train_id, where.train_id),
        (Alarm.fault, where.fault),
    ):
        if value is not None:
            conditions.append(column == value)
    if where.acknowledged is not None:
        acked = Alarm.acknowledged_at.is_not(None)
        conditions.append(acked if where.acknowledged else Alarm.acknowledged_at.is_(None))
    if where.since is not None:
        conditions.append(Alarm.raised_at >= where.since)
    if where.until is not None:
        conditions.append(Alarm.raised_at < where.until)
    total = session.scalar(select(func.count(Alarm.id)).where(*conditions)) or 0
    rows = session.scalars(
        select(Alarm)
        .where(*conditions)
        .order_by(Alarm.raised_at.desc(), Alarm.id.desc())
        .limit(limit)
        .offset(offset)
    ).all()
    return list(rows), int(total)


def get_alarm(session: Session, alarm_id: int) -> Alarm:
    alarm = session.get(Alarm, alarm_id)
    if alarm is None:
        raise not_found("alarm", alarm_id)
    return alarm


def acknowledge(session: Session, alarm_id: int, by: str, comment: str) -> Alarm:
    """Record who acknowledged the alarm, with the server's time; 409 if already done."""
    alarm = session.scalar(select(Alarm).where(Alarm.id == alarm_id).with_for_update())
    if alarm is None:
        raise not_found("alarm", alarm_id)
    if alarm.acknowledged_at is not None:
        raise ApiError(
            409, f"alarm {alarm_id} was acknowledged by {alarm.acknowledged_by!r} already"
        )
    alarm.acknowledged_by, alarm.acknowledged_at, alarm.ack_comment = by, utc_now(), comment
    session.flush()
    return alarm
