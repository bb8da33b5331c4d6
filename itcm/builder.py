"""Build an ITCM from recorded arm configurations (SPEC §3).

Pipeline, vectorised over the N samples (no Python loop over samples):

1. validate: shapes, finite values, joint limits (`InvalidRecording` otherwise);
2. FK `T_base_tcp` (N, 4, 4) with each sample's lift;
3. keep samples whose TCP height is within ± step/2 of `reference_height`;
4. invert: `T_tcp_base = T_base_tcp⁻¹`, the base pose seen from the TCP;
5. discretise with the map's grid and keep, per cell, the sample nearest the
   cell centre (`cell_closeness`, `select_nearest`);
6. score the kept samples: penalised manipulability `w_c = w · P` and visibility,
   each min–max normalised over the map, `score = (manip + visib) / 2`.

The scores are computed only for the samples that step 5 keeps: a sample's scores
do not depend on the others and the normalisation runs over the kept cells, so
this gives the same map as scoring every sample first, for a fraction of the
singular value decompositions.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from itcm.errors import InvalidRecording, InvalidSetting
from itcm.grid import Grid
from itcm.map import ItcmMap, MapMeta
from itcm.robot import ARM_JOINTS, LIFT_JOINT, TCP_FRAME, TiagoKinematics
from itcm.scores import (
    ViewCone,
    direction_angles,
    joint_limit_penalty,
    manipulability,
    minmax,
    visibility,
)

_SIGN_PROBE = 0.1  # rad: head joint offset used to read the model's sign convention


@dataclass(frozen=True)
class BuildSettings:
    """Settings of the map generation; a scenario's `[build]` table.

    Attributes:
        reference_height: task height [m] of the TCP in `base_footprint`.
        grid: cell sizes (`step` [m], `rot_step` [rad]). Its `z_origin` is set by
            the builder to −reference_height, so that the base's z in the TCP frame
            of a TCP at the reference height is the centre of layer 0; leave it 0.
        penalty_k: gain k of Tsai's joint-limit penalty.
        fov_horizontal_deg, fov_vertical_deg: full field of view [deg] of the head
            camera (the Xtion: 58 × 45).
        goal_yaw_deg, goal_pitch_deg: camera→TCP direction [deg] that scores the
            best visibility (geometric; pitch < 0 below the horizontal).
        check_limits: refuse samples outside the joint limits.
        limit_tolerance: how far [rad, or m for the lift] a sample may lie beyond a
            limit before it is refused.
    """

    reference_height: float = 0.41
    grid: Grid = field(default_factory=Grid)
    penalty_k: float = 1e6
    fov_horizontal_deg: float = 58.0
    fov_vertical_deg: float = 45.0
    goal_yaw_deg: float = 0.0
    goal_pitch_deg: float = -45.0
    check_limits: bool = True
    limit_tolerance: float = 1e-3

    def __post_init__(self) -> None:
        if not math.isfinite(self.reference_height):
            raise InvalidSetting(
                f"build.reference_height must be finite, got {self.reference_height}"
            )
        if self.grid.z_origin not in (0.0, -self.reference_height):
            raise InvalidSetting(
                f"build.grid.z_origin is set by the builder to −reference_height "
                f"({-self.reference_height} m); got {self.grid.z_origin}"
            )
        if not self.penalty_k > 0:
            raise InvalidSetting(f"build.penalty_k must be > 0, got {self.penalty_k}")
        for name in ("fov_horizontal_deg", "fov_vertical_deg"):
            value = getattr(self, name)
            if not 0 < value < 360:
                raise InvalidSetting(f"build.{name} must be in (0, 360) deg, got {value}")
        if not self.limit_tolerance >= 0:
            raise InvalidSetting(f"build.limit_tolerance must be ≥ 0, got {self.limit_tolerance}")

    def map_grid(self) -> Grid:
        """The grid of the map: `grid` with layer 0 at z = −reference_height."""
        return dataclasses.replace(self.grid, z_origin=-self.reference_height)

    def as_dict(self) -> dict[str, Any]:
        """Plain JSON-safe dict of the settings (the form a map file stores)."""
        return json.loads(json.dumps(dataclasses.asdict(self)))


def rigid_inverse(T: np.ndarray) -> np.ndarray:
    """Inverses (N, 4, 4) of rigid transforms T (N, 4, 4): [Rᵀ, −Rᵀp]."""
    T = np.asarray(T, float)
    R_t = np.swapaxes(T[..., :3, :3], -1, -2)
    inv = np.zeros_like(T)
    inv[..., :3, :3] = R_t
    inv[..., :3, 3] = -np.einsum("...ij,...j->...i", R_t, T[..., :3, 3])
    inv[..., 3, 3] = 1.0
    return inv


def geodesic_angle(R_a: np.ndarray, R_b: np.ndarray) -> np.ndarray:
    """Angles (N,) [rad] in [0, π] of the rotations R_aᵀ R_b, for R_a, R_b (N, 3, 3).

    Uses atan2(|sin θ|·2, 2·cos θ) from the skew and trace parts of R_aᵀ R_b, which
    stays accurate near 0, unlike arccos of the trace.
    """
    R = np.einsum("nji,njk->nik", R_a, R_b)
    trace = np.trace(R, axis1=1, axis2=2)
    skew = np.stack(
        [R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], axis=1
    )
    return np.arctan2(np.linalg.norm(skew, axis=1), trace - 1.0)


def cell_offsets(grid: Grid, cells: np.ndarray, T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """How far poses T (N, 4, 4) lie from the centres of their cells (N, 6).

    Returns:
        (N, 3) position offsets p − p_centre [m] and (N,) geodesic angles [rad]
        between the pose's rotation and the centre's.
    """
    centres = grid.centres(cells)
    dp = T[:, :3, 3] - centres[:, :3, 3]
    return dp, geodesic_angle(centres[:, :3, :3], T[:, :3, :3])


def cell_closeness(grid: Grid, cells: np.ndarray, T: np.ndarray) -> np.ndarray:
    """Closeness (N,) in [0, 1] of poses T (N, 4, 4) to the centres of their cells (N, 6).

    `(1 − d_t)(1 − d_r)` with the translational distance d_t normalised by the
    cell's half-diagonal √3·step/2 and the rotational distance d_r (geodesic
    angle) by √3·rot_step/2, each clipped to [0, 1] (near pitch ±π/2 the angle
    can exceed that bound). The SPEC multiplies the two normalised distances; a
    product of the distances themselves would be 0, the best, for any sample
    with one exact component (e.g. the orientation of the centre, anywhere in
    the cell), so the product is taken of the closenesses, where a sample must
    be near in both to win.
    """
    return closeness_from_offsets(grid, *cell_offsets(grid, cells, T))


def closeness_from_offsets(grid: Grid, dp: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """`cell_closeness` from the offsets (N, 3) [m] and angles (N,) of `cell_offsets`."""
    d_t = np.minimum(np.linalg.norm(dp, axis=1) / (math.sqrt(3) * grid.step / 2), 1.0)
    d_r = np.minimum(angle / (math.sqrt(3) * grid.rot_step / 2), 1.0)
    return (1.0 - d_t) * (1.0 - d_r)


def select_nearest(keys: np.ndarray, closeness: np.ndarray) -> np.ndarray:
    """Per distinct key, the index of the sample with the highest closeness.

    Args:
        keys: (N,) int64 cell keys (`Grid.keys`).
        closeness: (N,) larger is nearer.

    Returns:
        (M,) sample indices, one per distinct key, in increasing key order; ties go
        to the earliest sample.
    """
    keys = np.asarray(keys, np.int64)
    n = keys.shape[0]
    order = np.lexsort((np.arange(n), -np.asarray(closeness, float), keys))
    sorted_keys = keys[order]
    first = np.ones(n, bool)
    first[1:] = sorted_keys[1:] != sorted_keys[:-1]
    return order[first]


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


def _first_bad(bad: np.ndarray) -> tuple[int, int]:
    i, j = np.argwhere(bad)[0]
    return int(i), int(j)


def validate_samples(
    q_arm: np.ndarray,
    lift: np.ndarray | float,
    kinematics: TiagoKinematics,
    settings: BuildSettings,
) -> tuple[np.ndarray, np.ndarray]:
    """Check recorded samples; return them as float arrays (N, 7) and (N,).

    Raises:
        InvalidRecording: wrong shapes, no samples, a non-finite value (naming the
            joint and the sample index) or, if `settings.check_limits`, a value
            beyond a joint limit by more than `settings.limit_tolerance` (naming
            the joint, sample index, value and limits).
    """
    q_arm = np.asarray(q_arm, float)
    if q_arm.ndim != 2 or q_arm.shape[1] != len(ARM_JOINTS):
        raise InvalidRecording(f"arm samples must be (N, {len(ARM_JOINTS)}), got {q_arm.shape}")
    n = q_arm.shape[0]
    if n == 0:
        raise InvalidRecording("the recording holds no samples")
    lift = np.asarray(lift, float)
    if lift.ndim == 0:
        lift = np.full(n, float(lift))
    if lift.shape != (n,):
        raise InvalidRecording(f"lift samples must be ({n},) like the arm's, got {lift.shape}")
    values = np.concatenate([q_arm, lift[:, None]], axis=1)
    names = (*ARM_JOINTS, LIFT_JOINT)
    bad = ~np.isfinite(values)
    if bad.any():
        i, j = _first_bad(bad)
        raise InvalidRecording(
            f"{names[j]} is {values[i, j]} at sample {i} "
            f"({int(bad.sum())} non-finite values in {n} samples)"
        )
    if settings.check_limits:
        lower = np.append(kinematics.arm_lower, kinematics.lift_limits[0])
        upper = np.append(kinematics.arm_upper, kinematics.lift_limits[1])
        tol = settings.limit_tolerance
        bad = (values < lower - tol) | (values > upper + tol)
        if bad.any():
            i, j = _first_bad(bad)
            raise InvalidRecording(
                f"{names[j]} = {values[i, j]:.6g} at sample {i} is outside its limits "
                f"[{lower[j]:.6g}, {upper[j]:.6g}] (tolerance {tol:g}; "
                f"{int(bad.any(axis=1).sum())} of {n} samples out of limits)"
            )
    return q_arm, lift


def build_map(
    q_arm: np.ndarray,
    lift: np.ndarray | float,
    kinematics: TiagoKinematics,
    settings: BuildSettings | None = None,
    sources: Sequence[str] = (),
) -> ItcmMap:
    """Build the ITCM of recorded arm configurations.

    Args:
        q_arm: (N, 7) arm joint values [rad] in `ARM_JOINTS` order.
        lift: (N,) `torso_lift_joint` values [m] (or one value for all).
        kinematics: the robot the samples were recorded on.
        settings: build settings (defaults: SPEC §3).
        sources: names of the recordings, kept in the map's metadata.

    Returns:
        The map on `settings.map_grid()`: per cell the pose `T_tcp_base` of the kept
        sample and its scores; `meta.centre_error` holds the mean |offset| per axis
        [m] of the kept samples from their cell centres, `meta.centre_angle` the
        mean rotational offset [rad].

    Raises:
        InvalidRecording: see `validate_samples`; or no sample in the height band
            (the message gives the band and the observed TCP height range).
    """
    settings = settings or BuildSettings()
    q_arm, lift = validate_samples(q_arm, lift, kinematics, settings)
    n = q_arm.shape[0]
    grid = settings.map_grid()

    T_base_tcp = kinematics.fk(TCP_FRAME, q_arm, lift)
    z = T_base_tcp[:, 2, 3]
    half = grid.step / 2
    in_band = np.abs(z - settings.reference_height) <= half
    if not in_band.any():
        raise InvalidRecording(
            f"no sample has its TCP within {settings.reference_height:g} ± {half:g} m; "
            f"the TCP heights of the {n} samples span [{z.min():.4f}, {z.max():.4f}] m"
        )
    q_band, lift_band, T_band = q_arm[in_band], lift[in_band], T_base_tcp[in_band]
    T_tcp_base = rigid_inverse(T_band)

    cells = grid.cells(T_tcp_base)
    dp, angle = cell_offsets(grid, cells, T_tcp_base)
    kept = select_nearest(Grid.keys(cells), closeness_from_offsets(grid, dp, angle))
    q_kept, lift_kept = q_band[kept], lift_band[kept]
    T_kept, cells_kept = T_tcp_base[kept], cells[kept]

    J = kinematics.arm_jacobian(q_kept, TCP_FRAME, lift_kept)
    w_c = manipulability(J) * joint_limit_penalty(
        q_kept, kinematics.arm_lower, kinematics.arm_upper, settings.penalty_k
    )
    p_tcp_sh = T_band[kept, :3, 3] - kinematics.shoulder_position(lift_kept)
    p_cam_sh = kinematics.camera_position_shoulder()
    visib = visibility(p_tcp_sh, p_cam_sh, view_cone(kinematics, settings))
    manip_n, visib_n = minmax(w_c), minmax(visib)

    meta = MapMeta(
        reference_height=settings.reference_height,
        lift=float(np.median(lift_band)),
        robot_hash=kinematics.model_hash,
        sources=tuple(str(s) for s in sources),
        n_samples=n,
        n_kept=int(in_band.sum()),
        kind="itcm",
        settings=settings.as_dict(),
        centre_error=tuple(float(e) for e in np.abs(dp[kept]).mean(axis=0)),
        centre_angle=float(angle[kept].mean()),
    )
    return ItcmMap(
        grid=grid,
        cells=cells_kept,
        score=0.5 * (manip_n + visib_n),
        manip=manip_n,
        visib=visib_n,
        T_tcp_base=T_kept,
        meta=meta,
    )
