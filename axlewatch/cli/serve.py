"""`axlewatch serve`: Run the backend service (REST API, detection on ingest)."""

from __future__ import annotations

import argparse

from axlewatch.cli.pending import register_pending


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``serve`` subcommand."""
    register_pending(
        subparsers, "serve", 6, "Run the backend service (REST API, detection on ingest)"
    )
