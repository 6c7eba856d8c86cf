"""`axlewatch process`: Run a queue worker that diagnoses windows from Redis Streams."""

from __future__ import annotations

import argparse

from axlewatch.cli.pending import register_pending


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``process`` subcommand."""
    register_pending(
        subparsers, "process", 9, "Run a queue worker that diagnoses windows from Redis Streams"
    )
