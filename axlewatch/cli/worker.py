"""`axlewatch worker`: Stream simulated axlebox windows to a backend."""

from __future__ import annotations

import argparse

from axlewatch.cli.pending import register_pending


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``worker`` subcommand."""
    register_pending(subparsers, "worker", 7, "Stream simulated axlebox windows to a backend")
