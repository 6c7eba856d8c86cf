"""`axlewatch dashboard`: Serve the browser dashboard."""

from __future__ import annotations

import argparse

from axlewatch.cli.pending import register_pending


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``dashboard`` subcommand."""
    register_pending(subparsers, "dashboard", 8, "Serve the browser dashboard")
