"""TIAGo kinematics with Pinocchio: FK, arm Jacobian, limits and head camera.

The robot is `example-robot-data`'s `tiago_no_hand.urdf` plus a fixed tool centre
point (TCP), `gripper_grasp_link`, at `tcp_offset` metres along the x axis (the
approach direction) of `arm_tool_link`. Frames:

- `base_footprint`: on the floor, x forward, z up. All poses below are in it unless
  the name says otherwise.
- shoulder frame: origin at `arm_1_link`, axes of `base_footprint` (it moves with the
  lift, never rotates relative to the base).

Pinocchio parses the URDF and is the reference; the batched FK and Jacobian below
walk Pinocchio's own joint placements with numpy because a map is built from
~10⁵ samples and one Python call per sample into Pinocchio costs more than the
whole vectorised chain (tests check both against `pinocchio.framesForwardKinematics`
and `pinocchio.computeFrameJacobian`).
"""

from __future__ import annotations

import hashlib
import importlib.metadata
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
import pinocchio as pin

from itcm.errors import InvalidSetting, UnknownName

LIFT_JOINT = "torso_lift_joint"
ARM_JOINTS: tuple[str, ...] = tuple(f"arm_{i}_joint" for i in range(1, 8))
HEAD_JOINTS: tuple[str, ...] = ("head_1_joint", "head_2_joint")
TOOL_FRAME = "arm_tool_link"
TCP_FRAME = "gripper_grasp_link"
WRIST_FRAME = "arm_7_link"
SHOULDER_FRAME = "arm_1_link"
CAMERA_FRAME = "xtion_rgb_optical_frame"
TIAGO_URDF = "robots/tiago_description/robots/tiago_no_hand.urdf"

_AXES = {"X": 0, "Y": 1, "Z": 2}


