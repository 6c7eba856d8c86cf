"""Asset registry: fleets, trains, cars, bogies, wheelsets, axlebox slots and installed bearings.

Following the functional-location idea of ISO 13374 / MIMOSA, an axlebox is a slot (train, car,
bogie, axle, side); the bearing is the part installed in it and can be replaced while the slot
keeps its history.
"""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy import JSON, CheckConstraint, Float, ForeignKey, Index, Integer, String, text
from sqlalchemy.orm import Mapped, mapped_column, relationship

from backend.models.base import Base, UTCDateTime, utc_now

ID_LENGTH = 64


class Fleet(Base):
    __tablename__ = "fleets"

    id: Mapped[str] = mapped_column(String(ID_LENGTH), primary_key=True)
    name: Mapped[str] = mapped_column(String(200), default="")
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utc_now)


class Train(Base):
    __tablename__ = "trains"

    id: Mapped[str] = mapped_column(String(ID_LENGTH), primary_key=True)
    fleet_id: Mapped[str | None] = mapped_column(
        ForeignKey("fleets.id", ondelete="RESTRICT"), index=True
    )
    name: Mapped[str] = mapped_column(String(200), default="")
    created_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utc_now)

    cars: Mapped[list[Car]] = relationship(
        back_populates="train", order_by="Car.number", cascade="all, delete-orphan"
    )


class Car(Base):
    __tablename__ = "cars"

    id: Mapped[str] = mapped_column(String(ID_LENGTH), primary_key=True)
    train_id: Mapped[str] = mapped_column(ForeignKey("trains.id", ondelete="CASCADE"), index=True)
    number: Mapped[int] = mapped_column(Integer)

    train: Mapped[Train] = relationship(back_populates="cars")
    bogies: Mapped[list[Bogie]] = relationship(
        back_populates="car", order_by="Bogie.number", cascade="all, delete-orphan"
    )


class Bogie(Base):
    __tablename__ = "bogies"

    id: Mapped[str] = mapped_column(String(ID_LENGTH), primary_key=True)
    car_id: Mapped[str] = mapped_column(ForeignKey("cars.id", ondelete="CASCADE"), index=True)
    number: Mapped[int] = mapped_column(Integer)

    car: Mapped[Car] = relationship(back_populates="bogies")
    wheelsets: Mapped[list[Wheelset]] = relationship(
        back_populates="bogie", order_by="Wheelset.number", cascade="all, delete-orphan"
    )


class Wheelset(Base):
    __tablename__ = "wheelsets"

    id: Mapped[str] = mapped_column(String(ID_LENGTH), primary_key=True)
    bogie_id: Mapped[str] = mapped_column(ForeignKey("bogies.id", ondelete="CASCADE"), index=True)
    number: Mapped[int] = mapped_column(Integer)

    bogie: Mapped[Bogie] = relationship(back_populates="wheelsets")
    axleboxes: Mapped[list[Axlebox]] = relationship(
        back_populates="wheelset", order_by="Axlebox.side", cascade="all, delete-orphan"
    )


class Axlebox(Base):
    """The slot: one axlebox position, with the wheel radius (m) on its side of the axle."""

    __tablename__ = "axleboxes"
    __table_args__ = (CheckConstraint("side IN ('L', 'R')", name="side"),)

    id: Mapped[str] = mapped_column(String(ID_LENGTH), primary_key=True)
    wheelset_id: Mapped[str] = mapped_column(
        ForeignKey("wheelsets.id", ondelete="CASCADE"), index=True
    )
    train_id: Mapped[str] = mapped_column(ForeignKey("trains.id", ondelete="CASCADE"), index=True)
    car: Mapped[int] = mapped_column(Integer)
    bogie: Mapped[int] = mapped_column(Integer)
    axle: Mapped[int] = mapped_column(Integer)
    side: Mapped[str] = mapped_column(String(1))
    wheel_radius_m: Mapped[float] = mapped_column(Float)

    wheelset: Mapped[Wheelset] = relationship(back_populates="axleboxes")


class BearingInstallation(Base):
    """A bearing installed in an axlebox slot; ``removed_at`` is null for the current one."""

    __tablename__ = "bearing_installations"
    __table_args__ = (
        Index(
            "uq_bearing_installations_current",
            "axlebox_id",
            unique=True,
            sqlite_where=text("removed_at IS NULL"),
            postgresql_where=text("removed_at IS NULL"),
        ),
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    axlebox_id: Mapped[str] = mapped_column(
        ForeignKey("axleboxes.id", ondelete="CASCADE"), index=True
    )
    catalogue: Mapped[str | None] = mapped_column(String(100))
    geometry: Mapped[dict[str, Any] | None] = mapped_column(JSON)
    fault_orders: Mapped[dict[str, float]] = mapped_column(JSON)
    serial_number: Mapped[str | None] = mapped_column(String(100))
    installed_at: Mapped[datetime] = mapped_column(UTCDateTime(), default=utc_now)
    removed_at: Mapped[datetime | None] = mapped_column(UTCDateTime())
    # baseline: running mean and M2 (Welford) of the first healthy windows of this bearing
    baseline_n: Mapped[int] = mapped_column(Integer, default=0)
    baseline_statistics: Mapped[dict[str, Any]] = mapped_column(JSON, default=dict)
