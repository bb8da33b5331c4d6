"""ITCM: Inverse Telemanipulation Capability Maps, the model.

Runs on recordings alone (a real robot's bags or the testbed's): numpy, scipy,
Pinocchio and rosbags, never MuJoCo. The pipeline: `load_recording` → `build_map`
→ `save_map` / `load_map` → `make_task` → `merge_task` (the TS-ITCM and its best
and worst base pose).

The names below are imported on first use (PEP 562), so that `import itcm.cli`
and `itcm build` do not pay for matplotlib, rosbags' type stores or the task code
they do not use.
"""

from __future__ import annotations

import importlib
from typing import Any

# name → the module that defines it
_WHERE = {
    "BagWriter": "itcm.bags",
    "BasePose": "itcm.taskmap",
    "BuildSettings": "itcm.build_settings",
    "Grid": "itcm.grid",
    "GridMismatch": "itcm.errors",
    "InvalidRecording": "itcm.errors",
    "InvalidSetting": "itcm.errors",
    "ItcmError": "itcm.errors",
    "ItcmMap": "itcm.map",
    "KeepOut": "itcm.task_settings",
    "MapFormatError": "itcm.errors",
    "MapMeta": "itcm.map",
    "NoFeasibleBase": "itcm.errors",
    "OutputExists": "itcm.errors",
    "Recording": "itcm.recording",
    "RobotSettings": "itcm.robot",
    "Task": "itcm.task",
    "TaskMap": "itcm.taskmap",
    "TaskSettings": "itcm.task_settings",
    "TiagoKinematics": "itcm.robot",
    "UnknownName": "itcm.errors",
    "build_map": "itcm.builder",
    "export_text": "itcm.mapfile",
    "import_text": "itcm.mapfile",
    "load_map": "itcm.mapfile",
    "load_recording": "itcm.recording",
    "load_task_settings": "itcm.scenario",
    "make_task": "itcm.task",
    "merge_task": "itcm.merge",
    "save_map": "itcm.mapfile",
    "save_npz": "itcm.recording",
}

__all__ = sorted(_WHERE)


def __getattr__(name: str) -> Any:
    """Import `name` from its module on first use (PEP 562)."""
    if name not in _WHERE:
        raise AttributeError(f"module 'itcm' has no attribute {name!r}")
    value = getattr(importlib.import_module(_WHERE[name]), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_WHERE})
