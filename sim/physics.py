"""One owner of MjModel/MjData: names resolved once, named quantities out.

Every array handed out is a copy, so callers never hold live simulator buffers.
Kinematic quantities are as of the last `step()` or `forward()`.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from itcm.errors import InvalidSetting, UnknownName
from itcm.robot import ARM_JOINTS, CAMERA_FRAME, HEAD_JOINTS, LIFT_JOINT, TCP_FRAME
from itcm.transforms import rigid_inverse
from sim import gl
from sim.scene import (
    BASE_JOINTS,
    GRIPPER_ACTUATOR,
    GRIPPER_JOINTS,
    GRIPPER_OPEN,
    HEAD_CAMERA,
    SceneSettings,
    build_spec,
    check_base_pose,
)
from sim.view_cull import ViewCull

ROBOT_JOINTS: tuple[str, ...] = (
    *BASE_JOINTS,
    "wheel_left_joint",
    "wheel_right_joint",
    LIFT_JOINT,
    *ARM_JOINTS,
    *HEAD_JOINTS,
    *GRIPPER_JOINTS,
)
"""Joints reported in `/joint_states`, in this order."""


_LAST_ROW = np.array([0.0, 0.0, 0.0, 1.0])


def _pose(xpos: np.ndarray, xmat: np.ndarray) -> np.ndarray:
    T = np.empty((4, 4))
    T[:3, :3] = xmat.reshape(3, 3)
    T[:3, 3] = xpos
    T[3] = _LAST_ROW
    return T


def can_collide(model: mujoco.MjModel) -> bool:
    """Whether any two geoms of different bodies pass MuJoCo's contype/conaffinity
    test, i.e. whether a contact can ever arise.

    Without furniture (the workspace recording) none can: the robot's geoms touch
    table and cup only, never each other or the floor (`sim.robot_spec`). Contact
    detection is then turned off (`Physics`), which leaves the physics as it was but
    skips the collision pipeline's broadphase over the robot's bodies each step.
    """
    ct, ca = model.geom_contype, model.geom_conaffinity
    touch = ((ct[:, None] & ca[None, :]) | (ca[:, None] & ct[None, :])) != 0
    body = model.geom_bodyid
    return bool((touch & (body[:, None] != body[None, :])).any())


class Physics:
    """The compiled scene with named accessors.

    Args:
        settings: scene numbers; defaults to `SceneSettings()`.
    """

    def __init__(self, settings: SceneSettings | None = None) -> None:
        self.settings = settings or SceneSettings()
        self.spec = build_spec(self.settings)
        self.model = self.spec.compile()
        m = self.model
        if not can_collide(m):
            m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
        self.data = mujoco.MjData(m)
        self._joint_names = [m.joint(i).name for i in range(m.njnt)]
        self._actuator_names = [m.actuator(i).name for i in range(m.nu)]
        self._body_names = [m.body(i).name for i in range(m.nbody)]
        self._site_names = [m.site(i).name for i in range(m.nsite)]
        self._body_ids = {n: i for i, n in enumerate(self._body_names)}
        self._site_ids = {n: i for i, n in enumerate(self._site_names)}
        self._base = self._body_ids["base_footprint"]
        self._qadr = {n: int(m.joint(n).qposadr[0]) for n in self._joint_names}
        self._vadr = {n: int(m.joint(n).dofadr[0]) for n in self._joint_names}
        self._act = {n: i for i, n in enumerate(self._actuator_names)}
        self._robot_q = np.array([self._qadr[n] for n in ROBOT_JOINTS])
        self._robot_v = np.array([self._vadr[n] for n in ROBOT_JOINTS])
        self._arm_q = np.array([self._qadr[n] for n in ARM_JOINTS])
        self._arm_act = np.array([self.actuator_id(n.removesuffix("_joint")) for n in ARM_JOINTS])
        self._arm_geoms = self._subtree_geoms(ARM_JOINTS[0].removesuffix("_joint") + "_link")
        self._state_kind = mujoco.mjtState.mjSTATE_INTEGRATION
        self._state_size = mujoco.mj_stateSize(m, self._state_kind)
        self._base_key = b""  # the base pose `_T_base_world` was made for (`in_base`)
        self._T_base_world = np.eye(4)
        self._renderers: dict[tuple[int, int], mujoco.Renderer] = {}  # (height, width)
        self._segmentation: gl.SegmentationRenderer | None = None  # at the camera's size
        self._cull: ViewCull | None = None  # made at the first segmentation frame
        self.reset()

    def _subtree_geoms(self, root: str) -> np.ndarray:
        """(ngeom,) bool: geoms of `root` and every body below it."""
        m = self.model
        inside = np.zeros(m.nbody, bool)
        inside[self.body_id(root)] = True
        for b in range(1, m.nbody):  # parents come before their children
            inside[b] |= inside[m.body_parentid[b]]
        return inside[m.geom_bodyid]

    # -- names -------------------------------------------------------------
    def joint_names(self) -> list[str]:
        return list(self._joint_names)

    def qpos_address(self, joint: str) -> int:
        """qpos index of `joint`; raises `UnknownName` listing the valid joints."""
        try:
            return self._qadr[joint]
        except KeyError:
            raise UnknownName(
                f"unknown joint {joint!r}; valid joints: {self._joint_names}"
            ) from None

    def actuator_id(self, name: str) -> int:
        try:
            return self._act[name]
        except KeyError:
            raise UnknownName(
                f"unknown actuator {name!r}; valid actuators: {self._actuator_names}"
            ) from None

    def body_id(self, name: str) -> int:
        try:
            return self._body_ids[name]
        except KeyError:
            raise UnknownName(f"unknown body {name!r}; valid bodies: {self._body_names}") from None

    # -- state -------------------------------------------------------------
    def reset(
        self, base_pose: tuple[float, float, float] | None = None, lift: float | None = None
    ) -> None:
        """Home state: base at `settings.initial_base_pose`, lift and arm at home, head level,
        gripper open, cup on the pick marker, actuators commanding that state.

        `base_pose` (x [m], y [m], yaw [rad] in the world) and `lift` [m], if given,
        replace those of `settings` from now on: the base is moved on the loaded model
        (the planar base joints), nothing is recompiled.
        """
        if base_pose is not None or lift is not None:
            check_base_pose(base_pose or self.settings.initial_base_pose, self.settings.base_range)
            self.settings = dataclasses.replace(
                self.settings,
                base_pose=self.settings.base_pose if base_pose is None else tuple(base_pose),
                lift=self.settings.lift if lift is None else float(lift),
            )
        s = self.settings
        mujoco.mj_resetData(self.model, self.data)
        self.set_base_pose(s.initial_base_pose)
        self.set_joints({LIFT_JOINT: s.lift, **dict(zip(ARM_JOINTS, s.arm_home, strict=True))})
        self.set_gripper(GRIPPER_OPEN)
        mujoco.mj_forward(self.model, self.data)
        if s.head is None:
            self.look_at(np.array([*s.pick_xy, s.table.height if s.furniture else 0.0]))
        else:
            self.set_joints(dict(zip(HEAD_JOINTS, s.head, strict=True)))
            mujoco.mj_forward(self.model, self.data)

    def look_at(self, p_world: np.ndarray, iterations: int = 4) -> tuple[float, float]:
        """Point the head camera's optical axis at `p_world` [m]; returns (pan, tilt).

        Pan and tilt are corrected from the camera's own pose a few times, since the
        camera sits off both head axes. `head_2_joint` > 0 tilts up (its axis is
        -y of `head_1_link`).
        """
        pan, tilt = (float(self.data.qpos[self._qadr[n]]) for n in HEAD_JOINTS)
        for _ in range(iterations):
            T = self.camera_pose()
            d = np.linalg.solve(T, np.append(p_world, 1.0))[:3]  # target in optical frame
            pan -= math.atan2(d[0], d[2])
            tilt -= math.atan2(d[1], math.hypot(d[0], d[2]))
            self.set_joints({HEAD_JOINTS[0]: pan, HEAD_JOINTS[1]: tilt})
            mujoco.mj_forward(self.model, self.data)
        return pan, tilt

    def set_base_pose(self, pose: tuple[float, float, float]) -> None:
        """Put `base_footprint` at (x [m], y [m], yaw [rad]) in the world; servos hold it."""
        check_base_pose(pose, self.settings.base_range)
        self.set_joints(dict(zip(BASE_JOINTS, pose, strict=True)))

    def set_joints(self, values: dict[str, float]) -> None:
        """Teleport joints to `values` and make their position servos command them."""
        for name, value in values.items():
            value = float(value)
            if not math.isfinite(value):
                raise InvalidSetting(f"joint {name!r}: value {value} is not finite")
            adr = self.qpos_address(name)
            self.data.qpos[adr] = value
            self.data.qvel[self._vadr[name]] = 0.0
            act = self._act.get(name.removesuffix("_joint"))
            if act is not None:
                self.data.ctrl[act] = value

    def set_gripper(self, opening: float, teleport: bool = True) -> None:
        """Command each finger's opening [m] (0 closes); `teleport` also moves them."""
        self.data.ctrl[self.actuator_id(GRIPPER_ACTUATOR)] = opening
        if teleport:
            for name in GRIPPER_JOINTS:
                self.data.qpos[self._qadr[name]] = opening

    def command(self, values: dict[str, float]) -> None:
        """Set position-servo targets by joint name (lift, arm, head, base)."""
        for name, value in values.items():
            self.data.ctrl[self.actuator_id(name.removesuffix("_joint"))] = value

    def command_arm(self, q_arm: np.ndarray) -> None:
        """Servo targets (7,) [rad] of `arm_1_joint` … `arm_7_joint`."""
        self.data.ctrl[self._arm_act] = q_arm

    def get_state(self) -> np.ndarray:
        """The whole integration state as a flat copy (MuJoCo's `mjSTATE_INTEGRATION`:
        time, qpos, qvel, actuator and warm-start state, controls, applied forces):
        `set_state` of it continues exactly as this simulation would."""
        state = np.empty(self._state_size)
        mujoco.mj_getState(self.model, self.data, state, self._state_kind)
        return state

    def set_state(self, state: np.ndarray) -> None:
        """Restore a `get_state` snapshot (and recompute the kinematics)."""
        state = np.asarray(state, float)
        if state.shape != (self._state_size,):
            raise InvalidSetting(
                f"physics state must have shape ({self._state_size},), got {state.shape}"
            )
        mujoco.mj_setState(self.model, self.data, state, self._state_kind)
        mujoco.mj_forward(self.model, self.data)

    def step(self, n: int = 1) -> None:
        mujoco.mj_step(self.model, self.data, nstep=n)

    def forward(self) -> None:
        mujoco.mj_forward(self.model, self.data)

    @property
    def time(self) -> float:
        return float(self.data.time)

    # -- named quantities (copies) -----------------------------------------
    def joint_positions(self, names: tuple[str, ...] = ROBOT_JOINTS) -> np.ndarray:
        if names is ROBOT_JOINTS:
            return self.data.qpos[self._robot_q].copy()
        return np.array([self.data.qpos[self.qpos_address(n)] for n in names])

    def joint_velocities(self) -> np.ndarray:
        """Velocities of `ROBOT_JOINTS` [rad/s or m/s]."""
        return self.data.qvel[self._robot_v].copy()

    def arm_positions(self) -> np.ndarray:
        return self.data.qpos[self._arm_q].copy()

    def body_pose(self, name: str) -> np.ndarray:
        """`T_world_body` (4, 4) [m]."""
        b = self.body_id(name)
        return _pose(self.data.xpos[b], self.data.xmat[b])

    def site_pose(self, name: str) -> np.ndarray:
        i = self._site_ids.get(name)
        if i is None:
            raise UnknownName(f"unknown site {name!r}; valid sites: {self._site_names}")
        return _pose(self.data.site_xpos[i], self.data.site_xmat[i])

    def tcp_pose(self) -> np.ndarray:
        """`T_world_tcp` (4, 4) of `gripper_grasp_link`."""
        return self.site_pose(TCP_FRAME)

    def base_pose(self) -> np.ndarray:
        """`T_world_base` (4, 4) of `base_footprint`."""
        return self.body_pose("base_footprint")

    def in_base(self, T_world_x: np.ndarray) -> np.ndarray:
        """Express a world pose (4, 4) in `base_footprint`: `T_base_x` (4, 4).

        `T_base_world` is kept while the base's pose stays the same bit for bit (a
        control period's sinks ask for several poses in the base)."""
        b = self._base
        key = self.data.xpos[b].tobytes() + self.data.xmat[b].tobytes()
        if key != self._base_key:
            self._base_key = key
            self._T_base_world = rigid_inverse(_pose(self.data.xpos[b], self.data.xmat[b]))
        return self._T_base_world @ np.asarray(T_world_x, float)

    def cup_pose(self) -> np.ndarray:
        return self.body_pose("cup_link")

    def camera_pose(self) -> np.ndarray:
        """`T_world_optical` (4, 4) of `xtion_rgb_optical_frame` (z forward, y down)."""
        return self.body_pose(CAMERA_FRAME)

    def arm_contact_force(self) -> np.ndarray:
        """(3,) total contact force [N] in the world on the arm and gripper (the bodies from
        `arm_1_link` on) from everything else (table, cup, the robot's own body); forces
        only, no torques. From MuJoCo's `mj_contactForce` of each such contact."""
        d, n = self.data, self.data.ncon
        total = np.zeros(3)
        if n == 0:
            return total
        geoms = d.contact.geom[:n]
        on = self._arm_geoms[geoms]
        f = np.zeros(6)
        for i in np.flatnonzero(on[:, 0] ^ on[:, 1]):
            mujoco.mj_contactForce(self.model, d, int(i), f)
            # contact frame rows: normal (geom1 → geom2), two tangents; f: geom1 on geom2
            f_world = d.contact.frame[i].reshape(3, 3).T @ f[:3]
            total += f_world if on[i, 1] else -f_world
        return total

    # -- rendering -----------------------------------------------------------
    def _renderer(self, size: tuple[int, int]) -> mujoco.Renderer:
        renderer = self._renderers.get(size)
        if renderer is None:
            renderer = self._renderers[size] = gl.renderer(self.model, *size)
        return renderer

    def render(
        self,
        camera: str | mujoco.MjvCamera = HEAD_CAMERA,
        width: int | None = None,
        height: int | None = None,
    ) -> np.ndarray:
        """RGB image (height, width, 3) uint8 from a named or free camera (offscreen)."""
        cam = self.settings.camera
        renderer = self._renderer((height or cam.height, width or cam.width))
        renderer.update_scene(self.data, camera)
        return renderer.render().copy()

    def render_segmentation(self, camera: str | mujoco.MjvCamera = HEAD_CAMERA) -> np.ndarray:
        """(H, W, 2) int32 per pixel: (object id, `mjtObj` type) of what is seen, -1 for
        nothing; the camera's resolution of `settings.camera`.

        Geoms wholly outside the camera's view are left out of the frame first
        (`sim.view_cull`): the same pixels, at a fraction of the software-GL cost of
        the robot's meshes."""
        cam = self.settings.camera
        if self._segmentation is None:
            self._segmentation = gl.segmentation_renderer(self.model, cam.height, cam.width)
        if self._cull is None:
            self._cull = ViewCull(self.model)
        renderer = self._segmentation
        renderer.update_scene(self.data, camera)
        self._cull(renderer.scene, self.data, cam.width / cam.height)
        return renderer.render()

    def close(self) -> None:
        for r in self._renderers.values():
            r.close()
        self._renderers.clear()
        if self._segmentation is not None:
            self._segmentation.close()
            self._segmentation = None
