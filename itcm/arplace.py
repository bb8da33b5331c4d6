"""ARPlace (Stulp, Fedrizzi & Beetz): learned places from which a grasp succeeds.

Per goal (a level TCP pose at some height) base positions around it are labelled
reachable or not, an SVM separates the two, its boundary is summarised by
landmarks, the landmarks of all training goals by a point distribution model
(PDM), and a generalised success model (GSM) predicts the PDM weights, hence the
boundary, of a new goal from its parameters; the probability of success of a base
position is the share of boundaries, drawn around the prediction, that contain it.
Places of one object seen from several grasp directions merge by max, of several
objects by product (SPEC §4).

Choices (the papers leave them to the application):
- frames: base positions are given in the goal frame (the TCP at the origin, its
  approach along x), the base facing the goal (its x axis toward the TCP);
- labels come from the batched IK with self-collision (`itcm.ik`), the kinematic
  ground truth, rather than from executed grasps;
- the goal parameter is the TCP height above the floor (the lift held);
- landmarks: `rays` directions from the goal; on each the first and the last
  radius the SVM calls reachable (0 and 0 where none), so a boundary is a vector
  of 2·rays radii; the PDM is a PCA of those vectors, the GSM a linear regression
  of the PCA weights on the height;
- a base pose faces one goal; for a task of several goals it faces their
  centroid, and each goal's probability is read as if faced (the bases are
  about 0.6 m away and the goals 0.15 m apart: about 14° of difference).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from sklearn.decomposition import PCA
from sklearn.linear_model import LinearRegression
from sklearn.model_selection import train_test_split
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

from itcm.candidates import floor_cells, scored_task_map
from itcm.collision import SelfCollision
from itcm.errors import InvalidSetting, NoFeasibleBase
from itcm.ik import IkSettings, WristReach, solve_ik
from itcm.robot import TiagoKinematics
from itcm.task import Task
from itcm.task_settings import TaskSettings
from itcm.taskmap import TaskMap


@dataclass(frozen=True)
class ArplaceSettings:
    """Settings of ARPlace; a scenario's `[arplace]` table.

    Attributes:
        train_heights: TCP heights [m] of the training goals.
        samples_per_goal: labelled base positions per goal.
        radius: base positions are drawn within this distance [m] of the goal.
        rays: landmark directions about the goal.
        svm_c: SVM regularisation C (RBF kernel, `gamma="scale"`).
        boundaries: boundaries drawn around the GSM's prediction for probabilities.
        lift: the lift [m] held.
        seed: seed of the draws.
        ik: the IK that labels the draws.
    """

    train_heights: tuple[float, ...] = (0.31, 0.36, 0.46, 0.51)
    samples_per_goal: int = 3000
    radius: float = 1.1
    rays: int = 36
    svm_c: float = 10.0
    boundaries: int = 100
    lift: float = 0.03
    seed: int = 0
    ik: IkSettings = field(default_factory=IkSettings)

    def __post_init__(self) -> None:
        if len(self.train_heights) < 2:
            raise InvalidSetting("arplace needs at least two train_heights")
        if self.samples_per_goal < 50 or self.rays < 4 or self.boundaries < 1:
            raise InvalidSetting(f"arplace samples_per_goal ≥ 50, rays ≥ 4, boundaries ≥ 1: {self}")
        if not (self.radius > 0 and self.svm_c > 0):
            raise InvalidSetting(f"arplace radius and svm_c must be > 0: {self}")


def facing_pose(xy: np.ndarray, height: float) -> np.ndarray:
    """Goal poses `T_base_tcp` (N, 4, 4) for bases at `xy` (N, 2) in the goal frame,
    each facing the goal (its x axis toward the TCP), the TCP `height` [m] up."""
    xy = np.asarray(xy, float)
    yaw = np.arctan2(-xy[:, 1], -xy[:, 0])
    c, s = np.cos(yaw), np.sin(yaw)
    # T_goal_base: rotation yaw, translation (x, y, -height); invert it
    T = np.tile(np.eye(4), (len(xy), 1, 1))
    T[:, 0, 0], T[:, 0, 1], T[:, 1, 0], T[:, 1, 1] = c, s, -s, c
    T[:, 0, 3] = -(c * xy[:, 0] + s * xy[:, 1])
    T[:, 1, 3] = -(-s * xy[:, 0] + c * xy[:, 1])
    T[:, 2, 3] = height
    return T


@dataclass(frozen=True)
class Goal:
    """One training goal: labelled base positions and the SVM fitted to them.

    Attributes:
        height: TCP height [m].
        xy: (S, 2) base positions in the goal frame [m]; reachable: (S,) labels.
        svm: the fitted classifier (a scikit-learn pipeline).
        accuracy: the SVM's accuracy on a held-out quarter of the labels.
        landmarks: (2·rays,) inner and outer radii [m] per ray.
    """

    height: float
    xy: np.ndarray
    reachable: np.ndarray
    svm: object
    accuracy: float
    landmarks: np.ndarray


def _ray_angles(rays: int) -> np.ndarray:
    return np.arange(rays) * (2 * math.pi / rays) - math.pi


def landmarks_of(svm: object, rays: int, radius: float, steps: int = 120) -> np.ndarray:
    """First and last reachable radius (2·rays,) [m] along each ray (0, 0 where none)."""
    a = _ray_angles(rays)
    r = np.linspace(0.0, radius, steps)
    pts = np.stack(
        np.broadcast_arrays(r[None, :] * np.cos(a)[:, None], r[None, :] * np.sin(a)[:, None]), -1
    )
    inside = svm.decision_function(pts.reshape(-1, 2)).reshape(rays, steps) > 0  # type: ignore[attr-defined]
    any_in = inside.any(axis=1)
    first = np.where(any_in, r[np.argmax(inside, axis=1)], 0.0)
    last = np.where(any_in, r[steps - 1 - np.argmax(inside[:, ::-1], axis=1)], 0.0)
    return np.concatenate([first, last])


def contains(landmarks: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Whether points `xy` (N, 2) lie inside boundaries `landmarks` (B, 2·rays): (B, N).

    Between rays the radii are interpolated linearly in the angle (periodic).
    """
    landmarks = np.atleast_2d(landmarks)
    rays = landmarks.shape[1] // 2
    a = _ray_angles(rays)
    ang = np.arctan2(xy[:, 1], xy[:, 0])
    r = np.hypot(xy[:, 0], xy[:, 1])
    period = np.append(a, a[0] + 2 * math.pi)

    def interp(radii: np.ndarray) -> np.ndarray:
        return np.stack([np.interp(ang, period, np.append(v, v[0])) for v in radii])

    return (interp(landmarks[:, :rays]) <= r) & (r <= interp(landmarks[:, rays:]))


