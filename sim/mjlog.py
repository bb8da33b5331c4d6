"""MuJoCo's warnings go to stderr, never to a `MUJOCO_LOG.TXT` in the working folder.

Without a user handler MuJoCo prints each warning and appends it to
`MUJOCO_LOG.TXT` in the current directory, wherever the user runs from. Importing
`sim` installs `to_stderr` as the handler (`mujoco.set_mju_user_warning`).
"""

from __future__ import annotations

import sys

import mujoco


def to_stderr(message: str) -> None:
    """Print one MuJoCo warning on stderr."""
    print(f"MuJoCo warning: {message}", file=sys.stderr)


mujoco.set_mju_user_warning(to_stderr)
