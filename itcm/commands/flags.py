"""Types for command-line numbers: each refuses a bad value with a sentence.

argparse turns the `ArgumentTypeError` into "itcm CMD: error: argument --flag: ..."
and exit status 2, before the command runs.
"""

from __future__ import annotations

import argparse
import math

from itcm.errors import InvalidSetting
from itcm.executor import parse_cluster
from itcm.settings import MAX_MAGNITUDE


def _float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value) or abs(value) > MAX_MAGNITUDE:
        raise argparse.ArgumentTypeError(
            f"must be a finite number of at most {MAX_MAGNITUDE:g} in size, got {text!r}"
        )
    return value


def _int(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None


def finite_float(text: str) -> float:
    """A finite number (|x| ≤ `MAX_MAGNITUDE`)."""
    return _float(text)


def positive_float(text: str) -> float:
    """A finite number > 0 (a duration, a distance)."""
    value = _float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text!r}")
    return value


def positive_int(text: str) -> int:
    """A whole number ≥ 1 (a count)."""
    value = _int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be ≥ 1, got {text!r}")
    return value


def natural_int(text: str) -> int:
    """A whole number ≥ 0 (a seed, a count where 0 means "automatic")."""
    value = _int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be ≥ 0, got {text!r}")
    return value


def cluster(text: str) -> str:
    """Where the work runs: `local`, `ray` or `ray://HOST:PORT` (`itcm.executor`)."""
    try:
        return parse_cluster(text)
    except InvalidSetting as err:
        raise argparse.ArgumentTypeError(str(err)) from None


CLUSTER_HELP = (
    "where the tasks run: local (default; processes here), ray (the Ray cluster of "
    "RAY_ADDRESS or `ray start`, else a new local one) or ray://HOST:PORT; "
    "RAY_ADDRESS alone also selects Ray"
)