def label(
    kinematics: TiagoKinematics,
    collision: SelfCollision,
    reach: WristReach,
    xy: np.ndarray,
    height: float,
    settings: ArplaceSettings,
) -> np.ndarray:
    """IK verdicts (N,) for bases at `xy` (N, 2) facing a level goal `height` m up."""
    T = facing_pose(xy, height)
    return solve_ik(kinematics, T, settings.lift, settings.ik, collision, reach=reach).success


def fit_goal(
    kinematics: TiagoKinematics,
    collision: SelfCollision,
    reach: WristReach,
    height: float,
    settings: ArplaceSettings,
    index: int,
) -> Goal:
    """Draw, label and fit the SVM of one goal; landmarks of its boundary."""
    rng = np.random.default_rng((settings.seed, index))
    r = settings.radius * np.sqrt(rng.uniform(0, 1, settings.samples_per_goal))
    a = rng.uniform(-math.pi, math.pi, settings.samples_per_goal)
    xy = np.stack([r * np.cos(a), r * np.sin(a)], 1)
    y = label(kinematics, collision, reach, xy, height, settings)
    if y.all() or not y.any():
        raise NoFeasibleBase(f"arplace goal at {height} m: all {len(y)} bases labelled alike")
    train, test = train_test_split(np.arange(len(y)), test_size=0.25, random_state=index)
    svm = make_pipeline(StandardScaler(), SVC(C=settings.svm_c, kernel="rbf", gamma="scale"))
    svm.fit(xy[train], y[train])
    accuracy = float((svm.predict(xy[test]) == y[test]).mean())
    svm.fit(xy, y)
    return Goal(height, xy, y, svm, accuracy, landmarks_of(svm, settings.rays, settings.radius))


