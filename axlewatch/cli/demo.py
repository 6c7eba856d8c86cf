"""`axlewatch demo`: Run the whole system on this machine with embedded defaults."""

from __future__ import annotations

import argparse

from axlewatch.cli.pending import register_pending


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``demo`` subcommand."""
    register_pending(
        subparsers, "demo", 7, "Run the whole system on this machine with embedded defaults"
    )
