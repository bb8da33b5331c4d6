"""The testbed's MuJoCo scene: TIAGo on a planar base, gripper, table, cup, lamp.

World frame = task frame of the pick-and-place task: origin on the floor below the
pick marker, x away from the robot into the table, y to the left, z up. The robot
stands on a planar base (`base_x`, `base_y` [m], `base_yaw` [rad]) whose pose is
`T_world_base_footprint`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import mujoco

from itcm.errors import InvalidSetting
from itcm.robot import (
    ARM_JOINTS,
    CAMERA_FRAME,
    TCP_FRAME,
    TOOL_FRAME,
    RobotSettings,
)
from itcm.transforms import planar_inverse
from sim.robot_spec import tiago_spec

ASSETS = Path(__file__).resolve().parent.parent / "assets"
BASE_JOINTS = ("base_x", "base_y", "base_yaw")
GRIPPER_JOINTS = ("gripper_left_finger_joint", "gripper_right_finger_joint")
GRIPPER_ACTUATOR = "gripper_fingers"
GRIPPER_OPEN, GRIPPER_CLOSED = 0.05, 0.0  # finger openings [m] (assets/gripper.xml's range)
HEAD_CAMERA = "head_camera"


@dataclass(frozen=True)
class TableSettings:
    """Table [m]: top height, width (along y), depth (along x), legs."""

    height: float = 0.37
    width: float = 0.755
    depth: float = 0.50
    top_thickness: float = 0.03
    leg_size: float = 0.04
    wide_leg_width: float = 0.12  # the front-left leg, along y
    front_edge_x: float = -0.10  # front edge in the world (task) frame
    center_y: float = -0.075  # centred between the two markers


@dataclass(frozen=True)
class CupSettings:
    """Cup: 0.09 m high, 0.08 m across, 325 g of which `bottom_mass` in the base."""

    height: float = 0.09
    radius: float = 0.04
    mass: float = 0.325
    bottom_mass: float = 0.2
    bottom_height: float = 0.02


@dataclass(frozen=True)
class CameraSettings:
    """Head RGB camera at `xtion_rgb_optical_frame` (Asus Xtion: 58° × 45°)."""

    fovy_deg: float = 45.0
    width: int = 640
    height: int = 480


@dataclass(frozen=True)
class SceneSettings:
    """Numbers of the scene. Positions in the world (task) frame [m], angles [rad].

    `base_pose` is (x, y, yaw) of `base_footprint` in the world; None means the
    expert's pose of the experiment, where the task frame lies at `expert_task`
    = (0.88 m, 0.20 m, 2.9°) in `base_footprint`.
    """

    table: TableSettings = field(default_factory=TableSettings)
    cup: CupSettings = field(default_factory=CupSettings)
    camera: CameraSettings = field(default_factory=CameraSettings)
    robot: RobotSettings = field(default_factory=RobotSettings)
    pick_xy: tuple[float, float] = (0.0, 0.0)
    place_xy: tuple[float, float] = (0.0, -0.15)
    base_pose: tuple[float, float, float] | None = None
    expert_task: tuple[float, float, float] = (0.88, 0.20, math.radians(2.9))
    base_range: float = 3.0  # |x|, |y| limit of the base on the floor [m]
    lift: float = 0.03  # initial lift [m]; the expert pose is reachable up to ~0.04
    arm_home: tuple[float, ...] = (0.20, -1.34, -0.20, 1.94, -1.57, 1.37, 0.0)
    head: tuple[float, float] | None = None  # (pan, tilt) [rad]; None: look at the pick marker
    lamp_height: float = 1.6
    timestep: float = 0.002
    furniture: bool = True  # table and cup; off for recording the workspace in free space

    def __post_init__(self) -> None:
        if len(self.arm_home) != len(ARM_JOINTS):
            raise InvalidSetting(f"arm_home needs {len(ARM_JOINTS)} values, got {self.arm_home}")
        if self.timestep <= 0:
            raise InvalidSetting(f"timestep must be > 0 s, got {self.timestep}")

    @property
    def initial_base_pose(self) -> tuple[float, float, float]:
        """(x [m], y [m], yaw [rad]) of the base in the world at reset."""
        return self.base_pose or base_pose_from_task(self.expert_task)


def base_pose_from_task(task_in_base: tuple[float, float, float]) -> tuple[float, float, float]:
    """World pose (x, y, yaw) of the base when the task (world) frame is at
    `task_in_base` = (x [m], y [m], yaw [rad]) in `base_footprint`."""
    return planar_inverse(task_in_base)


def check_base_pose(pose: tuple[float, float, float], base_range: float) -> None:
    """Raise `InvalidSetting` unless the base pose is finite and on the floor."""
    x, y, yaw = (float(v) for v in pose)
    if not all(math.isfinite(v) for v in (x, y, yaw)):
        raise InvalidSetting(f"base pose must be finite, got {pose}")
    if abs(x) > base_range or abs(y) > base_range:
        raise InvalidSetting(
            f"base pose ({x:.3f}, {y:.3f}) m is off the floor: |x|, |y| must be ≤ {base_range} m"
        )
    if abs(yaw) > math.pi:
        raise InvalidSetting(f"base yaw {yaw:.3f} rad must lie in [-π, π]")


def _add_planar_base(spec: mujoco.MjSpec) -> None:
    base = spec.body("base_footprint")
    for name, kind, axis in (
        ("base_x", mujoco.mjtJoint.mjJNT_SLIDE, [1, 0, 0]),
        ("base_y", mujoco.mjtJoint.mjJNT_SLIDE, [0, 1, 0]),
        ("base_yaw", mujoco.mjtJoint.mjJNT_HINGE, [0, 0, 1]),
    ):
        j = base.add_joint()
        j.name, j.type, j.axis = name, kind, axis
        j.damping = [200.0, 0.0, 0.0]
        act = spec.add_actuator()
        act.name, act.target, act.trntype = name, name, mujoco.mjtTrn.mjTRN_JOINT
        act.set_to_position(kp=40000.0, kv=4000.0)


def _attach(
    parent: mujoco.MjsBody, asset: str, prefix: str, pos: tuple[float, float, float] = (0, 0, 0)
) -> None:
    """Attach the first body of `assets/<asset>` to `parent`, names prefixed."""
    child = mujoco.MjSpec.from_file(str(ASSETS / asset))
    frame = parent.add_frame()
    frame.pos = list(pos)
    frame.attach_body(child.worldbody.first_body(), prefix, "")


def _attach_room(spec: mujoco.MjSpec) -> None:
    """Attach every element of `assets/scene.xml`'s world body, names prefixed `room_`."""
    room = mujoco.MjSpec.from_file(str(ASSETS / "scene.xml"))
    spec.attach(room, prefix="room_", frame=spec.worldbody.add_frame())


