"""Scenario files: every table of a scenario TOML is read here.

A scenario is a TOML file with the tables `[robot]` (`RobotSettings`, and its
`joints` sub-table: `JointNames`), `[build]` (`BuildSettings`), `[task]`
(`TaskSettings`), and the testbed's `[scene]` and `[record]` (read by `sim` through
`table`). A table given as a scalar (`task = 3`) and every bad value is an
`InvalidSetting` naming the file, the table and the key.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, TypeVar

from itcm.build_settings import BuildSettings
from itcm.errors import InvalidSetting
from itcm.recording import JointNames
from itcm.robot import RobotSettings
from itcm.settings import from_dict, load_toml
from itcm.task_settings import TaskSettings

T = TypeVar("T")


def table(
    path: str | Path, name: str, data: dict[str, Any] | None = None, *, required: bool = False
) -> dict[str, Any]:
    """A copy of the `[name]` table of the scenario at `path` ({} if it has none).

    Args:
        path: the scenario file (named in errors).
        name: the table's name; "a.b" for a sub-table.
        data: the file's contents if already read (`load_toml(path)`).
        required: a missing table is an error.
    """
    node: Any = load_toml(path) if data is None else data
    for i, part in enumerate(name.split(".")):
        if part not in node:
            if required:
                raise InvalidSetting(f"{path}: no [{name}] table (tables found: {sorted(node)})")
            return {}
        node = node[part]
        if not isinstance(node, dict):
            here = ".".join(name.split(".")[: i + 1])
            raise InvalidSetting(f"{path}: [{here}] must be a table, got {node!r}")
    return dict(node)


def settings(
    cls: type[T], path: str | Path, name: str, data: dict[str, Any] | None = None, **kw: Any
) -> T:
    """The dataclass `cls` from the `[name]` table of the scenario at `path`."""
    return from_dict(cls, table(path, name, data, **kw), f"{path} [{name}]")


def robot_table(path: str | Path, data: dict[str, Any] | None = None) -> dict[str, Any]:
    """The `[robot]` table without its `joints` sub-table (the recording's joint names)."""
    robot = table(path, "robot", data)
    robot.pop("joints", None)
    return robot


def load_robot(path: str | Path | None) -> RobotSettings:
    """Robot settings from a scenario file's `[robot]` table (defaults without one)."""
    if path is None:
        return RobotSettings()
    return from_dict(RobotSettings, robot_table(path), f"{path} [robot]")


def load_joint_names(path: str | Path | None) -> JointNames:
    """The `[robot.joints]` table: the recording's name of each model joint."""
    if path is None:
        return JointNames()
    return settings(JointNames, path, "robot.joints")


def load_build(path: str | Path | None) -> BuildSettings:
    """The `[build]` table of a scenario file (defaults without a file)."""
    return BuildSettings() if path is None else settings(BuildSettings, path, "build")


def load_task_settings(path: str | Path) -> TaskSettings:
    """The `[task]` table of the scenario TOML at `path` (required)."""
    return settings(TaskSettings, path, "task", required=True)
