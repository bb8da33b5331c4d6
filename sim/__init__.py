"""The MuJoCo testbed of the ITCM: scene, telemanipulation chain, recorder, replay.

scene/physics (the TIAGo, gripper, table, cup) → master (the virtual pen) →
controller/slave (whole-body differential IK on the simulated robot), run by the
one teleoperation loop (teleop, its sinks) for every operator: the recording sweep
(recorder → ROS 2 bags), the scripted pick and place of reach/film (a planned base
pose tried in the scene); `sim.envs`: the pick-and-place as Gymnasium
environments, registered on import.

Importing `sim` first picks the OpenGL backend (`sim.gl`, before MuJoCo is
imported) and sends MuJoCo's warnings to stderr (`sim.mjlog`).
"""

from sim import gl, mjlog  # noqa: F401  (first: they act on import)
from sim.controller import ControllerSettings, WholeBodyController
from sim.envs import OperatorPolicy, PickPlaceEnv
from sim.master import MasterDevice, MasterSettings, PenSamples
from sim.physics import ROBOT_JOINTS, Physics
from sim.reach import Placement, Reach, ReachCheck, pick_and_place, reach_position
from sim.recorder import RecordSettings, record
from sim.scene import SceneSettings, build_spec
from sim.slave import Slave
from sim.sweep import Sweep, SweepOperator, SweepSettings
from sim.teleop import LoopSettings, Operator, Percept, Sink, TeleopLoop

__all__ = [
    "ROBOT_JOINTS",
    "ControllerSettings",
    "LoopSettings",
    "MasterDevice",
    "MasterSettings",
    "Operator",
    "OperatorPolicy",
    "PenSamples",
    "Percept",
    "Physics",
    "PickPlaceEnv",
    "Placement",
    "Reach",
    "ReachCheck",
    "RecordSettings",
    "SceneSettings",
    "Sink",
    "Slave",
    "Sweep",
    "SweepOperator",
    "SweepSettings",
    "TeleopLoop",
    "WholeBodyController",
    "build_spec",
    "pick_and_place",
    "reach_position",
    "record",
]
