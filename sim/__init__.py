"""The MuJoCo testbed of the ITCM: scene, telemanipulation chain, recorder, replay.

scene/physics (the TIAGo, gripper, table, cup) → master (the virtual pen) →
controller/slave (whole-body differential IK on the simulated robot) → recorder
(ROS 2 bags) → reach/film (a planned base pose tried in the scene); `sim.envs`: the
pick-and-place as Gymnasium environments, registered on import.
"""

from sim.controller import ControllerSettings, WholeBodyController
from sim.envs import OperatorPolicy, PickPlaceEnv
from sim.master import MasterDevice, MasterSettings, PenSamples
from sim.physics import ROBOT_JOINTS, Physics
from sim.reach import Reach, reach_position
from sim.recorder import RecordSettings, record
from sim.scene import SceneSettings, build_spec
from sim.slave import Slave
from sim.sweep import Sweep, SweepSettings

__all__ = [
    "ROBOT_JOINTS",
    "ControllerSettings",
    "MasterDevice",
    "MasterSettings",
    "OperatorPolicy",
    "PenSamples",
    "Physics",
    "PickPlaceEnv",
    "Reach",
    "RecordSettings",
    "SceneSettings",
    "Slave",
    "Sweep",
    "SweepSettings",
    "WholeBodyController",
    "build_spec",
    "reach_position",
    "record",
]
