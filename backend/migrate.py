"""Run the Alembic migrations shipped in ``backend/migrations`` programmatically."""

from __future__ import annotations

import logging

from alembic import command
from alembic.config import Config
from sqlalchemy import Engine

from backend.db import WRITE_OPTION, make_engine

SCRIPT_LOCATION = "backend:migrations"
logging.getLogger("alembic.runtime.plugins").setLevel(logging.WARNING)


def alembic_config() -> Config:
    """An Alembic configuration pointing at the packaged migration scripts."""
    config = Config()
    config.set_main_option("script_location", SCRIPT_LOCATION)
    return config


def upgrade_engine(engine: Engine, revision: str = "head") -> None:
    """``alembic upgrade <revision>`` on the database of ``engine``."""
    config = alembic_config()
    with engine.execution_options(**{WRITE_OPTION: True}).begin() as connection:
        config.attributes["connection"] = connection
        command.upgrade(config, revision)


def upgrade_database(url: str, revision: str = "head") -> None:
    """``alembic upgrade <revision>`` on the database at ``url``."""
    engine = make_engine(url, pool_size=1)
    try:
        upgrade_engine(engine, revision)
    finally:
        engine.dispose()
