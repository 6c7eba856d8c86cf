"""Database engine and sessions: SQLite (WAL, busy timeout, immediate transactions) or
PostgreSQL through psycopg 3 with a connection pool. The same code runs on both."""

from __future__ import annotations

import threading
import weakref
from collections.abc import Iterator
from contextlib import AbstractContextManager, contextmanager, nullcontext
from pathlib import Path
from typing import Any

import orjson
from sqlalchemy import Engine, create_engine, event
from sqlalchemy.engine import make_url
from sqlalchemy.orm import Session, sessionmaker


def normalise_url(url: str) -> str:
    """Use the psycopg 3 driver for plain ``postgresql://`` URLs."""
    if url.startswith("postgresql://"):
        return "postgresql+psycopg://" + url.removeprefix("postgresql://")
    return url


WRITE_OPTION = "axlewatch_write"


def dump_json(value: Any) -> str:
    """JSON columns written by orjson: 13 times as fast as ``json.dumps`` for a diagnosis'
    indicators and features (2 µs instead of 26 µs)."""
    return orjson.dumps(value, option=orjson.OPT_NON_STR_KEYS | orjson.OPT_SERIALIZE_NUMPY).decode()


JSON_CODEC: dict[str, Any] = {"json_serializer": dump_json, "json_deserializer": orjson.loads}


def make_engine(url: str, pool_size: int = 10, sqlite_busy_timeout_s: float = 30.0) -> Engine:
    """An engine for ``url``; for SQLite files the parent directory is created."""
    url = normalise_url(url)
    parsed = make_url(url)
    if parsed.get_backend_name() == "sqlite":
        return _sqlite_engine(url, parsed.database, sqlite_busy_timeout_s)
    return create_engine(
        url,
        pool_size=pool_size,
        max_overflow=pool_size,
        pool_pre_ping=True,
        pool_timeout=30,
        **JSON_CODEC,
    )


def _sqlite_engine(url: str, database: str | None, busy_timeout_s: float) -> Engine:
    if database and database != ":memory:":
        Path(database).parent.mkdir(parents=True, exist_ok=True)
    engine = create_engine(
        url, connect_args={"timeout": busy_timeout_s, "check_same_thread": False}, **JSON_CODEC
    )

    @event.listens_for(engine, "connect")
    def _configure(dbapi_connection: Any, _record: Any) -> None:
        # The driver must not open transactions itself: we issue BEGIN below. Write
        # transactions use BEGIN IMMEDIATE, so they take the write lock at their start
        # (waiting up to the busy timeout) instead of failing when a read snapshot is upgraded
        # to a write; reads use a deferred BEGIN and never wait for writers (WAL).
        dbapi_connection.isolation_level = None
        cursor = dbapi_connection.cursor()
        cursor.execute("PRAGMA journal_mode=WAL")
        cursor.execute("PRAGMA synchronous=NORMAL")
        cursor.execute("PRAGMA foreign_keys=ON")
        cursor.execute(f"PRAGMA busy_timeout={int(busy_timeout_s * 1000)}")
        cursor.close()

    @event.listens_for(engine, "begin")
    def _begin(connection: Any) -> None:
        write = connection.get_execution_options().get(WRITE_OPTION, False)
        connection.exec_driver_sql("BEGIN IMMEDIATE" if write else "BEGIN")

    _SQLITE_WRITE_LOCKS[engine] = threading.Lock()
    return engine


def make_session_factory(engine: Engine) -> sessionmaker[Session]:
    """Sessions that keep loaded objects usable after commit."""
    return sessionmaker(engine, expire_on_commit=False)


def without_transaction(session: Session) -> None:
    """Let a read-only session run its statements in autocommit on PostgreSQL, which saves
    the BEGIN and ROLLBACK round trips of single-statement reads (call it first). SQLite reads
    are local and keep their deferred transaction."""
    if session.get_bind().dialect.name == "postgresql":
        session.connection(execution_options={"isolation_level": "AUTOCOMMIT"})


_SQLITE_WRITE_LOCKS: weakref.WeakKeyDictionary[Engine, threading.Lock] = weakref.WeakKeyDictionary()


def _writer_turn(factory: sessionmaker[Session]) -> AbstractContextManager[object]:
    """SQLite has one writer at a time: the writers of one process queue on a lock, instead of
    polling the database lock with SQLite's coarse busy-wait sleeps (up to 100 ms each)."""
    engine = factory.kw["bind"]
    return _SQLITE_WRITE_LOCKS.get(engine) or nullcontext()


@contextmanager
def transaction(factory: sessionmaker[Session]) -> Iterator[Session]:
    """A session in one write transaction: committed on success, rolled back on any exception.

    Sessions opened with ``factory()`` directly are for reading.
    """
    with (
        _writer_turn(factory),
        factory(execution_options={WRITE_OPTION: True}) as session,
        session.begin(),
    ):
        yield session
