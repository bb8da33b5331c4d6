"""ITCM: Inverse Telemanipulation Capability Maps, the model.

Runs on recordings alone (a real robot's bags or the testbed's): numpy, scipy,
Pinocchio and rosbags, never MuJoCo. The pipeline: `load_recording` → `build_map`
→ `save_map` / `load_map` → `make_task` → `merge_task` (the TS-ITCM and its best
and worst base pose).
"""

from itcm.bags import BagWriter
from itcm.builder import BuildSettings, build_map
from itcm.errors import (
    GridMismatch,
    InvalidRecording,
    InvalidSetting,
    ItcmError,
    MapFormatError,
    NoFeasibleBase,
    UnknownName,
)
from itcm.grid import Grid
from itcm.map import ItcmMap, MapMeta
from itcm.mapfile import export_text, import_text, load_map, save_map
from itcm.merge import merge_task
from itcm.recording import Recording, load_recording, save_npz
from itcm.robot import RobotSettings, TiagoKinematics
from itcm.task import Task, load_task_settings, make_task
from itcm.task_settings import KeepOut, TaskSettings
from itcm.taskmap import BasePose, TaskMap

__all__ = [
    "BagWriter",
    "BasePose",
    "BuildSettings",
    "Grid",
    "GridMismatch",
    "InvalidRecording",
    "InvalidSetting",
    "ItcmError",
    "ItcmMap",
    "KeepOut",
    "MapFormatError",
    "MapMeta",
    "NoFeasibleBase",
    "Recording",
    "RobotSettings",
    "Task",
    "TaskMap",
    "TaskSettings",
    "TiagoKinematics",
    "UnknownName",
    "build_map",
    "export_text",
    "import_text",
    "load_map",
    "load_recording",
    "load_task_settings",
    "make_task",
    "merge_task",
    "save_map",
    "save_npz",
]
