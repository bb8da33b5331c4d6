"""Kinematic capability maps built without a recording: the ICM and the IHCM (SPEC §4).

The maps the ITCM improves on: they say what the arm *can* reach (the lift held
at `lift`), not what the telemanipulation chain reached. Two ways to find the
reachable cells, both on the ITCM's grid and in its file format:

`method = "ik"` (default; Vahrenkamp's oriented reachability map): every base cell
of the reference layer whose TCP lies within `reach` of the shoulder is tested by
inverse kinematics (`itcm.ik`, joint limits and self-collision) for a *level* TCP,
i.e. the cells with roll = pitch = 0 and every yaw bin. A base on the floor sees a
level TCP only in level cells, and the tasks of SPEC §5 grasp level, so these are
the cells a task map can use; the IK solution found is scored.

`method = "samples"`: arm configurations drawn uniformly inside the joint limits
fill every orientation cell (the full 6-D map), at the cost that level cells are
rare among random configurations:

1. per batch: draw q (B, 7) with the batch's own seed, FK of the TCP;
2. keep the samples whose TCP lies in the builder's height band (± step/2 about
   the reference height) and within `reach` of the shoulder (the 2 × 2 × 2 m
   cube of SPEC §4 around the shoulder holds them all);
3. drop those in self-collision (`itcm.collision.SelfCollision`);
4. per cell keep the sample nearest the cell centre (the builder's rule), merged
   batch by batch so memory stays bounded by the number of cells;
5. score the kept samples as the builder does: ICM = penalised manipulability
   (`visib` is 0), IHCM = (manip + visib) / 2, each min–max normalised.

Batches are independent (seed `(seed, batch)`), so the result does not depend on
how many processes build it, nor where: `workers` > 1 spreads the batches over a
local process pool, `cluster` over a Ray cluster (`itcm.executor`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from itcm.build_settings import BuildSettings
from itcm.collision import SelfCollision
from itcm.errors import InvalidSetting
from itcm.executor import map_tasks
from itcm.grid import Grid
from itcm.ik import IkSettings, WristReach, solve_ik
from itcm.map import ItcmMap, MapMeta
from itcm.robot import TCP_FRAME, RobotSettings, TiagoKinematics
from itcm.scoring import normalise, score_samples
from itcm.selection import cell_offsets, nearness, select_nearest
from itcm.transforms import rigid_inverse

Kind = Literal["icm", "ihcm"]


@dataclass(frozen=True)
class KinematicMapSettings:
    """Settings of a kinematic map; a scenario's `[kinematic]` table.

    Attributes:
        method: "ik" (IK per level cell) or "samples" (joint-space draws).
        samples: arm configurations drawn in all (method "samples").
        batch: configurations per batch (the unit of work of a worker).
        seed: seed of the draws; batch b uses `numpy.random.default_rng((seed, b))`.
        lift: `torso_lift_joint` [m] held for every sample (the recording's 0.03 m).
        reach: the TCP is kept within this distance [m] of the shoulder (SPEC §4:
            0.9 m).
        self_collision: drop configurations in self-collision.
        build: the grid, height band and scoring, as for the ITCM.
        ik: the IK's iterations, restarts and tolerances (method "ik").
    """

    method: Literal["ik", "samples"] = "ik"
    samples: int = 2_000_000
    batch: int = 50_000
    seed: int = 0
    lift: float = 0.03
    reach: float = 0.9
    self_collision: bool = True
    build: BuildSettings = field(default_factory=BuildSettings)
    ik: IkSettings = field(default_factory=IkSettings)

    def __post_init__(self) -> None:
        if not (self.samples > 0 and self.batch > 0):
            raise InvalidSetting(f"kinematic samples and batch must be > 0: {self}")
        if self.seed < 0:
            raise InvalidSetting(f"kinematic seed must be ≥ 0, got {self.seed}")
        if not (math.isfinite(self.lift) and math.isfinite(self.reach) and self.reach > 0):
            raise InvalidSetting(f"kinematic lift must be finite and reach > 0: {self}")

    @property
    def n_batches(self) -> int:
        return -(-self.samples // self.batch)


@dataclass(frozen=True)
class BatchResult:
    """The per-cell nearest samples of one batch (or of several merged).

    Attributes:
        q: (K, 7) arm joints [rad] of the kept samples.
        T_base_tcp: (K, 4, 4) their TCP poses in `base_footprint` [m].
        keys: (K,) int64 cell keys; closeness: (K,) their closeness to the centre.
        order: (K,) global sample index (batch · batch size + index), for ties.
        drawn, in_band, free: counts of samples drawn, of those in the height
            band, and of those also within reach and free of self-collision.
    """

    q: np.ndarray
    T_base_tcp: np.ndarray
    keys: np.ndarray
    closeness: np.ndarray
    order: np.ndarray
    drawn: int
    in_band: int
    free: int


def _nearest(result: BatchResult) -> BatchResult:
    """Keep per key the nearest sample; ties to the lowest global index."""
    by_order = np.argsort(result.order, kind="stable")
    pick = by_order[select_nearest(result.keys[by_order], result.closeness[by_order])]
    return BatchResult(
        result.q[pick],
        result.T_base_tcp[pick],
        result.keys[pick],
        result.closeness[pick],
        result.order[pick],
        result.drawn,
        result.in_band,
        result.free,
    )


def merge_batches(a: BatchResult, b: BatchResult) -> BatchResult:
    """The per-cell nearest samples of two results together."""
    return _nearest(
        BatchResult(
            np.concatenate([a.q, b.q]),
            np.concatenate([a.T_base_tcp, b.T_base_tcp]),
            np.concatenate([a.keys, b.keys]),
            np.concatenate([a.closeness, b.closeness]),
            np.concatenate([a.order, b.order]),
            a.drawn + b.drawn,
            a.in_band + b.in_band,
            a.free + b.free,
        )
    )


class KinematicSampler:
    """Draws and filters the configurations of one batch; picklable by its settings."""

    def __init__(self, settings: KinematicMapSettings, robot: RobotSettings) -> None:
        self.settings = settings
        self.kinematics = TiagoKinematics(robot)
        self.collision = SelfCollision(self.kinematics) if settings.self_collision else None
        self.grid = settings.build.map_grid()
        self.reach = WristReach.of(self.kinematics)

    def level_targets(self) -> np.ndarray:
        """Level base cells (K, 6) of the reference layer whose TCP is within reach.

        A base cell (ix, iy, 0, 0, 0, iyaw) holds the base at the floor when the TCP
        is at the reference height; its TCP, seen from the base, is the inverse of
        the cell centre.
        """
        s, grid = self.settings, self.grid
        n = math.ceil((s.reach + 1.0) / grid.step)
        ix, iy, iyaw = np.meshgrid(
            np.arange(-n, n + 1), np.arange(-n, n + 1), np.arange(grid.rot_bins), indexing="ij"
        )
        cells = np.zeros((ix.size, 6), np.int64)
        cells[:, 0], cells[:, 1], cells[:, 5] = ix.ravel(), iy.ravel(), iyaw.ravel()
        T_base_tcp = rigid_inverse(grid.centres(cells))
        shoulder = self.kinematics.shoulder_position(s.lift)
        near = np.linalg.norm(T_base_tcp[:, :3, 3] - shoulder, axis=1) <= s.reach
        return cells[near]

    def ik_batch(self, cells: np.ndarray, index: int) -> BatchResult:
        """IK for the level cells `cells` (K, 6); batch `index` seeds the restarts."""
        s = self.settings
        T_goal = rigid_inverse(self.grid.centres(cells))
        ik = dataclasses.replace(
            s.ik, seed=int(np.random.SeedSequence((s.seed, index)).generate_state(1)[0])
        )
        r = solve_ik(self.kinematics, T_goal, s.lift, ik, self.collision, reach=self.reach)
        ok = np.flatnonzero(r.success)
        T = self.kinematics.fk(TCP_FRAME, r.q[ok], s.lift).reshape(-1, 4, 4)
        T_tcp_base = rigid_inverse(T)
        # a solution within the IK's tolerance may still cross into a neighbour cell
        # (25 mm from a centre lies on a face): the cell keeps only its own
        inside = Grid.keys(self.grid.cells(T_tcp_base)) == Grid.keys(cells[ok])
        ok, T, T_tcp_base = ok[inside], T[inside], T_tcp_base[inside]
        closeness = nearness(self.grid, *cell_offsets(self.grid, cells[ok], T_tcp_base))
        return _nearest(
            BatchResult(
                r.q[ok],
                T,
                Grid.keys(cells[ok]),
                closeness,
                index * s.batch + ok,
                len(cells),
                len(cells),
                ok.size,
            )
        )

    def draw(self, index: int) -> np.ndarray:
        """The arm configurations (B, 7) [rad] of batch `index`, uniform in the limits."""
        s, kin = self.settings, self.kinematics
        n = min(s.batch, s.samples - index * s.batch)
        rng = np.random.default_rng((s.seed, index))
        return rng.uniform(kin.arm_lower, kin.arm_upper, (n, 7))

    def usable(self, q: np.ndarray, T_base_tcp: np.ndarray) -> np.ndarray:
        """(B,) the draws whose TCP (B, 4, 4) is in the height band and within reach
        of the shoulder, and that are free of self-collision."""
        s = self.settings
        shoulder = self.kinematics.shoulder_position(s.lift)
        keep = (np.abs(T_base_tcp[:, 2, 3] - s.build.reference_height) <= self.grid.step / 2) & (
            np.linalg.norm(T_base_tcp[:, :3, 3] - shoulder, axis=1) <= s.reach
        )
        if self.collision is not None and keep.any():
            idx = np.flatnonzero(keep)
            keep[idx[self.collision.collides(q[idx], s.lift)]] = False
        return keep

    def batch(self, index: int) -> BatchResult:
        """Batch `index`: its draws, filtered, reduced to one sample per cell."""
        s = self.settings
        q = self.draw(index)
        T = self.kinematics.fk(TCP_FRAME, q, s.lift).reshape(-1, 4, 4)
        half = self.grid.step / 2
        in_band = int((np.abs(T[:, 2, 3] - s.build.reference_height) <= half).sum())
        idx = np.flatnonzero(self.usable(q, T))
        T_tcp_base = rigid_inverse(T[idx])
        cells = self.grid.cells(T_tcp_base)
        closeness = nearness(self.grid, *cell_offsets(self.grid, cells, T_tcp_base))
        return _nearest(
            BatchResult(
                q[idx],
                T[idx],
                Grid.keys(cells),
                closeness,
                index * s.batch + idx,
                len(q),
                in_band,
                idx.size,
            )
        )


_WORKER: KinematicSampler | None = None


def _init_worker(settings: KinematicMapSettings, robot: RobotSettings) -> None:
    global _WORKER
    _WORKER = KinematicSampler(settings, robot)


def _run_batch(job: tuple[int, np.ndarray | None]) -> BatchResult:
    assert _WORKER is not None
    index, cells = job
    return _WORKER.batch(index) if cells is None else _WORKER.ik_batch(cells, index)


def sample_cells(
    settings: KinematicMapSettings,
    robot: RobotSettings | None = None,
    workers: int = 1,
    progress: Callable[[int], None] | None = None,
    cluster: str | None = None,
) -> BatchResult:
    """Find the reachable cells and keep per cell the nearest sample.

    Args:
        workers: local processes (1 runs in this process).
        cluster: where the batches run (`itcm.executor`: None or "local", "ray",
            "ray://HOST:PORT"); the batches return their results to this process.
        progress: called with the number of samples (or IK targets) of each
            finished batch.
    """
    robot = robot or RobotSettings()
    jobs: list[tuple[int, np.ndarray | None]]
    if settings.method == "ik":
        targets = KinematicSampler(settings, robot).level_targets()
        jobs = [
            (i, targets[start : start + settings.batch])
            for i, start in enumerate(range(0, len(targets), settings.batch))
        ]
    else:
        jobs = [(i, None) for i in range(settings.n_batches)]
    total: BatchResult | None = None
    results = map_tasks(
        _run_batch,
        jobs,
        workers=workers,
        cluster=cluster,
        initializer=_init_worker,
        initargs=(settings, robot),
    )
    for r in results:
        total = r if total is None else merge_batches(total, r)
        if progress:
            progress(r.drawn)
    assert total is not None
    return total


def score_kinematic(
    kind: Kind,
    kept: BatchResult,
    kinematics: TiagoKinematics,
    settings: KinematicMapSettings,
) -> ItcmMap:
    """The map of the kept samples: ICM (manipulability) or IHCM (+ visibility)."""
    if kind not in ("icm", "ihcm"):
        raise InvalidSetting(f"kinematic map kind must be 'icm' or 'ihcm', got {kind!r}")
    grid = settings.build.map_grid()
    q, T = kept.q, kept.T_base_tcp
    lift = np.full(len(q), settings.lift)
    score, manip, visib = normalise(score_samples(kinematics, q, lift, T[:, :3, 3], settings.build))
    if kind == "icm":
        visib = np.zeros_like(manip)
        score = manip
    T_tcp_base = rigid_inverse(T)
    cells = Grid.unkeys(kept.keys)
    dp, angle = cell_offsets(grid, cells, T_tcp_base)
    meta = MapMeta(
        reference_height=settings.build.reference_height,
        lift=settings.lift,
        robot_hash=kinematics.model_hash,
        sources=(f"{kind}: {settings.samples} joint-space samples, seed {settings.seed}",),
        n_samples=kept.drawn,
        n_kept=kept.free,
        kind=kind,
        settings=settings.build.as_dict(),
        centre_error=tuple(float(e) for e in np.abs(dp).mean(axis=0)) if len(q) else (0, 0, 0),
        centre_angle=float(angle.mean()) if len(q) else 0.0,
    )
    return ItcmMap(grid, cells, score, manip, visib, T_tcp_base, meta)


def build_kinematic_map(
    kind: Kind,
    settings: KinematicMapSettings | None = None,
    robot: RobotSettings | None = None,
    workers: int = 1,
    progress: Callable[[int], None] | None = None,
    cluster: str | None = None,
) -> ItcmMap:
    """ICM or IHCM of the robot on the ITCM's grid (see the module docstring).

    `workers` and `cluster` say where the batches run (`sample_cells`), not what they give.
    """
    settings = settings or KinematicMapSettings()
    robot = robot or RobotSettings()
    kept = sample_cells(settings, robot, workers, progress, cluster)
    return score_kinematic(kind, kept, TiagoKinematics(robot), settings)
