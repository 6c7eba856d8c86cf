"""API keys with roles, sent as ``X-API-Key``, stored as SHA-256, compared in constant time.

A key reads ``axw_<id>_<secret>``: ``id`` (12 hex digits) finds the stored row, the SHA-256
of the whole key is compared with :func:`hmac.compare_digest`. Keys carry 256 bits of
randomness, so a fast hash is sufficient (no password stretching needed).
"""

from __future__ import annotations

import hashlib
import hmac
import secrets
from collections.abc import Callable
from typing import Literal

from fastapi import Depends, Request
from fastapi.security import APIKeyHeader
from sqlalchemy import select
from sqlalchemy.orm import Session, sessionmaker

from backend.db import make_engine, make_session_factory, transaction
from backend.errors import ApiError
from backend.models import ApiKey, utc_now

Role = Literal["ingest", "read", "admin"]
ROLES: tuple[Role, ...] = ("ingest", "read", "admin")
KEY_PREFIX = "axw_"

api_key_header = APIKeyHeader(name="X-API-Key", auto_error=False, description="API key")


def key_sha256(key: str) -> str:
    """Hex SHA-256 of the key as sent."""
    return hashlib.sha256(key.encode("utf-8")).hexdigest()


def create_api_key(session: Session, role: str, name: str = "") -> tuple[ApiKey, str]:
    """Store a new key with ``role``; returns the row and the key (shown only this once)."""
    if role not in ROLES:
        raise ValueError(f"role must be one of {', '.join(ROLES)}, got {role!r}")
    key_id = secrets.token_hex(6)
    key = f"{KEY_PREFIX}{key_id}_{secrets.token_urlsafe(32)}"
    row = ApiKey(id=key_id, name=name, role=role, sha256=key_sha256(key), created_at=utc_now())
    session.add(row)
    session.flush()
    return row, key


def create_key(database_url: str, role: str, name: str = "") -> str:
    """Migrate the database at ``database_url`` if needed, store a new key, return it."""
    from backend.migrate import upgrade_engine

    engine = make_engine(database_url, pool_size=1)
    try:
        upgrade_engine(engine)
        with transaction(make_session_factory(engine)) as session:
            return create_api_key(session, role, name)[1]
    finally:
        engine.dispose()


def list_api_keys(session: Session) -> list[ApiKey]:
    """Every key, oldest first (hashes only)."""
    return list(session.scalars(select(ApiKey).order_by(ApiKey.created_at, ApiKey.id)))


def revoke_api_key(session: Session, key_id: str) -> bool:
    """Revoke the key ``key_id``; False if there is no such active key."""
    row = session.get(ApiKey, key_id)
    if row is None or row.revoked_at is not None:
        return False
    row.revoked_at = utc_now()
    return True


def authenticate(session: Session, presented: str) -> ApiKey | None:
    """The active key matching ``presented``, or None."""
    parts = presented.split("_")
    if len(parts) < 3 or not presented.startswith(KEY_PREFIX):
        return None
    row = session.get(ApiKey, parts[1])
    if row is None or row.revoked_at is not None:
        return None
    if not hmac.compare_digest(row.sha256, key_sha256(presented)):
        return None
    return row


def require(*roles: Role) -> Callable[..., ApiKey]:
    """A dependency admitting keys with one of ``roles`` (``admin`` is always admitted)."""
    allowed = {*roles, "admin"}

    def dependency(request: Request, key: str | None = Depends(api_key_header)) -> ApiKey:
        if not key:
            raise ApiError(401, "missing API key: send it in the X-API-Key header")
        factory: sessionmaker[Session] = request.app.state.sessions
        with factory() as session:
            row = authenticate(session, key)
        if row is None:
            raise ApiError(401, "unknown or revoked API key")
        if row.role not in allowed:
            raise ApiError(
                403,
                f"this route needs a key with role {' or '.join(sorted(allowed))}, "
                f"not {row.role!r}",
            )
        request.state.key_name = row.name or row.id
        return row

    return dependency