def _size_table(spec: mujoco.MjSpec, t: TableSettings) -> None:
    cx = t.front_edge_x + t.depth / 2
    top_z = t.height - t.top_thickness / 2
    leg_h = (t.height - t.top_thickness) / 2
    hl = t.leg_size / 2
    for name in ("table_top", "table_top_visual"):
        g = spec.geom(name)
        g.pos = [cx, t.center_y, top_z]
        g.size = [t.depth / 2, t.width / 2, t.top_thickness / 2]
    front, back = t.front_edge_x + 0.02 + hl, t.front_edge_x + t.depth - 0.02 - hl
    left, right = t.center_y + t.width / 2 - 0.02, t.center_y - t.width / 2 + 0.02
    wide = t.wide_leg_width / 2
    legs = {
        "table_leg_front_left": ([front, left - wide, leg_h], [hl, wide, leg_h]),
        "table_leg_front_right": ([front, right + hl, leg_h], [hl, hl, leg_h]),
        "table_leg_back_left": ([back, left - hl, leg_h], [hl, hl, leg_h]),
        "table_leg_back_right": ([back, right + hl, leg_h], [hl, hl, leg_h]),
    }
    for name, (pos, size) in legs.items():
        for geom in (spec.geom(name), spec.geom(f"{name}_visual")):
            geom.pos, geom.size = pos, size


