"""The `itcm` command: one entry point, a subcommand per pipeline step.

The built-in subcommands are listed here by module: those of the model (`build`,
`plan`, ...) in `itcm.commands`, those that need the simulator (`scene`, `record`,
`demo`, ...) in `sim.commands`, imported only when the parser is built, so `itcm`
never imports `sim` at module level and runs without the `[sim]` extra. Plugins add
subcommands through the `itcm.commands` entry-point group. A subcommand whose
dependencies are missing is still listed; running it names the extra to install.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Callable, Sequence
from importlib.metadata import entry_points

from itcm.errors import ItcmError
from itcm.interrupts import exit_status, signal_name

# (subcommand, module, function that adds it to the parser, extra it needs)
BUILTIN_COMMANDS: tuple[tuple[str, str, str, str | None], ...] = (
    ("build", "itcm.commands.build", "add_build_command", None),
    ("export", "itcm.commands.build", "add_export_command", None),
    ("plan", "itcm.commands.plan", "add_plan_command", None),
    ("metrics", "itcm.commands.metrics", "add_metrics_command", None),
    ("kinematic-map", "itcm.commands.kinematic_map", "add_kinematic_map_command", None),
    ("compare", "itcm.commands.compare", "add_compare_command", None),
    ("scene", "sim.commands.scene", "add_scene_command", "sim"),
    ("record", "sim.commands.record", "add_record_command", "sim"),
    ("demo", "sim.commands.demo", "add_demo_command", "sim"),
    ("trial", "sim.commands.trial", "add_trial_command", "sim"),
    ("experiment", "sim.commands.experiment", "add_experiment_command", "sim"),
    ("replay", "sim.commands.replay", "add_replay_command", "sim"),
    ("evaluate", "sim.commands.evaluate", "add_evaluate_command", "sim"),
)


def _missing_extra(name: str, extra: str, missing: str) -> Callable[[argparse.Namespace], int]:
    def run(args: argparse.Namespace) -> int:
        raise ItcmError(
            f"`itcm {name}` needs the [{extra}] extra ({missing} is not installed): "
            f"pip install 'itcm-testbed[{extra}]'"
        )

    return run


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The `itcm` parser; with `only` (a built-in subcommand's name) just that one is
    imported and added, so `itcm build` does not pay for MuJoCo's import."""
    parser = argparse.ArgumentParser(
        prog="itcm",
        description="Inverse Telemanipulation Capability Maps: record → build → plan → replay.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    unavailable = []
    builtins = [c for c in BUILTIN_COMMANDS if only in (None, c[0])]
    for name, module, function, extra in builtins:
        try:
            getattr(importlib.import_module(module), function)(sub)
        except ImportError as err:
            unavailable.append(f"{name} ({err.name} missing)")
            p = sub.add_parser(name, help=f"unavailable: needs the [{extra}] extra", add_help=False)
            p.set_defaults(func=_missing_extra(name, extra or "sim", str(err.name)), any_args=True)
    plugins = [] if builtins and only else entry_points(group="itcm.commands")
    for ep in sorted(plugins, key=lambda e: e.name):
        try:
            ep.load()(sub)
        except ImportError as err:
            unavailable.append(f"{ep.name} ({err.name} missing)")
    if unavailable:
        parser.epilog = "unavailable: " + ", ".join(unavailable)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (2 for a clear error)."""
    argv = sys.argv[1:] if argv is None else list(argv)
    first = next((a for a in argv if not a.startswith("-")), None)
    parser = build_parser(first if first in {c[0] for c in BUILTIN_COMMANDS} else None)
    args, unknown = parser.parse_known_args(argv)
    if unknown and not getattr(args, "any_args", False):  # an unavailable command takes any
        parser.error(f"unrecognized arguments: {' '.join(unknown)}")
    try:
        return int(args.func(args) or 0)
    except (ItcmError, OSError) as err:  # OSError: a path that can't be read or written
        print(f"itcm {args.command}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as err:  # SIGINT, or itcm.interrupts.Terminated for SIGTERM
        print(f"itcm {args.command}: interrupted ({signal_name(err)})", file=sys.stderr)
        return exit_status(err)


if __name__ == "__main__":
    sys.exit(main())
