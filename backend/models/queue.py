"""Windows stored in queue mode and not yet folded into the health of their axlebox."""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import ForeignKey, Index, String, Text
from sqlalchemy.orm import Mapped, mapped_column

from backend.models.base import Base, UTCDateTime


class QueuedWindow(Base):
    """A window waiting for its diagnosis (``queued``), diagnosed but waiting for an older
    window of its axlebox (``diagnosed``), or refused by the detection (``failed``, kept).

    Health is folded in the order the windows were received (``received_at``, then id), the
    order inline mode would have seen them; the row is deleted once its window is folded.
    """

    __tablename__ = "queued_windows"
    __table_args__ = (
        Index("ix_queued_windows_axlebox_order", "axlebox_id", "received_at", "window_id"),
        Index("ix_queued_windows_state_queued", "state", "queued_at"),
    )

    window_id: Mapped[str] = mapped_column(
        ForeignKey("windows.id", ondelete="CASCADE"), primary_key=True
    )
    axlebox_id: Mapped[str] = mapped_column(String(64))
    received_at: Mapped[datetime] = mapped_column(UTCDateTime())
    queued_at: Mapped[datetime] = mapped_column(
        UTCDateTime(), doc="last time it was appended to the stream"
    )
    state: Mapped[str] = mapped_column(String(10), default="queued")
    error: Mapped[str | None] = mapped_column(Text)
