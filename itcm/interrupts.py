"""Signals as exceptions: SIGTERM stops a command the way Ctrl-C (SIGINT) does.

`timeout`, systemd and container stops send SIGTERM; Python's default is to die on
the spot, so a recording would lose its unclosed bag. Inside `terminate_raises()`
SIGTERM raises `Terminated` instead, a KeyboardInterrupt: every `with` block (a bag
being written) closes on the way out, and the command line reports it.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from types import FrameType


class Terminated(KeyboardInterrupt):
    """SIGTERM was received (exit status 143, 128 + the signal number)."""


def _raise_terminated(signum: int, frame: FrameType | None) -> None:
    raise Terminated(f"signal {signal.Signals(signum).name}")


def exit_status(err: KeyboardInterrupt) -> int:
    """The shell's status for a command stopped by `err`: 128 + the signal number."""
    return 128 + (signal.SIGTERM if isinstance(err, Terminated) else signal.SIGINT)


def signal_name(err: KeyboardInterrupt) -> str:
    return "SIGTERM" if isinstance(err, Terminated) else "SIGINT"


@contextlib.contextmanager
def terminate_raises() -> Iterator[None]:
    """Within the block, SIGTERM raises `Terminated` (main thread only; elsewhere a no-op)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
