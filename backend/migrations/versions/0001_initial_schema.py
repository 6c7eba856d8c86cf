"""Initial schema: assets and bearings, windows, diagnoses, health, alarms, API keys.

Revision ID: 0001
Revises:
Create Date: 2026-12-12 07:20:11.128544
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0001"
down_revision = None
branch_labels = None
depends_on = None


def upgrade() -> None:

    op.create_table(
        "api_keys",
        sa.Column("id", sa.String(length=16), nullable=False),
        sa.Column("name", sa.String(length=200), nullable=False),
        sa.Column("role", sa.String(length=8), nullable=False),
        sa.Column("sha256", sa.String(length=64), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("revoked_at", sa.DateTime(timezone=True), nullable=True),
        sa.CheckConstraint("role IN ('ingest', 'read', 'admin')", name=op.f("ck_api_keys_role")),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_api_keys")),
    )
    op.create_table(
        "fleets",
        sa.Column("id", sa.String(length=64), nullable=False),
        sa.Column("name", sa.String(length=200), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_fleets")),
    )
    op.create_table(
        "trains",
        sa.Column("id", sa.String(length=64), nullable=False),
        sa.Column("fleet_id", sa.String(length=64), nullable=True),
        sa.Column("name", sa.String(length=200), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.ForeignKeyConstraint(
            ["fleet_id"], ["fleets.id"], name=op.f("fk_trains_fleet_id_fleets"), ondelete="RESTRICT"
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_trains")),
    )
    with op.batch_alter_table("trains", schema=None) as batch_op:
        batch_op.create_index(batch_op.f("ix_trains_fleet_id"), ["fleet_id"], unique=False)

    op.create_table(
        "cars",
        sa.Column("id", sa.String(length=64), nullable=False),
        sa.Column("train_id", sa.String(length=64), nullable=False),
        sa.Column("number", sa.Integer(), nullable=False),
        sa.ForeignKeyConstraint(
            ["train_id"], ["trains.id"], name=op.f("fk_cars_train_id_trains"), ondelete="CASCADE"
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_cars")),
    )
    with op.batch_alter_table("cars", schema=None) as batch_op:
        batch_op.create_index(batch_op.f("ix_cars_train_id"), ["train_id"], unique=False)

    op.create_table(
        "bogies",
        sa.Column("id", sa.String(length=64), nullable=False),
        sa.Column("car_id", sa.String(length=64), nullable=False),
        sa.Column("number", sa.Integer(), nullable=False),
        sa.ForeignKeyConstraint(
            ["car_id"], ["cars.id"], name=op.f("fk_bogies_car_id_cars"), ondelete="CASCADE"
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_bogies")),
    )
    with op.batch_alter_table("bogies", schema=None) as batch_op:
        batch_op.create_index(batch_op.f("ix_bogies_car_id"), ["car_id"], unique=False)

    op.create_table(
        "wheelsets",
        sa.Column("id", sa.String(length=64), nullable=False),
        sa.Column("bogie_id", sa.String(length=64), nullable=False),
        sa.Column("number", sa.Integer(), nullable=False),
        sa.ForeignKeyConstraint(
            ["bogie_id"],
            ["bogies.id"],
            name=op.f("fk_wheelsets_bogie_id_bogies"),
            ondelete="CASCADE",
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_wheelsets")),
    )
    with op.batch_alter_table("wheelsets", schema=None) as batch_op:
        batch_op.create_index(batch_op.f("ix_wheelsets_bogie_id"), ["bogie_id"], unique=False)

    op.create_table(
        "axleboxes",
        sa.Column("id", sa.String(length=64), nullable=False),
        sa.Column("wheelset_id", sa.String(length=64), nullable=False),
        sa.Column("train_id", sa.String(length=64), nullable=False),
        sa.Column("car", sa.Integer(), nullable=False),
        sa.Column("bogie", sa.Integer(), nullable=False),
        sa.Column("axle", sa.Integer(), nullable=False),
        sa.Column("side", sa.String(length=1), nullable=False),
        sa.Column("wheel_radius_m", sa.Float(), nullable=False),
        sa.CheckConstraint("side IN ('L', 'R')", name=op.f("ck_axleboxes_side")),
        sa.ForeignKeyConstraint(
            ["train_id"],
            ["trains.id"],
            name=op.f("fk_axleboxes_train_id_trains"),
            ondelete="CASCADE",
        ),
        sa.ForeignKeyConstraint(
            ["wheelset_id"],
            ["wheelsets.id"],
            name=op.f("fk_axleboxes_wheelset_id_wheelsets"),
            ondelete="CASCADE",
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_axleboxes")),
    )
    with op.batch_alter_table("axleboxes", schema=None) as batch_op:
        batch_op.create_index(batch_op.f("ix_axleboxes_train_id"), ["train_id"], unique=False)
        batch_op.create_index(batch_op.f("ix_axleboxes_wheelset_id"), ["wheelset_id"], unique=False)

    op.create_table(
        "alarms",
        sa.Column("id", sa.Integer(), autoincrement=True, nullable=False),
        sa.Column("axlebox_id", sa.String(length=64), nullable=False),
        sa.Column("train_id", sa.String(length=64), nullable=False),
        sa.Column("fault", sa.String(length=8), nullable=False),
        sa.Column("state", sa.String(length=8), nullable=False),
        sa.Column("raised_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("cleared_at", sa.DateTime(timezone=True), nullable=True),
        sa.Column("clear_reason", sa.String(length=32), nullable=True),
        sa.Column("first_window_id", sa.String(length=36), nullable=False),
        sa.Column("last_window_id", sa.String(length=36), nullable=False),
        sa.Column("n_windows", sa.Integer(), nullable=False),
        sa.Column("evidence", sa.JSON(), nullable=False),
        sa.Column("acknowledged_by", sa.String(length=200), nullable=True),
        sa.Column("acknowledged_at", sa.DateTime(timezone=True), nullable=True),
        sa.Column("ack_comment", sa.Text(), nullable=True),
        sa.ForeignKeyConstraint(
            ["axlebox_id"],
            ["axleboxes.id"],
            name=op.f("fk_alarms_axlebox_id_axleboxes"),
            ondelete="CASCADE",
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_alarms")),
    )
    with op.batch_alter_table("alarms", schema=None) as batch_op:
        batch_op.create_index(batch_op.f("ix_alarms_axlebox_id"), ["axlebox_id"], unique=False)
        batch_op.create_index("ix_alarms_raised_at", ["raised_at"], unique=False)
        batch_op.create_index(batch_op.f("ix_alarms_train_id"), ["train_id"], unique=False)
        batch_op.create_index(
            "uq_alarms_open",
            ["axlebox_id", "fault"],
            unique=True,
            sqlite_where=sa.text("state = 'open'"),
            postgresql_where=sa.text("state = 'open'"),
        )

    op.create_table(
        "axlebox_health",
        sa.Column("axlebox_id", sa.String(length=64), nullable=False),
        sa.Column("state", sa.String(length=8), nullable=False),
        sa.Column("warning_active", sa.Boolean(), nullable=False),
        sa.Column("since", sa.DateTime(timezone=True), nullable=False),
        sa.Column("last_window_id", sa.String(length=36), nullable=True),
        sa.Column("last_window_at", sa.DateTime(timezone=True), nullable=True),
        sa.Column("last_status", sa.String(length=8), nullable=True),
        sa.Column("last_fault", sa.String(length=8), nullable=True),
        sa.Column("last_scores", sa.JSON(), nullable=True),
        sa.Column("last_features", sa.JSON(), nullable=True),
        sa.Column("recent", sa.JSON(), nullable=False),
        sa.ForeignKeyConstraint(
            ["axlebox_id"],
            ["axleboxes.id"],
            name=op.f("fk_axlebox_health_axlebox_id_axleboxes"),
            ondelete="CASCADE",
        ),
        sa.PrimaryKeyConstraint("axlebox_id", name=op.f("pk_axlebox_health")),
    )
    op.create_table(
        "bearing_installations",
        sa.Column("id", sa.Integer(), autoincrement=True, nullable=False),
        sa.Column("axlebox_id", sa.String(length=64), nullable=False),
        sa.Column("catalogue", sa.String(length=100), nullable=True),
        sa.Column("geometry", sa.JSON(), nullable=True),
        sa.Column("fault_orders", sa.JSON(), nullable=False),
        sa.Column("serial_number", sa.String(length=100), nullable=True),
        sa.Column("installed_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("removed_at", sa.DateTime(timezone=True), nullable=True),
        sa.Column("baseline_n", sa.Integer(), nullable=False),
        sa.Column("baseline_statistics", sa.JSON(), nullable=False),
        sa.ForeignKeyConstraint(
            ["axlebox_id"],
            ["axleboxes.id"],
            name=op.f("fk_bearing_installations_axlebox_id_axleboxes"),
            ondelete="CASCADE",
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_bearing_installations")),
    )
    with op.batch_alter_table("bearing_installations", schema=None) as batch_op:
        batch_op.create_index(
            batch_op.f("ix_bearing_installations_axlebox_id"), ["axlebox_id"], unique=False
        )
        batch_op.create_index(
            "uq_bearing_installations_current",
            ["axlebox_id"],
            unique=True,
            sqlite_where=sa.text("removed_at IS NULL"),
            postgresql_where=sa.text("removed_at IS NULL"),
        )

    op.create_table(
        "windows",
        sa.Column("id", sa.String(length=36), nullable=False),
        sa.Column("axlebox_id", sa.String(length=64), nullable=False),
        sa.Column("bearing_id", sa.Integer(), nullable=False),
        sa.Column("recorded_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("received_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("sample_rate_hz", sa.Float(), nullable=False),
        sa.Column("n_samples", sa.Integer(), nullable=False),
        sa.Column("speed_kmh", sa.Float(), nullable=True),
        sa.Column("shaft_hz", sa.Float(), nullable=False),
        sa.Column("unit_received", sa.String(length=8), nullable=False),
        sa.Column("samples_sha256", sa.String(length=64), nullable=False),
        sa.Column("samples", sa.LargeBinary(), nullable=True),
        sa.ForeignKeyConstraint(
            ["axlebox_id"],
            ["axleboxes.id"],
            name=op.f("fk_windows_axlebox_id_axleboxes"),
            ondelete="CASCADE",
        ),
        sa.ForeignKeyConstraint(
            ["bearing_id"],
            ["bearing_installations.id"],
            name=op.f("fk_windows_bearing_id_bearing_installations"),
            ondelete="CASCADE",
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_windows")),
    )
    with op.batch_alter_table("windows", schema=None) as batch_op:
        batch_op.create_index(
            "ix_windows_axlebox_time", ["axlebox_id", "recorded_at", "id"], unique=False
        )
        batch_op.create_index(batch_op.f("ix_windows_bearing_id"), ["bearing_id"], unique=False)

    op.create_table(
        "diagnoses",
        sa.Column("window_id", sa.String(length=36), nullable=False),
        sa.Column("status", sa.String(length=8), nullable=False),
        sa.Column("fault", sa.String(length=8), nullable=False),
        sa.Column("confidence", sa.Float(), nullable=False),
        sa.Column("band_low_hz", sa.Float(), nullable=False),
        sa.Column("band_high_hz", sa.Float(), nullable=False),
        sa.Column("indicators", sa.JSON(), nullable=False),
        sa.Column("features", sa.JSON(), nullable=False),
        sa.Column("fault_frequencies_hz", sa.JSON(), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("spectrum_hz", sa.LargeBinary(), nullable=False),
        sa.Column("spectrum_amplitude", sa.LargeBinary(), nullable=False),
        sa.Column("envelope_hz", sa.LargeBinary(), nullable=False),
        sa.Column("envelope_amplitude", sa.LargeBinary(), nullable=False),
        sa.ForeignKeyConstraint(
            ["window_id"],
            ["windows.id"],
            name=op.f("fk_diagnoses_window_id_windows"),
            ondelete="CASCADE",
        ),
        sa.PrimaryKeyConstraint("window_id", name=op.f("pk_diagnoses")),
    )


def downgrade() -> None:

    op.drop_table("diagnoses")
    with op.batch_alter_table("windows", schema=None) as batch_op:
        batch_op.drop_index(batch_op.f("ix_windows_bearing_id"))
        batch_op.drop_index("ix_windows_axlebox_time")

    op.drop_table("windows")
    with op.batch_alter_table("bearing_installations", schema=None) as batch_op:
        batch_op.drop_index(
            "uq_bearing_installations_current",
            sqlite_where=sa.text("removed_at IS NULL"),
            postgresql_where=sa.text("removed_at IS NULL"),
        )
        batch_op.drop_index(batch_op.f("ix_bearing_installations_axlebox_id"))

    op.drop_table("bearing_installations")
    op.drop_table("axlebox_health")
    with op.batch_alter_table("alarms", schema=None) as batch_op:
        batch_op.drop_index(
            "uq_alarms_open",
            sqlite_where=sa.text("state = 'open'"),
            postgresql_where=sa.text("state = 'open'"),
        )
        batch_op.drop_index(batch_op.f("ix_alarms_train_id"))
        batch_op.drop_index("ix_alarms_raised_at")
        batch_op.drop_index(batch_op.f("ix_alarms_axlebox_id"))

    op.drop_table("alarms")
    with op.batch_alter_table("axleboxes", schema=None) as batch_op:
        batch_op.drop_index(batch_op.f("ix_axleboxes_wheelset_id"))
        batch_op.drop_index(batch_op.f("ix_axleboxes_train_id"))

    op.drop_table("axleboxes")
    with op.batch_alter_table("wheelsets", schema=None) as batch_op:
        batch_op.drop_index(batch_op.f("ix_wheelsets_bogie_id"))

    op.drop_table("wheelsets")
    with op.batch_alter_table("bogies", schema=None) as batch_op:
        batch_op.drop_index(batch_op.f("ix_bogies_car_id"))

    op.drop_table("bogies")
    with op.batch_alter_table("cars", schema=None) as batch_op:
        batch_op.drop_index(batch_op.f("ix_cars_train_id"))

    op.drop_table("cars")
    with op.batch_alter_table("trains", schema=None) as batch_op:
        batch_op.drop_index(batch_op.f("ix_trains_fleet_id"))

    op.drop_table("trains")
    op.drop_table("fleets")
    op.drop_table("api_keys")