def example_robot_data_dir() -> Path:
    """Folder that holds `example-robot-data`'s `robots/` (installed by pip, via cmeel)."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError as err:
        raise InvalidSetting("the package example-robot-data is not installed") from err
    root = Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data")))
    if not (root / "robots").is_dir():
        raise InvalidSetting(f"example-robot-data has no robots/ folder under {root}")
    return root


def tiago_urdf_path() -> Path:
    """Path of `tiago_no_hand.urdf` inside `example-robot-data`."""
    return example_robot_data_dir() / TIAGO_URDF


@dataclass(frozen=True)
class RobotSettings:
    """Which robot model to load.

    Attributes:
        urdf: path of the URDF; empty means `example-robot-data`'s TIAGo.
        tcp_offset: TCP distance [m] along the x axis of `arm_tool_link` (the
            gripper's approach axis); must match the gripper in `assets/`.
    """

    urdf: str = ""
    tcp_offset: float = 0.12

    @property
    def urdf_path(self) -> Path:
        return Path(self.urdf) if self.urdf else tiago_urdf_path()


def _joint_motion(kind: str, q: np.ndarray) -> np.ndarray:
    """Homogeneous transforms (N, 4, 4) of one 1-DoF Pinocchio joint at values q (N,)."""
    n = q.shape[0]
    T = np.tile(np.eye(4), (n, 1, 1))
    axis = _AXES[kind[-1]]
    if kind.startswith("JointModelR"):
        i, j = [a for a in range(3) if a != axis]
        c, s = np.cos(q), np.sin(q)
        sign = 1.0 if axis != 1 else -1.0  # rotation about y: z→x is positive
        T[:, i, i] = c
        T[:, j, j] = c
        T[:, i, j] = -s * sign
        T[:, j, i] = s * sign
    else:
        T[:, axis, 3] = q
    return T


class TiagoKinematics:
    """Arm and head kinematics of the TIAGo, loaded once from the URDF.

    Joint vectors use the orders `ARM_JOINTS` (7) and `HEAD_JOINTS` (2); the lift is
    a separate scalar or (N,) array [m].
    """

    def __init__(self, settings: RobotSettings | None = None) -> None:
        self.settings = settings or RobotSettings()
        path = self.settings.urdf_path
        if not path.is_file():
            raise InvalidSetting(f"robot URDF not found: {path}")
        self.urdf_path = path
        full = pin.buildModelFromUrdf(str(path))
        keep = {LIFT_JOINT, *ARM_JOINTS, *HEAD_JOINTS}
        missing = keep - set(full.names)
        if missing:
            raise UnknownName(f"{path} lacks the joints {sorted(missing)}")
        locked = [full.getJointId(n) for n in full.names[1:] if n not in keep]
        model = pin.buildReducedModel(full, locked, pin.neutral(full))
        tool = model.frames[model.getFrameId(TOOL_FRAME)]
        offset = pin.SE3(np.eye(3), np.array([self.settings.tcp_offset, 0.0, 0.0]))
        model.addFrame(
            pin.Frame(
                TCP_FRAME,
                tool.parentJoint,
                tool.parentFrame,
                tool.placement * offset,
                pin.FrameType.OP_FRAME,
            )
        )
        self.model = model
        self.data = model.createData()
        self._idx_q = {n: model.joints[model.getJointId(n)].idx_q for n in keep}
        self.arm_lower = np.array([model.lowerPositionLimit[self._idx_q[n]] for n in ARM_JOINTS])
        self.arm_upper = np.array([model.upperPositionLimit[self._idx_q[n]] for n in ARM_JOINTS])
        self.lift_limits = (
            float(model.lowerPositionLimit[self._idx_q[LIFT_JOINT]]),
            float(model.upperPositionLimit[self._idx_q[LIFT_JOINT]]),
        )
        self.head_lower = np.array([model.lowerPositionLimit[self._idx_q[n]] for n in HEAD_JOINTS])
        self.head_upper = np.array([model.upperPositionLimit[self._idx_q[n]] for n in HEAD_JOINTS])
        for a in (self.arm_lower, self.arm_upper, self.head_lower, self.head_upper):
            a.flags.writeable = False

    @cached_property
    def model_hash(self) -> str:
        """SHA-256 of the URDF text and the TCP offset: names the robot a map belongs to."""
        h = hashlib.sha256(self.urdf_path.read_bytes())
        h.update(repr(float(self.settings.tcp_offset)).encode())
        return h.hexdigest()

    def frame_names(self) -> list[str]:
        return [f.name for f in self.model.frames]

    def frame_id(self, name: str) -> int:
        """Pinocchio frame id of `name`; raises `UnknownName` listing the valid ones."""
        if not self.model.existFrame(name):
            raise UnknownName(f"unknown frame {name!r}; valid frames: {self.frame_names()}")
        return self.model.getFrameId(name)

    def configuration(
        self, q_arm: np.ndarray, lift: float = 0.0, head: np.ndarray | None = None
    ) -> np.ndarray:
        """Pinocchio configuration vector (nq,) from arm (7,), lift [m] and head (2,)."""
        q = pin.neutral(self.model)
        q[self._idx_q[LIFT_JOINT]] = lift
        for name, value in zip(ARM_JOINTS, np.asarray(q_arm, float), strict=True):
            q[self._idx_q[name]] = value
        for name, value in zip(HEAD_JOINTS, np.zeros(2) if head is None else head, strict=True):
            q[self._idx_q[name]] = value
        return q

    def configurations(
        self,
        q_arm: np.ndarray,
        lift: float | np.ndarray = 0.0,
        head: np.ndarray | None = None,
    ) -> np.ndarray:
        """Pinocchio configuration vectors (N, nq) of arms (N, 7), lifts [m], heads (N, 2)."""
        q_arm = np.atleast_2d(np.asarray(q_arm, float))
        n = q_arm.shape[0]
        Q = np.tile(pin.neutral(self.model), (n, 1))
        Q[:, [self._idx_q[name] for name in ARM_JOINTS]] = q_arm
        Q[:, self._idx_q[LIFT_JOINT]] = np.broadcast_to(np.asarray(lift, float), (n,))
        if head is not None:
            Q[:, [self._idx_q[name] for name in HEAD_JOINTS]] = np.broadcast_to(head, (n, 2))
        return Q

    def _chain(self, frame: str) -> tuple[list[int], pin.SE3]:
        """Joint ids from the root to `frame`'s parent joint, and the frame placement."""
        fr = self.model.frames[self.frame_id(frame)]
        joints = []
        j = fr.parentJoint
        while j > 0:
            joints.append(j)
            j = self.model.parents[j]
        return joints[::-1], fr.placement

    def _walk(
        self,
        frame: str,
        q_arm: np.ndarray | None,
        lift: float | np.ndarray,
        head: np.ndarray | None,
    ) -> tuple[np.ndarray, dict[int, np.ndarray], bool]:
        """Walk the chain to `frame` once: (N, 4, 4) frame poses, joint frame poses by id."""
        single = q_arm is None or np.ndim(q_arm) == 1
        q_arm = np.atleast_2d(np.zeros(7) if q_arm is None else np.asarray(q_arm, float))
        if q_arm.shape[1:] != (7,):
            raise InvalidSetting(f"arm joint array must be (N, 7), got {q_arm.shape}")
        n = q_arm.shape[0]
        values = {name: q_arm[:, i] for i, name in enumerate(ARM_JOINTS)}
        values[LIFT_JOINT] = np.broadcast_to(np.asarray(lift, float), (n,))
        head = np.broadcast_to(np.zeros(2) if head is None else np.asarray(head, float), (n, 2))
        values.update({name: head[:, i] for i, name in enumerate(HEAD_JOINTS)})
        joints, placement = self._chain(frame)
        T = np.tile(np.eye(4), (n, 1, 1))
        joint_poses = {}
        for j in joints:
            T = T @ self.model.jointPlacements[j].homogeneous
            T = T @ _joint_motion(self.model.joints[j].shortname(), values[self.model.names[j]])
            joint_poses[j] = T
        return T @ placement.homogeneous, joint_poses, single

    def fk(
        self,
        frame: str,
        q_arm: np.ndarray | None = None,
        lift: float | np.ndarray = 0.0,
        head: np.ndarray | None = None,
    ) -> np.ndarray:
        """Poses `T_base_frame` of `frame` in `base_footprint`, vectorised.

        Args:
            frame: a frame name of the model (e.g. `gripper_grasp_link`, `arm_7_link`).
            q_arm: (N, 7) or (7,) arm joint values [rad]; None means zeros.
            lift: scalar or (N,) lift [m].
            head: (N, 2) or (2,) head joint values [rad]; None means zeros.

        Returns:
            (N, 4, 4) homogeneous transforms [m], or (4, 4) for a single configuration.
        """
        T, _, single = self._walk(frame, q_arm, lift, head)
        return T[0] if single else T

    def shoulder_position(self, lift: float | np.ndarray = 0.0) -> np.ndarray:
        """Origin of the shoulder frame in `base_footprint` [m]: (3,) or (N, 3)."""
        p = self.fk(SHOULDER_FRAME, np.zeros((np.size(lift), 7)), lift)[:, :3, 3]
        return p[0] if np.ndim(lift) == 0 else p

    def fk_shoulder(self, frame: str, q_arm: np.ndarray) -> np.ndarray:
        """Poses `T_sh_frame` (N, 4, 4) of `frame` in the shoulder frame; independent of lift."""
        T = np.array(self.fk(frame, np.atleast_2d(q_arm), 0.0))
        T[:, :3, 3] -= self.shoulder_position(0.0)
        return T

    def arm_jacobian(
        self, q_arm: np.ndarray, frame: str = TCP_FRAME, lift: float | np.ndarray = 0.0
    ) -> np.ndarray:
        """6×7 arm Jacobians (N, 6, 7): rows [v; ω] of `frame`'s origin, base axes.

        Pinocchio's LOCAL_WORLD_ALIGNED convention: v [m/s] is the velocity of the
        frame origin, ω [rad/s] the angular velocity, both in `base_footprint` axes,
        per unit rate of `arm_1_joint` … `arm_7_joint`.
        """
        return self.pose_and_jacobian(q_arm, frame, lift)[1]

    def pose_and_jacobian(
        self, q_arm: np.ndarray, frame: str = TCP_FRAME, lift: float | np.ndarray = 0.0
    ) -> tuple[np.ndarray, np.ndarray]:
        """Poses `T_base_frame` (N, 4, 4) and `arm_jacobian`s (N, 6, 7) in one chain walk."""
        T, joint_poses, _ = self._walk(frame, np.atleast_2d(q_arm), lift, None)
        p = T[:, :3, 3]
        J = np.zeros((T.shape[0], 6, 7))
        for i, name in enumerate(ARM_JOINTS):
            j = self.model.getJointId(name)
            kind = self.model.joints[j].shortname()
            axis = joint_poses[j][:, :3, _AXES[kind[-1]]]
            if kind.startswith("JointModelR"):
                J[:, :3, i] = np.cross(axis, p - joint_poses[j][:, :3, 3])
                J[:, 3:, i] = axis
            else:
                J[:, :3, i] = axis
        return T, J

    def camera_pose(self, head: np.ndarray | None = None, lift: float = 0.0) -> np.ndarray:
        """Pose `T_base_cam` (4, 4) of `xtion_rgb_optical_frame` (z forward, y down)."""
        return self.fk(CAMERA_FRAME, np.zeros(7), lift, head)

    def camera_position_shoulder(self) -> np.ndarray:
        """Head camera position (3,) in the shoulder frame at head joints 0 [m].

        Camera and shoulder both ride on the lift, so this does not depend on it.
        """
        return self.camera_pose()[:3, 3] - self.shoulder_position(0.0)
