"""The one teleoperation loop: operator → master → whole-body controller → physics → sinks.

Everything that drives the robot (the recording sweep, the reach check, the film,
the simulated human operator, the gymnasium environment) goes through
`TeleopLoop`. Per operator update the loop builds a `Percept` (what an operator
can know at that instant) and asks the operator for the pen samples of the next
window at the master's rate; the master maps them (clutch, scaling, filter) onto
slave goals, the slave steps the controller, servos and physics once per control
period, and every sink sees each period.

Frames: pen poses `T_m_pen` in the master frame; goals and robot poses in
`base_footprint` unless a name says `world`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from sim.master import PenSamples


@dataclass(frozen=True)
class MasterState:
    """The master device as the operator's hand feels it.

    Attributes:
        T_m_pen: (4, 4) pen pose of the last sample [m].
        coupled: coupling (clutch) button held.
        gripper: gripper button held.
        force_m: (3,) force rendered at the pen, in the master frame [N]: the
            slave's contact force, scaled (the Touch renders forces, no torques).
    """

    T_m_pen: np.ndarray
    coupled: bool
    gripper: bool
    force_m: np.ndarray


@dataclass(frozen=True)
class CameraFrame:
    """One head-camera image and what the renderer knows of it.

    Attributes:
        rgb: (H, W, 3) uint8 image.
        segmentation: (H, W, 2) int32 (object id, object type) per pixel, MuJoCo's
            segmentation rendering; -1 where nothing is seen.
        fovy: vertical field of view [rad].
        T_base_cam: (4, 4) pose of the optical frame (z forward, y down) in
            `base_footprint`.
    """

    rgb: np.ndarray
    segmentation: np.ndarray
    fovy: float
    T_base_cam: np.ndarray


@dataclass(frozen=True)
class Truth:
    """The simulator's ground truth, for scripted operators, sinks and tests only.

    A simulated human operator must not read it: it knows the world through
    `Percept.camera` and `Percept.master` alone.

    Attributes:
        T_base_tcp: (4, 4) TCP pose in `base_footprint` [m].
        T_base_cup: (4, 4) cup pose in `base_footprint` [m].
        q: (17,) robot joint positions in `sim.physics.ROBOT_JOINTS` order.
    """

    T_base_tcp: np.ndarray
    T_base_cup: np.ndarray
    q: np.ndarray


@dataclass(frozen=True)
class Percept:
    """What the loop hands an operator at one update.

    Attributes:
        t: simulated time [s].
        master: the master device's state.
        camera: the head-camera frame, or None when perception rendering is off.
        truth: ground truth (see `Truth` for who may read it).
    """

    t: float
    master: MasterState
    camera: CameraFrame | None
    truth: Truth


class Operator(Protocol):
    """Anything that holds the pen: a sweep, a scripted replay, a simulated human.

    `act` is called once per operator update (every `1 / update_hz` s of simulated
    time) with what can be perceived then; it returns the pen samples for the
    times `t` (the master-rate grid of the next window).
    """

    update_hz: float

    def act(self, percept: Percept, t: np.ndarray) -> PenSamples: ...

    @property
    def finished(self) -> bool: ...


class Sink(Protocol):
    """Receives every control period of the loop (bags, video, live metrics)."""

    def period(self, loop: TeleopLoop) -> None: ...

    def close(self) -> None: ...


class TeleopLoop:
    """Placeholder for the loop; see the module docstring for its contract."""
