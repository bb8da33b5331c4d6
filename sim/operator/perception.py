"""Perception: where the gripper, the cup and the markers are, judged from the head camera.

Model: an object is seen where its pixels are (MuJoCo's segmentation by geom id);
what is hidden is not known, and an object that touches the robot's outline in
the image (partly hidden behind it) is seen but not measured. The direction of
the viewing ray to an object is the centroid of its visible pixels, read with an
angular spread `across_sd` (visual acuity on a screen); its distance along the
ray comes from its apparent size for an object of known shape (the cup: an
upright cylinder, depth = f·sqrt(area / pixels)), and for the gripper, whose
outline changes with its pose, from where the operator expects it along that ray
(its pen through the master's known static mapping); either is read with a
relative spread `along_sd` (monocular depth is judged far worse than position
across the ray, OPERATOR-MODELS.md). When the gripper's shadow on the table is
visible (not hidden by the arm) the operator judges the gripper's height and
depth from it, and its along-ray spread shrinks by `shadow_gain`.

Frames: estimates are in `base_footprint` (the operator knows the robot's own
camera pose from its head, `CameraFrame.T_base_cam`); the optical frame is z
forward, y down, x right.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from itcm.errors import InvalidSetting
from itcm.transforms import cross, norm
from sim.teleop import CameraFrame

GEOM = 5
"""`mujoco.mjtObj.mjOBJ_GEOM`: the object type of a geom in the segmentation."""


@dataclass(frozen=True)
class PerceptionSettings:
    """The perception model's parameters (a scenario's `[operator.perception]`).

    Attributes:
        across_sd: angular spread across the viewing ray [rad] (1°: pointing at a
            spot of a screen image; our guess).
        along_sd: relative spread of the distance along the ray (4 % of the
            distance without a depth cue, against 1.75 % across; our guess after
            OPERATOR-MODELS.md's "depth is judged far worse").
        shared_depth: fraction of the along-ray misjudgement's variance shared by all
            objects of one look (0.8: our guess; the depth of nearby objects is
            judged better relative to each other than absolutely).
        shadow_gain: factor on `along_sd` when the gripper's shadow is seen (0.5: our
            guess; the thesis' operators judged depth from the shadow).
        rejudge: the operator keeps one look's misjudgement while its gripper stays
            within this distance [m] of where it was judged, and judges afresh beyond
            (0.05: our guess, about the cup's size; a misjudged depth is a bias of the
            view of a place, not a fresh error at every glance; drawn afresh at every
            correction the gripper's belief jumped by the along-ray spread, ~4 cm, at
            each fine move and enclosing the cup stalled in 4 of 20 Expert trials).
        shared_across: the same for the across-ray misjudgement (0.8: our guess, as
            `shared_depth`; two objects side by side in one image are placed against
            each other far better than either is located: a finger beside the cup,
            the cup on the marker; independent, the 1.9-cm spread of each at 1.1 m
            put the fingers on the cup's side, pushing it off, and left the cup
            outside the circle in 4 of 20 Expert trials).
        min_pixels: fewer visible pixels than this and an object counts as unseen.
        shadow_window: half-width [px] of the patch looked at for the shadow.
    """

    across_sd: float = 0.0175
    along_sd: float = 0.04
    shared_depth: float = 0.8
    shadow_gain: float = 0.5
    rejudge: float = 0.05
    shared_across: float = 0.8
    min_pixels: int = 12
    shadow_window: int = 2

    def __post_init__(self) -> None:
        if (
            self.across_sd < 0
            or self.along_sd < 0
            or not 0 < self.shadow_gain <= 1
            or not 0 <= self.shared_depth <= 1
            or not 0 <= self.shared_across <= 1
        ):
            raise InvalidSetting(
                f"perception spreads must be ≥ 0, shadow_gain in (0, 1], shared_depth and "
                f"shared_across in [0, 1]: {self}"
            )


@dataclass(frozen=True)
class SeenObject:
    """What the operator makes of one object in an image.

    Attributes:
        geoms: geom ids that make up the object in the segmentation.
        cylinder: (radius, height) [m] of an upright cylinder (the cup), whose seen
            area tells its distance; None: the distance comes from an expectation.
    """

    geoms: tuple[int, ...]
    cylinder: tuple[float, float] | None = None


def cylinder_area(radius: float, height: float, ray_base: np.ndarray) -> float:
    """Metric area [m²] an upright cylinder shows toward a unit viewing ray (3,) in
    `base_footprint`: its side's silhouette plus its foreshortened top."""
    down = abs(float(ray_base[2]))
    return 2 * radius * height * np.sqrt(max(0.0, 1 - down**2)) + np.pi * radius**2 * down


@dataclass(frozen=True)
class Estimate:
    """An estimated position with its model spread.

    Attributes:
        position: (3,) in `base_footprint` [m].
        ray: (3,) unit viewing ray from the camera in `base_footprint`.
        along_sd: model spread along the ray [m]; across_sd: across it [m].
        shadow: the gripper's shadow was seen (only for the gripper).
    """

    position: np.ndarray
    ray: np.ndarray
    along_sd: float
    across_sd: float
    shadow: bool = False


def shows(ids: np.ndarray, geoms: np.ndarray) -> np.ndarray:
    """`np.isin(ids, geoms)`: which of the segmentation's object ids `ids` (≥ −1, any
    shape) are among `geoms` (≥ 0), by a lookup table (a 240 × 180 image against the
    robot's ~60 geoms: 60 µs against `np.isin`'s 700 µs). The table's last entry, never
    a member, is where an id of −1 (nothing seen) looks."""
    table = np.zeros(max(int(ids.max(initial=-1)), int(geoms.max(initial=-1))) + 2, bool)
    table[geoms] = True
    return np.take(table, ids)


def pixels_of(segmentation: np.ndarray, geoms: np.ndarray) -> np.ndarray:
    """(H, W) bool: the pixels of a segmentation (H, W, 2) that show one of the geoms
    `geoms` (≥ 0): `shows(ids, geoms) & (types == GEOM)`. For a single geom of a
    C-contiguous int32 frame, one comparison of each pixel's (id, type) pair read as
    one 8-byte item (25 µs against 95 for a 240 × 180 frame)."""
    if len(geoms) == 1 and segmentation.dtype == np.int32 and segmentation.flags.c_contiguous:
        key = np.array([geoms[0], GEOM], np.int32).view(np.int64)[0]
        return segmentation.view(np.int64)[..., 0] == key
    return shows(segmentation[..., 0], geoms) & (segmentation[..., 1] == GEOM)


def box_of(mask: np.ndarray, margin: int = 0) -> tuple[slice, slice] | None:
    """The rows and columns (slices) of the smallest box holding every pixel of `mask`
    (H, W), grown by `margin` pixels on each side within the image; None for an empty
    mask."""
    rows = np.flatnonzero(mask.any(axis=1))
    if len(rows) == 0:
        return None
    cols = np.flatnonzero(mask[rows[0] : rows[-1] + 1].any(axis=0))
    return (
        slice(max(int(rows[0]) - margin, 0), int(rows[-1]) + 1 + margin),
        slice(max(int(cols[0]) - margin, 0), int(cols[-1]) + 1 + margin),
    )


def pixel_coordinates(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """`np.nonzero(mask)` of a (H, W) bool mask, the same arrays: rows and columns (n,)
    of its pixels in row-major order, searched in the mask's box only (an object
    covers a few hundred of a frame's 43,200 pixels: 100 → 20 µs)."""
    box = box_of(mask)
    if box is None:
        return np.nonzero(mask)
    rows, cols = np.nonzero(mask[box])
    rows += box[0].start
    cols += box[1].start
    return rows, cols


def focal_px(frame: CameraFrame) -> float:
    """Focal length [px] from the vertical field of view and the image height."""
    return frame.segmentation.shape[0] / 2 / np.tan(frame.fovy / 2)


def pixel_rays(frame: CameraFrame, uv: np.ndarray) -> np.ndarray:
    """Unit rays (N, 3) in the optical frame through pixel centres `uv` (N, 2) (column, row)."""
    h, w = frame.segmentation.shape[:2]
    f = focal_px(frame)
    d = np.column_stack(
        [(uv[:, 0] + 0.5 - w / 2) / f, (uv[:, 1] + 0.5 - h / 2) / f, np.ones(len(uv))]
    )
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def project(frame: CameraFrame, p_base: np.ndarray) -> np.ndarray | None:
    """Pixel (column, row) of a point (3,) in `base_footprint`, or None behind the camera."""
    p = np.linalg.solve(frame.T_base_cam, np.append(p_base, 1.0))[:3]
    if p[2] <= 1e-6:
        return None
    h, w = frame.segmentation.shape[:2]
    f = focal_px(frame)
    return np.array([f * p[0] / p[2] + w / 2 - 0.5, f * p[1] / p[2] + h / 2 - 0.5])


class Perception:
    """Estimates object positions from head-camera frames, with the model's noise.

    Args:
        settings: the model's spreads.
        objects: name → `SeenObject` (which geoms, what size).
        table_geoms: geom ids of the table top (where a shadow can be seen).
        robot_geoms: geom ids of the robot (what can hide the cup).
        rng: the operator's random generator.
    """

    def __init__(
        self,
        settings: PerceptionSettings,
        objects: dict[str, SeenObject],
        table_geoms: tuple[int, ...],
        robot_geoms: tuple[int, ...],
        rng: np.random.Generator,
    ) -> None:
        self.settings = settings
        self.objects = objects
        self.geoms = {name: np.asarray(obj.geoms, int) for name, obj in objects.items()}
        self.table_geoms = np.asarray(table_geoms, int)
        self.robot_geoms = np.asarray(robot_geoms, int)
        self.rng = rng

    def judgement(self, n: int) -> np.ndarray:
        """Standard normal draws (n, 3) of one look's misjudgement of n objects (along,
        across, across); the along-ray parts share `shared_depth` of their variance, the
        across parts `shared_across`."""
        z = self.rng.standard_normal((n, 3))
        common = self.rng.standard_normal(3)
        rho = np.array([self.settings.shared_depth, *[self.settings.shared_across] * 2])
        return np.sqrt(rho) * common + np.sqrt(1 - rho) * z

    def hidden_in_part(self, frame: CameraFrame, mask: np.ndarray) -> bool:
        """Does the object's pixel `mask` (H, W) border the robot's pixels (1 px around)?

        Only the mask's box grown by a pixel is looked at: no pixel beyond it borders
        the mask."""
        box = box_of(mask, margin=1)
        if box is None:
            return False
        inside = mask[box]
        grown = inside.copy()
        grown[1:] |= inside[:-1]
        grown[:-1] |= inside[1:]
        grown[:, 1:] |= inside[:, :-1]
        grown[:, :-1] |= inside[:, 1:]
        robot = shows(frame.segmentation[box][..., 0], self.robot_geoms)
        return bool(np.any(grown & robot))

    def measure(
        self, frame: CameraFrame, name: str, expected: np.ndarray | None = None
    ) -> tuple[np.ndarray, float] | None:
        """Noise-free reading of object `name`: unit ray (3,) in `base_footprint` and the
        distance along it [m] (from its apparent size, or from the `expected` position
        (3,) in `base_footprint` projected onto the ray); None when too little is
        visible, partly hidden behind the robot (a sized object), or an object of unknown
        size has no expectation."""
        obj = self.objects[name]
        mask = pixels_of(frame.segmentation, self.geoms[name])
        rows, cols = pixel_coordinates(mask)
        if len(rows) < self.settings.min_pixels:
            return None
        if obj.cylinder is not None and self.hidden_in_part(frame, mask):
            return None
        ray_cam = pixel_rays(frame, np.array([[cols.mean(), rows.mean()]]))[0]
        ray = frame.T_base_cam[:3, :3] @ ray_cam
        if obj.cylinder is not None:
            depth = focal_px(frame) * np.sqrt(cylinder_area(*obj.cylinder, ray) / len(rows))
            return ray, float(depth / ray_cam[2])
        if expected is None:
            return None
        return ray, float(max(0.05, (expected - frame.T_base_cam[:3, 3]) @ ray))

    def shadow_seen(self, frame: CameraFrame, p_base: np.ndarray, table_z: float) -> bool:
        """Is the table seen where the shadow of a point `p_base` falls (lamp overhead)?"""
        uv = project(frame, np.array([p_base[0], p_base[1], table_z]))
        if uv is None:
            return False
        h, w = frame.segmentation.shape[:2]
        c, r, k = round(float(uv[0])), round(float(uv[1])), self.settings.shadow_window
        if not (k <= c < w - k and k <= r < h - k):
            return False
        patch = frame.segmentation[r - k : r + k + 1, c - k : c + k + 1, 0]
        return bool(shows(patch, self.table_geoms).mean() > 0.5)

    def estimate(
        self,
        frame: CameraFrame,
        name: str,
        expected: np.ndarray | None = None,
        table_z: float | None = None,
        z: np.ndarray | None = None,
    ) -> Estimate | None:
        """A noisy estimate of object `name` in `base_footprint`, or None if unseen.

        `expected` (3,) [m] is where the operator expects it (see `measure`);
        `table_z` [m] (the table top's height in `base_footprint`, as the operator
        judges it) enables the shadow cue for this object. `z` (3,) are the standard
        normal draws of the misjudgement (along, across, across); the operator holds
        one judgement per look at a resting scene, so it passes the same draws until
        something moves; None draws fresh ones.
        """
        reading = self.measure(frame, name, expected)
        if reading is None:
            return None
        ray, dist = reading
        p = frame.T_base_cam[:3, 3] + dist * ray
        shadow = table_z is not None and self.shadow_seen(frame, p, table_z)
        return self.judge(frame, ray, dist, z, shadow)

    def judge(
        self,
        frame: CameraFrame,
        ray: np.ndarray,
        dist: float,
        z: np.ndarray | None = None,
        shadow: bool = False,
    ) -> Estimate:
        """The noisy estimate of what `measure` read (unit `ray` (3,) in `base_footprint`,
        distance `dist` [m] along it) in `frame`, with draws `z` (3,) (None: fresh) and
        the along-ray spread cut by the shadow cue when `shadow`."""
        s = self.settings
        p = frame.T_base_cam[:3, 3] + dist * ray
        along = s.along_sd * dist * (s.shadow_gain if shadow else 1.0)
        across = s.across_sd * dist
        e1 = cross(ray, [0.0, 0.0, 1.0])
        size = norm(e1)
        e1 = e1 / size if size > 1e-9 else frame.T_base_cam[:3, 0]
        e2 = cross(ray, e1)
        z = self.rng.standard_normal(3) if z is None else z
        noisy = p + along * z[0] * ray + across * (z[1] * e1 + z[2] * e2)
        return Estimate(noisy, ray, float(along), float(across), bool(shadow))
