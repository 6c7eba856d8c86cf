"""Logging, set up once per process: one readable line per event on stderr."""

from __future__ import annotations

import logging
import sys

LOG_FORMAT = "%(asctime)s %(levelname)-7s %(name)s: %(message)s"


def setup_logging(level: str = "INFO", verbose: int = 0, quiet: int = 0) -> int:
    """Configure the root logger; ``-v`` lowers and ``-q`` raises the level by one step each.

    Returns the numeric level in force.
    """
    numeric = logging.getLevelName(level.upper())
    if not isinstance(numeric, int):
        numeric = logging.INFO
    numeric = min(logging.CRITICAL, max(logging.DEBUG, numeric - 10 * verbose + 10 * quiet))
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter(LOG_FORMAT, datefmt="%Y-%m-%dT%H:%M:%S"))
    root = logging.getLogger()
    root.handlers[:] = [handler]
    root.setLevel(numeric)
    for noisy in (
        "numba",
        "matplotlib",
        "urllib3",
        "httpx",
        "httpcore",
        "PIL",
        "alembic.runtime.plugins",
    ):
        logging.getLogger(noisy).setLevel(max(numeric, logging.WARNING))
    return numeric
