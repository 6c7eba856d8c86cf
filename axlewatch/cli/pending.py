"""The message of a subcommand whose issue has not landed yet."""

from __future__ import annotations

import argparse
import sys


def not_available(command: str, issue: int, what: str) -> int:
    """Say clearly that ``command`` is not built yet and return a non-zero exit code."""
    print(
        f"axlewatch {command}: not available yet ({what} lands with issue #{issue}).",
        file=sys.stderr,
    )
    return 3


def register_pending(
    subparsers: argparse._SubParsersAction, command: str, issue: int, help_text: str
) -> argparse.ArgumentParser:
    """Add a parser for a subcommand that only reports it is not available yet."""
    parser = subparsers.add_parser(
        command, help=help_text + " [not available yet]", description=help_text
    )
    parser.set_defaults(run=lambda args, settings: not_available(command, issue, help_text))
    return parser
