"""Signals as exceptions: SIGTERM stops a command the way Ctrl-C (SIGINT) does.

`timeout`, systemd and container stops send SIGTERM; Python's default is to die on
the spot, so a recording would lose its unclosed bag. Inside `signals_raise()`
SIGTERM raises `Terminated`, a KeyboardInterrupt, and SIGINT raises
KeyboardInterrupt as usual: every `with` block (a bag being written) closes on the
way out, and the command line reports it. Within `uninterrupted()` (a message being
written with its count, a bag being closed) the exception waits until the block
ends, so a bag's contents and its metadata always agree.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from types import FrameType


class Terminated(KeyboardInterrupt):
    """SIGTERM was received (exit status 143, 128 + the signal number)."""


_held: dict[str, int | KeyboardInterrupt | None] = {"depth": 0, "pending": None}


def raise_signal(signum: int, frame: FrameType | None = None) -> None:
    """Signal handler: raise KeyboardInterrupt (SIGINT) or Terminated (others), or hold it."""
    err = (
        KeyboardInterrupt() if signum == signal.SIGINT else Terminated(signal.Signals(signum).name)
    )
    if _held["depth"]:
        _held["pending"] = err
    else:
        raise err


@contextlib.contextmanager
def uninterrupted() -> Iterator[None]:
    """Hold a signal that arrives within the block; raise it once the block has ended."""
    _held["depth"] = int(_held["depth"] or 0) + 1
    try:
        yield
    finally:
        _held["depth"] = int(_held["depth"] or 0) - 1
        pending = _held["pending"]
        if not _held["depth"] and isinstance(pending, KeyboardInterrupt):
            _held["pending"] = None
            raise pending


def exit_status(err: KeyboardInterrupt) -> int:
    """The shell's status for a command stopped by `err`: 128 + the signal number."""
    return 128 + (signal.SIGTERM if isinstance(err, Terminated) else signal.SIGINT)


def signal_name(err: KeyboardInterrupt) -> str:
    return "SIGTERM" if isinstance(err, Terminated) else "SIGINT"


@contextlib.contextmanager
def signals_raise() -> Iterator[None]:
    """Within the block SIGINT and SIGTERM raise (see the module docstring).

    Only the main thread receives signals; elsewhere this does nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.signal(s, raise_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
