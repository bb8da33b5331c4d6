"""The pick-and-place as a Gymnasium environment, run on the one `TeleopLoop`.

One environment step is one control period of the loop (1 / `ControllerSettings.rate_hz`
s of simulated time): the action moves the master pen (or, in the goal variant, the
TCP goal) by an increment, `PenOperator` holds the pen there for the period, and the
loop maps it through the master onto the whole-body controller and the physics,
exactly as for the recording sweep and the simulated participant.

Frames: poses in `base_footprint` (the pen in the master frame, whose axes are
those of `base_footprint`); positions [m], angles [rad]; quaternions (x, y, z, w).

Goal-conditioned like Gymnasium-Robotics' Fetch tasks: `achieved_goal` is the
cup's position, `desired_goal` the place position (both (3,) in `base_footprint`),
and `compute_reward` gives the reward of any pair.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces
from scipy.spatial.transform import Rotation

from itcm.errors import InvalidSetting
from itcm.taskmap import BasePose
from sim.commands.trial import resolve_base, trial_scenario
from sim.master import MasterDevice, MasterSettings, PenSamples
from sim.operator.trial import TrialScenario, resolve_pose, segmentation_frame
from sim.physics import ROBOT_JOINTS, Physics
from sim.scene import HEAD_CAMERA
from sim.slave import Slave
from sim.teleop import LoopSettings, Percept, TeleopLoop

DEFAULT_SCENARIO = Path(__file__).resolve().parents[2] / "scenarios" / "operator.toml"
"""The scenario of `itcm trial` (scene, master, controller, operator, trial limits)."""

CUP_JOINT = "cup_free"
REACH_PUSH = 0.02
"""The cup left the reach when pushed beyond `TrialSettings.reach`, or this far [m]
beyond where it stood if that was already further (as `itcm trial` judges)."""
CONTROLS = ("pen", "goal")


@dataclass(frozen=True)
class EnvSettings:
    """The environment's own numbers (the task's limits are the scenario's `[trial]`).

    Attributes:
        pen_step: pen translation [m] per period of a unit action along an axis:
            0.004 m per 20 ms is 0.2 m/s at the pen, 1.6 m/s at the slave after the
            ×8 scaling, above the 0.45 m/s the simulated participant drives at
            (`MovementSettings.max_speed`), so its moves are never cut (ours).
        rot_step: pen rotation [rad] per period of a unit action (a rotation vector
            in the master frame): 0.1 rad per 20 ms = 5 rad/s (ours).
        goal_reach: half side [m] of the box around `base_footprint` the goal variant's
            TCP goal is kept in (the arm reaches ≈ 1.15 m: `TrialSettings.reach`).
        cup_jitter: half width [m] of the uniform offset of the cup from the pick
            marker at reset, in x and y (the experimenter puts it on the marker by
            hand: ~1 cm, our figure).
        image: (width, height) [px] of the head-camera image of `render()` and of the
            `image` observation (320 × 240, the issue's benchmark size).
        reward: "sparse" (−1 until the cup is inside the place circle, 0 there, as
            Fetch) or "dense" (minus the cup's distance to the place position [m]).
        failure_penalty: reward term on the step a failure ends the episode.
    """

    pen_step: float = 0.004
    rot_step: float = 0.1
    goal_reach: float = 1.2
    cup_jitter: float = 0.01
    image: tuple[int, int] = (320, 240)
    reward: str = "sparse"
    failure_penalty: float = 1.0

    def __post_init__(self) -> None:
        if min(self.pen_step, self.rot_step, self.goal_reach) <= 0 or self.cup_jitter < 0:
            raise InvalidSetting(f"env steps and reach must be > 0, cup_jitter ≥ 0: {self}")
        if self.reward not in ("sparse", "dense"):
            raise InvalidSetting(f"env reward must be 'sparse' or 'dense', got {self.reward!r}")
        if min(self.image) < 1 or self.failure_penalty < 0:
            raise InvalidSetting(f"env image size must be ≥ 1 px, failure_penalty ≥ 0: {self}")


class PenOperator:
    """The `sim.teleop.Operator` of the environment: holds the pen where the action put it.

    It acts once per control period (`update_hz` = the control rate) and returns
    that pen pose and those buttons for every master sample of the period (a
    zero-order hold).

    Attributes:
        position: (3,) pen position in the master frame [m].
        rpy: (3,) pen roll, pitch, yaw [rad].
        coupled: the coupling (clutch) button is held; gripper: the gripper button.
    """

    def __init__(self, update_hz: float, position: np.ndarray, rpy: np.ndarray) -> None:
        self.update_hz = update_hz
        self.position, self.rpy = np.array(position, float), np.array(rpy, float)
        self.coupled = self.gripper = False

    @property
    def finished(self) -> bool:
        return False

    def act(self, percept: Percept, t: np.ndarray) -> PenSamples:
        n = len(t)
        return PenSamples(
            t=np.asarray(t, float),
            position=np.tile(self.position, (n, 1)),
            rpy=np.tile(self.rpy, (n, 1)),
            coupled=np.full(n, self.coupled),
            gripper=np.full(n, self.gripper),
        )


def goal_master(settings: EnvSettings, rate_hz: float) -> MasterSettings:
    """The master of the goal variant: the identity (scale 1, origin at the base, no
    filter), its workspace the box of half side `goal_reach`, so the pen is the TCP
    goal in `base_footprint`."""
    side = 2 * settings.goal_reach
    return MasterSettings(
        workspace=(side, side, side),
        yaw_limits=(-math.pi, math.pi),
        rate_hz=rate_hz,
        scale=1.0,
        slave_origin=(0.0, 0.0, 0.0),
        filter=False,
    )


def rpy_of(R: np.ndarray) -> np.ndarray:
    """Roll, pitch, yaw (3,) [rad] of rotation matrices (3, 3), R = Rz·Ry·Rx."""
    return Rotation.from_matrix(R).as_euler("ZYX")[::-1].copy()


def pose7(T: np.ndarray) -> np.ndarray:
    """(7,) position [m] and unit quaternion (x, y, z, w), w ≥ 0, of a pose (4, 4).

    MuJoCo's `mju_mat2Quat` rather than scipy's `Rotation`: it is called twice per
    step and costs a fraction of building a `Rotation`."""
    wxyz = np.empty(4)
    mujoco.mju_mat2Quat(wxyz, np.ascontiguousarray(T[:3, :3]).reshape(9))
    q = np.roll(wxyz, -1)
    return np.concatenate([T[:3, 3], -q if q[3] < 0 else q])


def base_pose_of(
    base_pose: BasePose | str | tuple[float, float, float],
    scenario_path: str,
    scenario: TrialScenario,
    map_path: str | None,
) -> BasePose:
    """The base pose in the world (= task) frame with its lift.

    `base_pose`: a `BasePose`; (x [m], y [m], yaw [rad]) with the scenario's lift; or
    "expert", "itcm-high", "itcm-low" (planned on `map_path` by `itcm.merge.plan`,
    as `itcm trial --pose`), or "X,Y,YAW_DEG".
    """
    if isinstance(base_pose, BasePose):
        return base_pose
    if isinstance(base_pose, str):
        return resolve_base(base_pose, scenario_path, scenario, map_path)
    x, y, yaw = (float(v) for v in base_pose)
    if not all(math.isfinite(v) for v in (x, y, yaw)):
        raise InvalidSetting(f"base_pose {base_pose}: values must be finite")
    return BasePose(x, y, yaw, scenario.trial.lift, float("nan"))


class PickPlaceEnv(gym.Env):
    """The thesis' pick-and-place from one base pose, through the telemanipulation chain.

    Args:
        base_pose: where the base stands (see `base_pose_of`); default the expert's.
        map_path: the ITCM (.itcm.npz) for "itcm-high" / "itcm-low".
        scenario: scenario TOML of `itcm trial` (default `scenarios/operator.toml`).
        render_mode: None or "rgb_array" (the head camera, `settings.image` in size).
        control: "pen" — action (8,) in [−1, 1]: pen translation (3,) × `pen_step`,
            pen rotation vector (3,) × `rot_step` in the master frame, the gripper
            button and the coupling (clutch) button (each held when > 0); the master
            scales the pen and clutches as for a participant (uncoupled, the slave
            holds its goal). "goal" — the same on the TCP goal in `base_footprint`:
            translation × `pen_step` × the scenario master's scale, rotation ×
            `rot_step`.
        privileged: add the cup's pose (`cup_pose`) to the observation.
        image: add the head-camera image (`image`) to the observation.
        settings: `EnvSettings`.

    Observation (a Dict; every array a fresh copy, float64 unless said):
        joint_pos, joint_vel: (17,) `sim.physics.ROBOT_JOINTS` [m, rad; m/s, rad/s].
        tcp_pose: (7,) TCP in `base_footprint` (position, quaternion).
        pen: (6,) pen position [m] and roll, pitch, yaw [rad] (master frame; in the
            goal variant the TCP goal in `base_footprint`).
        buttons: (2,) int8 coupled, gripper.
        pen_force: (3,) force rendered at the pen [N] (master frame).
        achieved_goal: (3,) cup position [m]; desired_goal: (3,) place position [m].
        image: (H, W, 3) uint8 head camera (with `image`).
        cup_pose: (7,) cup in `base_footprint` (with `privileged`).

    The episode terminates on success (the cup released, upright inside the place
    circle, the TCP `retreat_distance` from the place position: tct's end) or failure
    (the cup fell or was pushed out of reach); `TimeLimit` truncates it at the trial's
    limit. Unlike `itcm trial`, which judges the cup where the operator left it, the
    episode ends at the first retreat from a successful place.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(
        self,
        base_pose: BasePose | str | tuple[float, float, float] = "expert",
        map_path: str | None = None,
        scenario: str | Path = DEFAULT_SCENARIO,
        render_mode: str | None = None,
        control: str = "pen",
        privileged: bool = False,
        image: bool = False,
        settings: EnvSettings | None = None,
    ) -> None:
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise InvalidSetting(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if control not in CONTROLS:
            raise InvalidSetting(f"control must be one of {CONTROLS}, got {control!r}")
        self.render_mode, self.control = render_mode, control
        self.privileged, self.image = privileged, image
        self.settings = settings or EnvSettings()
        self.scenario = trial_scenario(str(scenario))
        self.base_pose = base_pose_of(base_pose, str(scenario), self.scenario, map_path)
        self.physics = Physics(resolve_pose(self.base_pose, self.scenario))
        self.slave = Slave(self.physics, self.scenario.controller)
        rate = self.scenario.controller.rate_hz
        self.metadata = {**self.metadata, "render_fps": rate}
        m = self.scenario.master
        self.master = MasterDevice(m if control == "pen" else goal_master(self.settings, rate))
        self.step_size = self.settings.pen_step * (1.0 if control == "pen" else m.scale)
        s = self.scenario.scene
        self._look = np.array(
            [(s.pick_xy[0] + s.place_xy[0]) / 2, (s.pick_xy[1] + s.place_xy[1]) / 2, s.table.height]
        )
        # the place position as `itcm trial` takes it: the cup's grasp height over the marker
        place_world = np.array([*s.place_xy, s.table.height + s.cup.height * 0.45, 1.0])
        self.place = np.linalg.solve(self.physics.base_pose(), place_world)[:3]
        self.action_space = spaces.Box(-1.0, 1.0, (8,), np.float32)
        self.observation_space = self._observation_space()
        self.loop: TeleopLoop | None = None
        self.operator: PenOperator | None = None
        self._grasped = False
        self._cup_start = 0.0

    def _observation_space(self) -> spaces.Dict:
        def box(n: int) -> spaces.Box:
            return spaces.Box(-np.inf, np.inf, (n,), np.float64)

        joints = len(ROBOT_JOINTS)
        d: dict[str, spaces.Space] = {
            "joint_pos": box(joints),
            "joint_vel": box(joints),
            "tcp_pose": box(7),
            "pen": box(6),
            "buttons": spaces.MultiBinary(2),
            "pen_force": box(3),
            "achieved_goal": box(3),
            "desired_goal": box(3),
        }
        if self.image:
            w, h = self.settings.image
            d["image"] = spaces.Box(0, 255, (h, w, 3), np.uint8)
        if self.privileged:
            d["cup_pose"] = box(7)
        return spaces.Dict(d)

    # -- gymnasium API -----------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Home the robot at the base pose, the cup on the pick marker within
        `cup_jitter` (drawn from `np_random`), the head between the markers; the pen
        uncoupled at the workspace centre (goal variant: at the TCP)."""
        super().reset(seed=seed)
        p = self.physics
        p.reset()
        jitter = self.settings.cup_jitter
        adr = p.qpos_address(CUP_JOINT)
        p.data.qpos[adr : adr + 2] += self.np_random.uniform(-jitter, jitter, 2)
        p.forward()
        p.look_at(self._look)
        self.slave.reset()
        rate = self.scenario.controller.rate_hz
        if self.control == "pen":
            self.operator = PenOperator(rate, np.zeros(3), np.zeros(3))
        else:
            T = p.in_base(p.tcp_pose())
            self.operator = PenOperator(rate, T[:3, 3], rpy_of(T[:3, :3]))
        self.loop = TeleopLoop(self.operator, self.master, self.slave, (), LoopSettings())
        self._grasped = False
        self._cup_start = float(np.linalg.norm(p.in_base(p.cup_pose())[:2, 3]))
        obs = self._observation()
        return obs, self._info(obs, None)

    def step(
        self, action: np.ndarray
    ) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        if self.loop is None or self.operator is None:
            raise InvalidSetting("call reset() before step()")
        a = np.asarray(action, float).reshape(-1)
        if a.shape != (8,) or not np.isfinite(a).all():
            raise InvalidSetting(f"action must be 8 finite numbers, got {action!r}")
        a = np.clip(a, -1.0, 1.0)
        op = self.operator
        rot = Rotation.from_rotvec(a[3:6] * self.settings.rot_step) * Rotation.from_euler(
            "ZYX", op.rpy[::-1]
        )
        position, rpy = self.master.clamp(
            op.position + a[:3] * self.step_size, rot.as_euler("ZYX")[::-1]
        )
        op.position, op.rpy = position, rpy
        op.gripper, op.coupled = bool(a[6] > 0), bool(a[7] > 0)
        self._grasped = self._grasped or op.gripper
        self.loop.update()
        obs = self._observation()
        failure = self._failure()
        info = self._info(obs, failure)
        reward = float(self.compute_reward(obs["achieved_goal"], obs["desired_goal"], info))
        return obs, reward, failure is not None or info["is_success"], False, info

    def render(self) -> np.ndarray | None:
        """The head camera (H, W, 3) uint8 with render_mode "rgb_array", else None."""
        if self.render_mode != "rgb_array":
            return None
        w, h = self.settings.image
        return self.physics.render(HEAD_CAMERA, w, h)

    def close(self) -> None:
        self.physics.close()

    def compute_reward(
        self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any
    ) -> np.ndarray:
        """Reward of cup positions `achieved_goal` (..., 3) for place positions
        `desired_goal` (..., 3) [m]: the place term (sparse: −1 outside the place
        circle, 0 inside; dense: −distance [m]) plus −`failure_penalty` where the
        step's `info` (a dict, or an array of them) names a failure."""
        d = np.linalg.norm(np.asarray(achieved_goal) - np.asarray(desired_goal), axis=-1)
        if self.settings.reward == "sparse":
            place = -(d > self.scenario.trial.circle_radius).astype(float)
        else:
            place = -d
        if isinstance(info, dict):
            failed = bool(info.get("failure"))
        else:
            failed = np.array([bool(i.get("failure")) for i in np.ravel(info)]).reshape(d.shape)
        return place - self.settings.failure_penalty * failed

    # -- what the operator sees --------------------------------------------------
    def percept(self) -> Percept:
        """What a human operator perceives now: the master, the head camera's
        segmentation (`CameraFrame.rgb` empty, as in `itcm trial`) and the truth."""
        loop = self._running()
        frame = segmentation_frame(self.physics)
        return Percept(loop.time, loop.master_state(), frame, loop.truth())

    # -- internals ---------------------------------------------------------------
    def _running(self) -> TeleopLoop:
        if self.loop is None:
            raise InvalidSetting("call reset() first")
        return self.loop

    def _observation(self) -> dict[str, np.ndarray]:
        loop, op, p = self._running(), self.operator, self.physics
        truth = loop.truth()
        master = loop.master_state()
        obs = {
            "joint_pos": truth.q,
            "joint_vel": p.joint_velocities(),
            "tcp_pose": pose7(truth.T_base_tcp),
            "pen": np.concatenate([op.position, op.rpy]),
            "buttons": np.array([op.coupled, op.gripper], np.int8),
            "pen_force": master.force_m,
            "achieved_goal": truth.T_base_cup[:3, 3].copy(),
            "desired_goal": self.place.copy(),
        }
        if self.image:
            w, h = self.settings.image
            obs["image"] = p.render(HEAD_CAMERA, w, h)
        if self.privileged:
            obs["cup_pose"] = pose7(truth.T_base_cup)
        return obs

    def _failure(self) -> str | None:
        t = self.scenario.trial
        cup = self.physics.in_base(self.physics.cup_pose())
        if math.degrees(math.acos(np.clip(cup[2, 2], -1, 1))) > t.fallen_tilt_deg:
            return "cup fell"
        if np.linalg.norm(cup[:2, 3]) > max(t.reach, self._cup_start + REACH_PUSH):
            return "cup out of reach"
        return None

    def _info(self, obs: dict[str, np.ndarray], failure: str | None) -> dict[str, Any]:
        t = self.scenario.trial
        cup_off = float(np.linalg.norm(obs["achieved_goal"][:2] - obs["desired_goal"][:2]))
        retreat = float(np.linalg.norm(obs["tcp_pose"][:3] - self.place))
        placed = failure is None and (
            self._grasped and not self.operator.gripper and cup_off <= t.circle_radius
        )
        success = placed and retreat >= t.retreat_distance
        info: dict[str, Any] = {
            "is_success": bool(success),
            "placed": bool(placed),
            "failure": failure,
            "time": self._running().time,
            "cup_to_place": cup_off,
            "tcp_to_place": retreat,
        }
        d = float(np.linalg.norm(obs["achieved_goal"] - obs["desired_goal"]))
        place = -float(d > t.circle_radius) if self.settings.reward == "sparse" else -d
        info["reward_terms"] = {
            "place": place,
            "failure": -self.settings.failure_penalty if failure else 0.0,
        }
        return info
