"""Queue mode: windows stored but not yet folded into the health of their axlebox.

Revision ID: 0002
Revises: 0001
Create Date: 2026-12-12 08:10:00
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0002"
down_revision = "0001"
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.create_table(
        "queued_windows",
        sa.Column("window_id", sa.String(length=36), nullable=False),
        sa.Column("axlebox_id", sa.String(length=64), nullable=False),
        sa.Column("received_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("queued_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("state", sa.String(length=10), nullable=False),
        sa.Column("error", sa.Text(), nullable=True),
        sa.ForeignKeyConstraint(
            ["window_id"],
            ["windows.id"],
            name=op.f("fk_queued_windows_window_id_windows"),
            ondelete="CASCADE",
        ),
        sa.PrimaryKeyConstraint("window_id", name=op.f("pk_queued_windows")),
    )
    with op.batch_alter_table("queued_windows", schema=None) as batch_op:
        batch_op.create_index(
            "ix_queued_windows_axlebox_order", ["axlebox_id", "received_at", "window_id"]
        )
        batch_op.create_index("ix_queued_windows_state_queued", ["state", "queued_at"])


def downgrade() -> None:
    with op.batch_alter_table("queued_windows", schema=None) as batch_op:
        batch_op.drop_index("ix_queued_windows_state_queued")
        batch_op.drop_index("ix_queued_windows_axlebox_order")
    op.drop_table("queued_windows")
