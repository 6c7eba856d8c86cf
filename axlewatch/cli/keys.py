"""`axlewatch keys`: Create, list and revoke API keys."""

from __future__ import annotations

import argparse

from axlewatch.cli.pending import register_pending


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``keys`` subcommand."""
    register_pending(subparsers, "keys", 6, "Create, list and revoke API keys")