@dataclass(frozen=True)
class Arplace:
    """The learned model: training goals, the PDM and the GSM."""

    settings: ArplaceSettings
    goals: tuple[Goal, ...]
    pdm: PCA
    gsm: LinearRegression
    weight_sd: np.ndarray  # (K,) residual spread of the GSM's weights

    @classmethod
    def learn(cls, kinematics: TiagoKinematics, settings: ArplaceSettings | None = None) -> Arplace:
        settings = settings or ArplaceSettings()
        collision, reach = SelfCollision(kinematics), WristReach.of(kinematics)
        goals = tuple(
            fit_goal(kinematics, collision, reach, h, settings, i)
            for i, h in enumerate(settings.train_heights)
        )
        L = np.stack([g.landmarks for g in goals])
        h = np.array([[g.height] for g in goals])
        pdm = PCA(n_components=min(len(goals) - 1, L.shape[1])).fit(L)
        weights = pdm.transform(L)
        gsm = LinearRegression().fit(h, weights)
        residual = weights - gsm.predict(h)
        sd = np.sqrt((residual**2).sum(axis=0) / max(len(goals) - 2, 1))
        return cls(settings, goals, pdm, gsm, sd)

    def boundary(self, height: float) -> np.ndarray:
        """The GSM's predicted landmarks (2·rays,) [m] for a goal at `height`."""
        w = self.gsm.predict(np.array([[height]]))
        return np.maximum(self.pdm.inverse_transform(w)[0], 0.0)

    def probability(self, xy: np.ndarray, height: float) -> np.ndarray:
        """P(success) (N,) of bases at `xy` (N, 2) in the goal frame, facing the goal."""
        rng = np.random.default_rng(self.settings.seed)
        w = self.gsm.predict(np.array([[height]]))
        draws = w + rng.normal(size=(self.settings.boundaries, w.shape[1])) * self.weight_sd
        lm = np.maximum(self.pdm.inverse_transform(draws), 0.0)
        return contains(lm, np.asarray(xy, float)).mean(axis=0)


def propose(model: Arplace, task: Task, settings: TaskSettings, radius: float = 1.2) -> TaskMap:
    """Base poses for `task` by ARPlace: max over each position's grasp directions,
    product over positions, on level base cells within `radius` of the first position,
    each facing the positions' centroid (its yaw rounded to the grid), off the
    keep-out areas; cells of probability 0 are left out.

    Raises:
        NoFeasibleBase: every candidate has probability 0.
    """
    grid = task.grid
    centre = task.poses()[:, :2, 3].mean(axis=0)
    ix, iy = floor_cells(task, settings, radius).T
    x, y = ix * grid.step, iy * grid.step
    p = np.ones(len(x))
    for pos in task.positions:
        best = np.zeros(len(x))
        for T in pos.T_task_tcp:
            c, s = T[0, 0], T[1, 0]
            dx, dy = x - T[0, 3], y - T[1, 3]
            local = np.stack([c * dx + s * dy, -s * dx + c * dy], 1)
            best = np.maximum(best, model.probability(local, float(T[2, 3])))
        p *= best
    ok = p > 0
    if not ok.any():
        raise NoFeasibleBase(f"ARPlace: no base within {radius} m of the {task.kind} task")
    yaw = np.arctan2(centre[1] - y[ok], centre[0] - x[ok])
    iyaw = np.rint(yaw / grid.rot_step).astype(np.int64) % grid.rot_bins
    cells = np.stack([ix[ok], iy[ok], iyaw], axis=1)
    goals = sum(len(g.xy) for g in model.goals)
    return scored_task_map(cells, p[ok], grid, model.settings.lift, settings, goals)
