"""The slave side of the chain: the whole-body controller driving the simulated robot.

One control period: the controller solves its QP toward the goal, its joint
command goes to the lift and arm position servos, and the physics advances by the
period. Errors are measured on the simulated robot, not on the controller's model.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from itcm.errors import InvalidSetting
from itcm.robot import HEAD_JOINTS, LIFT_JOINT
from sim.controller import ControllerSettings, WholeBodyController
from sim.physics import Physics


class Slave:
    """A `Physics` and its `WholeBodyController`, stepped together.

    Args:
        physics: the simulated scene (its robot starts where it is).
        settings: controller settings.
    """

    def __init__(self, physics: Physics, settings: ControllerSettings | None = None) -> None:
        self.physics = physics
        self.controller = WholeBodyController(settings, physics.settings.robot)
        dt, step = self.controller.dt, physics.model.opt.timestep
        self.substeps = round(dt / step)
        if abs(self.substeps * step - dt) > 1e-12:
            raise InvalidSetting(
                f"control period {dt} s is not a multiple of the timestep {step} s"
            )
        self.reset()

    def reset(self) -> None:
        """Start the controller from the robot's measured lift, arm and head."""
        lift = float(self.physics.joint_positions((LIFT_JOINT,))[0])
        head = self.physics.joint_positions(HEAD_JOINTS)
        self.controller.reset(lift, self.physics.arm_positions(), head)

    def step(self, T_base_goal: np.ndarray) -> None:
        """One control period toward `T_base_goal` (4, 4) of the controlled frame."""
        self.controller.step(T_base_goal)
        self.physics.command({LIFT_JOINT: self.controller.lift})
        self.physics.command_arm(self.controller.q_arm)
        self.physics.step(self.substeps)

    def hold(self, T_base_goal: np.ndarray, seconds: float) -> tuple[float, float]:
        """Track a fixed goal for `seconds`; returns the final TCP error ([m], [rad])."""
        for _ in range(round(seconds / self.controller.dt)):
            self.step(T_base_goal)
        return self.tcp_error(T_base_goal)

    def tcp_error(self, T_base_goal: np.ndarray) -> tuple[float, float]:
        """Position [m] and angle [rad] of the simulated TCP to `T_base_goal`."""
        T = self.physics.in_base(self.physics.tcp_pose())
        angle = Rotation.from_matrix(T_base_goal[:3, :3] @ T[:3, :3].T).magnitude()
        return float(np.linalg.norm(T_base_goal[:3, 3] - T[:3, 3])), float(angle)
