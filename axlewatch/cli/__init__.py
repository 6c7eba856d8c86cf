"""The ``axlewatch`` command line: one entry point, one module per subcommand.

Each subcommand module exposes ``register(subparsers)``, which adds its parser and sets
``run(args, settings) -> int`` as the handler. ``main`` reads the settings once,
sets up logging once and passes the settings down.
"""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Sequence

from pydantic import ValidationError

from axlewatch import __version__
from axlewatch.cli import analyze, dashboard, demo, keys, process, serve, simulate, worker
from axlewatch.logs import setup_logging
from axlewatch.settings import load_settings

COMMANDS = (serve, keys, process, dashboard, simulate, worker, analyze, demo)

log = logging.getLogger("axlewatch")


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser with every subcommand registered."""
    parser = argparse.ArgumentParser(
        prog="axlewatch",
        description=(
            "Condition monitoring of railway axlebox bearings: a vehicle-track-bearing "
            "simulator, a detection service and a dashboard."
        ),
        epilog="Run 'axlewatch COMMAND --help' for the options of one command. "
        "Settings come from AXLEWATCH_* environment variables or a .env file.",
    )
    parser.add_argument("--version", action="version", version=f"axlewatch {__version__}")
    parser.add_argument(
        "-v", "--verbose", action="count", default=0, help="more log output (repeatable)"
    )
    parser.add_argument(
        "-q", "--quiet", action="count", default=0, help="less log output (repeatable)"
    )
    parser.add_argument(
        "--env-file", default=".env", help="settings file to read (default: ./.env if present)"
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for command in COMMANDS:
        command.register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``axlewatch`` console script; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    try:
        settings = load_settings(env_file=args.env_file)
    except ValidationError as exc:
        for error in exc.errors():
            name = "AXLEWATCH_" + "_".join(str(p) for p in error["loc"]).upper()
            print(f"axlewatch: invalid setting {name}: {error['msg']}", file=sys.stderr)
        return 2
    setup_logging(settings.log_level, args.verbose, args.quiet)
    try:
        return int(args.run(args, settings) or 0)
    except KeyboardInterrupt:
        log.info("interrupted")
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
