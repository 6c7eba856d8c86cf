"""`axlewatch analyze`: Diagnose a bearing vibration recording (.mat, .npy, .csv, .wav)."""

from __future__ import annotations

import argparse

from axlewatch.cli.pending import register_pending


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``analyze`` subcommand."""
    register_pending(
        subparsers, "analyze", 3, "Diagnose a bearing vibration recording (.mat, .npy, .csv, .wav)"
    )
