"""The TIAGo as an MjSpec, compiled at run time from example-robot-data's URDF.

MuJoCo reads the URDF after three edits made here, all forced by the package's
files (SPEC.md §1): the Collada collision meshes are dropped (MuJoCo reads STL,
not `.dae`), `package://` paths are resolved to the installed package, and the
compiler keeps visuals and static bodies (`fusestatic` off, so every named frame
survives). The antennas' inertia tensors are not positive definite and are
replaced by a tiny diagonal one. The STL visuals become visual-only geoms, and
each gets a collision twin in its own group (menagerie style: collision geoms
apart from visual ones), collided as the mesh's convex hull.
"""

from __future__ import annotations

import re
from pathlib import Path

import mujoco
import numpy as np

from itcm.errors import InvalidSetting
from itcm.robot import ARM_JOINTS, HEAD_JOINTS, LIFT_JOINT, example_robot_data_dir

VISUAL_GROUP = 2
COLLISION_GROUP = 3
ROBOT_CONTYPE = 1  # robot geoms touch objects (table, cup) but not each other or the floor
_MUJOCO_TAG = (
    '<mujoco><compiler discardvisual="false" fusestatic="false" strippath="false" '
    'balanceinertia="true" angle="radian"/></mujoco>'
)


def urdf_for_mujoco(urdf: Path) -> str:
    """URDF text that MuJoCo compiles: no `.dae` meshes, absolute mesh paths."""
    text = urdf.read_text()
    text = re.sub(r"<collision>.*?</collision>", "", text, flags=re.S)
    text = re.sub(r"<visual>(?:(?!</visual>).)*?\.dae\".*?</visual>", "", text, flags=re.S)
    text = text.replace("package://example-robot-data/", f"{example_robot_data_dir()}/")
    text, n = re.subn(r"(<robot\b[^>]*>)", r"\1" + _MUJOCO_TAG, text, count=1)
    if n != 1:
        raise InvalidSetting(f"{urdf}: no <robot> element")
    return text


def _fix_inertias(spec: mujoco.MjSpec) -> None:
    """Replace full inertia tensors that are not positive definite (the antennas)."""
    for body in spec.bodies:
        fi = np.asarray(body.fullinertia, float)
        if np.isnan(fi[0]):
            continue
        inertia = np.array([[fi[0], fi[3], fi[4]], [fi[3], fi[1], fi[5]], [fi[4], fi[5], fi[2]]])
        if np.linalg.eigvalsh(inertia).min() <= 0.0:
            body.fullinertia = [np.nan] * 6
            body.inertia = [1e-9, 1e-9, 1e-9]


def _split_visual_collision(spec: mujoco.MjSpec) -> None:
    """URDF geoms become visual only; each STL visual gets a collision twin, which
    MuJoCo collides as the mesh's convex hull (boxes fitted to these meshes swell
    into each other: the folded arm would start inside the torso's box)."""
    for geom in list(spec.geoms):
        geom.contype = 0
        geom.conaffinity = 0
        geom.group = VISUAL_GROUP
        geom.density = 0.0
        if geom.type != mujoco.mjtGeom.mjGEOM_MESH:
            continue
        body = geom.parent
        hull = body.add_geom()
        hull.name = f"{body.name}_collision"
        hull.type = mujoco.mjtGeom.mjGEOM_MESH
        hull.meshname = geom.meshname
        hull.pos = geom.pos
        hull.quat = geom.quat
        hull.group = COLLISION_GROUP
        hull.contype = ROBOT_CONTYPE
        hull.conaffinity = 0
        hull.density = 0.0
        hull.rgba = [0.3, 0.6, 0.9, 0.4]


def _add_position_actuator(
    spec: mujoco.MjSpec, joint: str, kp: float, kv: float, forcerange: float
) -> None:
    j = spec.joint(joint)
    act = spec.add_actuator()
    act.name = joint.removesuffix("_joint")
    act.target = joint
    act.trntype = mujoco.mjtTrn.mjTRN_JOINT
    act.set_to_position(kp=kp, kv=kv)
    act.ctrlrange = j.range
    act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
    act.forcerange = [-forcerange, forcerange]
    act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE


# Position-servo gains [N/m or N m/rad], damping [N s/m or N m s/rad] and force limits
# (URDF efforts, the lift's raised to carry the upper body): stiff enough for
# millimetre tracking at 2 ms steps with gravity compensated.
SERVO_GAINS: dict[str, tuple[float, float, float]] = {
    LIFT_JOINT: (20000.0, 2000.0, 2000.0),
    "arm_1_joint": (2000.0, 100.0, 39.0),
    "arm_2_joint": (2000.0, 100.0, 39.0),
    "arm_3_joint": (500.0, 25.0, 17.86),
    "arm_4_joint": (500.0, 25.0, 17.86),
    "arm_5_joint": (150.0, 6.0, 3.0),
    "arm_6_joint": (150.0, 6.0, 6.6),
    "arm_7_joint": (150.0, 6.0, 6.6),
    "head_1_joint": (60.0, 3.0, 5.197),
    "head_2_joint": (60.0, 3.0, 2.77),
}
JOINT_ARMATURE = 0.05  # [kg m²] reflected rotor inertia; the URDF gives none


def tiago_spec(urdf: Path, actuated: bool = True) -> mujoco.MjSpec:
    """MjSpec of the TIAGo rooted at `base_footprint`, position servos on lift/arm/head.

    Robot bodies are gravity compensated (as the real robot's controllers do).
    """
    spec = mujoco.MjSpec.from_string(urdf_for_mujoco(urdf))
    spec.modelname = "tiago"
    _fix_inertias(spec)
    _split_visual_collision(spec)
    for body in spec.bodies:
        body.gravcomp = 1.0
    for name in (LIFT_JOINT, *ARM_JOINTS, *HEAD_JOINTS):
        spec.joint(name).armature = JOINT_ARMATURE
    for name in ("wheel_left_joint", "wheel_right_joint"):
        spec.joint(name).damping = [1.0, 0.0, 0.0]
    if actuated:
        for name, (kp, kv, fmax) in SERVO_GAINS.items():
            _add_position_actuator(spec, name, kp, kv, fmax)
    return spec
