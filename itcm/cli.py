"""The `itcm` command: one entry point, a subcommand per pipeline step.

Every subcommand registers itself through the `itcm.commands` entry-point group
(see pyproject.toml): those of the model (`build`, `plan`, ...) from `itcm`, those
that need the simulator (`scene`, `record`, `demo`, ...) from `sim`, so this module
never imports `sim`. A subcommand whose dependencies are missing is listed as
unavailable instead of failing.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from importlib.metadata import entry_points

from itcm.errors import ItcmError


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="itcm",
        description="Inverse Telemanipulation Capability Maps: record → build → plan → replay.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    unavailable = []
    for ep in sorted(entry_points(group="itcm.commands"), key=lambda e: e.name):
        try:
            ep.load()(sub)
        except ImportError as err:
            unavailable.append(f"{ep.name} ({err.name} missing)")
    if unavailable:
        parser.epilog = "unavailable (install the [sim] extra): " + ", ".join(unavailable)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (2 for a clear error)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ItcmError, OSError) as err:  # OSError: a path that can't be read or written
        print(f"itcm {args.command}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"itcm {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
