"""Alembic migrations of the backend database (run by ``backend.migrate``)."""
