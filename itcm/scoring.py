"""The scores of arm configurations as a map uses them (SPEC §3.3–3.6).

`score_samples` turns configurations into penalised manipulability `w_c = w · P` and
visibility; `normalise` min–max normalises both over a map and averages them. A
recorded map (`itcm.builder`) and a kinematic one (ICM/IHCM) share both.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from itcm.build_settings import BuildSettings
from itcm.robot import TCP_FRAME, TiagoKinematics
from itcm.scores import (
    ViewCone,
    direction_angles,
    joint_limit_penalty,
    manipulability,
    minmax,
    visibility,
)

_SIGN_PROBE = 0.1  # rad: head joint offset used to read the model's sign convention


def head_view_signs(kinematics: TiagoKinematics) -> tuple[float, float]:
    """Whether positive pan / tilt turn the camera's view to larger yaw / pitch.

    Read off the model: the optical frame's z axis is the viewing direction.
    Returns (+1 or −1, +1 or −1).
    """
    rest = kinematics.camera_pose()[:3, 2]
    pan = kinematics.camera_pose(head=np.array([_SIGN_PROBE, 0.0]))[:3, 2]
    tilt = kinematics.camera_pose(head=np.array([0.0, _SIGN_PROBE]))[:3, 2]
    yaw, pitch = direction_angles(np.stack([rest, pan, tilt]), np.zeros(3))
    return (1.0 if yaw[1] > yaw[0] else -1.0, 1.0 if pitch[2] > pitch[0] else -1.0)


def view_cone(kinematics: TiagoKinematics, settings: BuildSettings) -> ViewCone:
    """The visibility bounds of `kinematics`' head with the settings' camera and goal."""
    return ViewCone.from_head(
        kinematics.head_lower,
        kinematics.head_upper,
        math.radians(settings.fov_horizontal_deg),
        math.radians(settings.fov_vertical_deg),
        math.radians(settings.goal_yaw_deg),
        math.radians(settings.goal_pitch_deg),
        head_view_signs(kinematics),
    )


@dataclass(frozen=True, eq=False)
class SampleScores:
    """Raw per-sample scores, each (N,) in [0, 1].

    Attributes:
        w_c: penalised manipulability `w · P`.
        visib: visibility of the TCP from the head camera at rest.
    """

    w_c: np.ndarray
    visib: np.ndarray


def score_samples(
    kinematics: TiagoKinematics,
    q_arm: np.ndarray,
    lift: np.ndarray,
    p_base_tcp: np.ndarray,
    settings: BuildSettings,
) -> SampleScores:
    """Scores of configurations q_arm (N, 7) [rad] at lifts (N,) [m] whose TCP is at
    p_base_tcp (N, 3) [m] in `base_footprint`."""
    J = kinematics.arm_jacobian(q_arm, TCP_FRAME, lift)
    w_c = manipulability(J) * joint_limit_penalty(
        q_arm, kinematics.arm_lower, kinematics.arm_upper, settings.penalty_k
    )
    p_tcp_sh = p_base_tcp - kinematics.shoulder_position(lift)
    p_cam_sh = kinematics.camera_position_shoulder()
    return SampleScores(w_c, visibility(p_tcp_sh, p_cam_sh, view_cone(kinematics, settings)))


def normalise(raw: SampleScores) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(score, manip, visib) (N,) of a map's cells: each part min–max normalised
    over the cells (`itcm.scores.minmax`), score = (manip + visib) / 2."""
    manip, visib = minmax(raw.w_c), minmax(raw.visib)
    return 0.5 * (manip + visib), manip, visib