def _size_cup(spec: mujoco.MjSpec, c: CupSettings) -> None:
    wall = c.height - c.bottom_height
    spec.geom("cup_bottom").size = [c.radius, c.bottom_height / 2, 0]
    spec.geom("cup_bottom").pos = [0, 0, c.bottom_height / 2]
    spec.geom("cup_bottom").mass = c.bottom_mass
    spec.geom("cup_wall").size = [c.radius, wall / 2, 0]
    spec.geom("cup_wall").pos = [0, 0, c.bottom_height + wall / 2]
    spec.geom("cup_wall").mass = c.mass - c.bottom_mass
    spec.geom("cup_visual").size = [c.radius, c.height / 2, 0]
    spec.geom("cup_visual").pos = [0, 0, c.height / 2]


def _add_head_camera(spec: mujoco.MjSpec, cam: CameraSettings) -> None:
    body = spec.body(CAMERA_FRAME)
    camera = body.add_camera()
    camera.name = HEAD_CAMERA
    # Optical frame: z forward, y down; a MuJoCo camera looks along -z with y up.
    camera.quat = [0.0, 1.0, 0.0, 0.0]
    camera.fovy = cam.fovy_deg
    camera.resolution = [cam.width, cam.height]


def build_spec(settings: SceneSettings | None = None) -> mujoco.MjSpec:
    """The whole scene as an MjSpec (compile it with `.compile()`).

    The TIAGo spec is the root (so its names stay those of the URDF); the room,
    gripper, table and cup are attached with the name prefixes `room_`, `gripper_`,
    `table_` and `cup_`.
    """
    s = settings or SceneSettings()
    if s.cup.bottom_mass >= s.cup.mass:
        raise InvalidSetting(f"cup bottom_mass {s.cup.bottom_mass} must be < mass {s.cup.mass}")
    spec = tiago_spec(s.robot.urdf_path)
    spec.modelname = "itcm_scene"
    spec.option.timestep = s.timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 5.0
    spec.visual.global_.offwidth = max(1280, s.camera.width)
    spec.visual.global_.offheight = max(960, s.camera.height)
    spec.visual.quality.shadowsize = 2048  # lamp shadows; 4096 doubles software-GL frame time
    spec.visual.headlight.ambient = [0.25, 0.25, 0.25]
    spec.visual.headlight.diffuse = [0.35, 0.35, 0.35]
    _add_planar_base(spec)
    _attach(spec.body(TOOL_FRAME), "gripper.xml", "gripper_")
    spec.site(TCP_FRAME).pos = [s.robot.tcp_offset, 0.0, 0.0]
    _add_head_camera(spec, s.camera)
    _attach_room(spec)
    if s.furniture:
        _attach(spec.worldbody, "table.xml", "table_")
        _size_table(spec, s.table)
        _attach(spec.worldbody, "cup.xml", "cup_", (s.pick_xy[0], s.pick_xy[1], s.table.height))
        _size_cup(spec, s.cup)
    for name, xy in (("room_pick_marker", s.pick_xy), ("room_place_marker", s.place_xy)):
        spec.geom(name).pos = [xy[0], xy[1], s.table.height + 0.0005]
    spec.light("room_lamp").pos = [s.pick_xy[0], s.pick_xy[1], s.lamp_height]
    spec.geom("room_lamp_shade").pos = [s.pick_xy[0], s.pick_xy[1], s.lamp_height + 0.05]
    return spec
