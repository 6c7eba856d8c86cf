"""`axlewatch simulate`: run the vehicle-track-bearing simulator offline to a file."""

from __future__ import annotations

import argparse

from axlewatch.cli.pending import register_pending


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``simulate`` subcommand."""
    register_pending(
        subparsers,
        "simulate",
        4,
        "Run the vehicle-track-bearing simulator offline and write the signals to a file",
    )
