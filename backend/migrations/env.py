"""Alembic environment: migrates the connection given by ``backend.migrate``."""

from __future__ import annotations

from alembic import context

from backend.models import Base

target_metadata = Base.metadata
connection = context.config.attributes.get("connection")
if connection is None:
    raise RuntimeError("run the migrations through backend.migrate.upgrade_database(url)")

context.configure(
    connection=connection,
    target_metadata=target_metadata,
    render_as_batch=connection.dialect.name == "sqlite",
)
with context.begin_transaction():
    context.run_migrations()
