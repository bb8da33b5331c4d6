"""TS-ITCM merge: set laws, the map moved by a task pose, feasibility, eqs. (7)–(9)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from itcm.build_settings import BuildSettings
from itcm.builder import build_map
from itcm.cellset import CellScores
from itcm.errors import GridMismatch, InvalidSetting, NoFeasibleBase
from itcm.grid import Grid
from itcm.map import ItcmMap
from itcm.merge import merge_task, plan, transform_map
from itcm.robot import TCP_FRAME
from itcm.task import make_task, task_from_targets
from itcm.task_settings import KeepOut, TaskSettings
from itcm.transforms import pose_xy_yaw
from tests.maps import GRID, level_map, ring_cells

STEP, ROT = 0.05, math.pi / 8


def _map(cells, score, lift: float = 0.10) -> ItcmMap:
    return level_map(cells, score, lift)


def _task(points, yaws_deg, pre: int = 0, height: float = 0.41):
    targets = np.column_stack(
        [np.asarray(points, float).reshape(-1, 2), np.full(len(points), height)]
    )
    yaws = [np.radians(np.atleast_1d(y)) for y in yaws_deg]
    return task_from_targets(targets, yaws, GRID, height, pre_grasp_steps=pre)


def test_one_cell_moved_by_a_task_pose_is_the_base_pose_by_hand():
    # base 0.5 m behind and 0.1 m left of the TCP, turned +90°, on the floor
    itcm = _map([[-10, 2, 0, 0, 0, 4]], [0.7], lift=0.12)
    task = _task([(0.10, -0.15)], [90.0])  # "left" grasp: approach along +y
    T_task_tcp = task.positions[0].T_task_tcp[0]
    r = transform_map(itcm, task, T_task_tcp)
    np.testing.assert_array_equal(r.cells, [[0, -13, 8, 0]])
    # by hand: Rz(90°)·(-0.5, 0.1) = (-0.1, -0.5), plus (0.10, -0.15); yaw 90° + 90°
    T = T_task_tcp @ itcm.centres()[0]
    np.testing.assert_allclose(T[:3, 3], [0.0, -0.65, 0.0], atol=1e-12)
    np.testing.assert_allclose(T[:3, :3], pose_xy_yaw(0, 0, math.pi)[:3, :3], atol=1e-12)
    tm = merge_task(itcm, task)
    best = tm.best
    assert (best.x, best.y, best.lift, best.score) == pytest.approx((0.0, -0.65, 0.12, 0.7))
    assert best.yaw == pytest.approx(-math.pi)
    np.testing.assert_allclose(best.matrix(), T, atol=1e-12)


def _reference_pose_map(itcm, T_task_tcp, lift_limits) -> dict:
    """Plain loop: move each cell centre by T_task_tcp, keep level ones in the lift range."""
    floor = Grid(step=STEP, rot_step=ROT, z_origin=0.0)
    T = T_task_tcp @ itcm.centres()
    cells = floor.cells(T)
    out: dict = {}
    for c, z, s in zip(cells.tolist(), T[:, 2, 3].tolist(), itcm.score.tolist(), strict=True):
        lift = itcm.meta.lift + z
        if c[3] or c[4] or not lift_limits[0] - 1e-9 <= lift <= lift_limits[1] + 1e-9:
            continue
        key = (c[0], c[1], c[5], round(lift, 9))
        out[key] = max(out.get(key, -1.0), s)
    return out


def _as_pose_dict(c: CellScores, lift_origin: float) -> dict:
    return {
        (x, y, yaw, round(lift_origin + lift * STEP, 9)): s
        for (x, y, yaw, lift), s in zip(c.cells.tolist(), c.score.tolist(), strict=True)
    }


def _random_map(rng, lift: float) -> ItcmMap:
    full = np.stack(
        np.meshgrid(range(-6, 7), range(-6, 7), range(-3, 4), [0], [0], range(16), indexing="ij"),
        -1,
    ).reshape(-1, 6)
    level = full[rng.random(len(full)) < 0.6]
    tilted = level[rng.random(len(level)) < 0.2].copy()
    tilted[:, 3] = rng.choice([1, 8, 15], len(tilted))
    tilted[:, 4] = rng.choice([-1, 0, 1], len(tilted))
    cells = np.unique(np.vstack([level, tilted]), axis=0)
    return _map(cells, rng.random(len(cells)), lift=lift)


def test_vectorised_merge_equals_a_plain_loop():
    rng = np.random.default_rng(7)
    itcm = _random_map(rng, lift=0.10)
    limits = (0.0, 0.22)
    task = _task([(0.0, 0.0), (0.05, -0.10), (-0.05, 0.05)], [[0, 45], [22.5, -90], [0]], pre=1)
    for pos in task.positions:
        for T in [*pos.T_task_tcp, *pos.T_task_pre]:
            got = transform_map(itcm, task, T, limits)
            assert _as_pose_dict(got, 0.10) == _reference_pose_map(itcm, T, limits)
    per_position = []
    for pos in task.positions:
        here: dict = {}
        for T, T_pre in zip(pos.T_task_tcp, pos.T_task_pre, strict=True):
            g = _reference_pose_map(itcm, T, limits)
            p = _reference_pose_map(itcm, T_pre, limits)
            for k in g.keys() & p.keys():  # (7) grasp ∩ pre-grasp, min
                here[k] = max(here.get(k, -1.0), min(g[k], p[k]))  # (8) ∪, max
        per_position.append(here)
    expect = per_position[0]
    for here in per_position[1:]:  # (9) ∩ over positions, min
        expect = {k: min(expect[k], here[k]) for k in expect.keys() & here.keys()}
    tm = merge_task(itcm, task, lift_limits=limits)
    got = {
        (round(x / STEP), round(y / STEP), c[2], round(lift, 9)): s
        for x, y, c, lift, s in zip(tm.x, tm.y, tm.cells, tm.lift, tm.score, strict=True)
    }
    assert len(expect) > 20
    assert got == expect
    # the same task with its positions and orientations in another order
    shuffled = _task([(-0.05, 0.05), (0.05, -0.10), (0.0, 0.0)], [[0], [-90, 22.5], [45, 0]], pre=1)
    other = merge_task(itcm, shuffled, lift_limits=limits)
    np.testing.assert_array_equal(other.cells, tm.cells)
    np.testing.assert_array_equal(other.score, tm.score)


def test_tilted_base_poses_are_dropped():
    itcm = _map([[-8, 0, 0, 0, 0, 0], [-8, 1, 0, 0, 1, 0], [-8, 2, 0, 8, 0, 0]], [0.5, 0.9, 0.8])
    r = transform_map(itcm, _task([(0, 0)], [0]), pose_xy_yaw(0, 0, 0, 0.41))
    np.testing.assert_array_equal(r.cells, [[-8, 0, 0, 0]])


def test_lift_margin_sign_and_limits():
    # map at lift 0.10 m; base layers iz sit iz·5 cm above the floor at the task height
    itcm = _map([[-8, iz, iz, 0, 0, 0] for iz in (-3, -2, 0, 4, 5, 6)], np.linspace(0.1, 0.6, 6))
    r = merge_task(itcm, _task([(0, 0)], [0]))
    np.testing.assert_allclose(np.sort(r.lift), [0.0, 0.10, 0.30, 0.35], atol=1e-12)
    np.testing.assert_array_equal(np.round(r.y / STEP), [-2, 0, 4, 5])
    # a task 10 cm above the map's reference height: the base would float 10 cm, so the
    # lift goes up by 10 cm
    one = _map([[-8, 0, 0, 0, 0, 0]], [0.5], lift=0.10)
    up = merge_task(one, _task([(0, 0)], [0], height=0.51))
    assert up.best.lift == pytest.approx(0.20)
    down = merge_task(one, _task([(0, 0)], [0], height=0.36))
    assert down.best.lift == pytest.approx(0.05)
    with pytest.raises(NoFeasibleBase, match=r"position 0 at \(0.000, 0.000, 0.710\).*grasp"):
        merge_task(one, _task([(0, 0)], [0], height=0.71))


def test_pre_grasp_intersection_and_orientation_union():
    # base cells 40 and 45 cm behind the TCP (frontal, yaw 0): the pre-grasp 5 cm back
    # needs the base 5 cm further back, so only the farther cell serves both
    itcm = _map([[-8, 0, 0, 0, 0, 0], [-9, 0, 0, 0, 0, 0]], [0.9, 0.4])
    frontal = merge_task(itcm, _task([(0, 0)], [0], pre=1))
    np.testing.assert_array_equal(frontal.cells, [[-9, 0, 0, 0]])
    assert frontal.best.score == pytest.approx(0.4)  # min(0.4 at grasp, 0.9 at pre-grasp)
    both = merge_task(itcm, _task([(0, 0)], [[0, 90]], pre=1))
    np.testing.assert_array_equal(both.cells, [[-9, 0, 0, 0], [0, -9, 4, 0]])


def test_positions_without_a_common_base_name_the_position():
    itcm = _map([[-8, 0, 0, 0, 0, 0], [-9, 0, 0, 0, 0, 0]], [0.9, 0.4])
    with pytest.raises(NoFeasibleBase, match=r"position 1 at \(1\.000, 0\.000, 0\.410\)") as err:
        merge_task(itcm, _task([(0, 0), (1.0, 0.0)], [0, 0]))
    assert "positions 0..0 share 2 cells, position 1 has 2" in str(err.value)
    lone = _map([[-8, 0, 0, 0, 0, 0]], [0.5])
    for yaws in ([0], [0, 90]):
        with pytest.raises(NoFeasibleBase, match=r"position 0.*both its grasp and its pre-grasp"):
            merge_task(lone, _task([(0, 0)], [yaws], pre=1))


def test_paper_task_on_a_synthetic_map():
    # base poses on a ring 0.45–0.70 m from the TCP, facing it (±45°); score peaks at 0.55 m
    cells, r, off = ring_cells(16)
    score = np.exp(-(((r - 0.55) / 0.1) ** 2)) * np.cos(off)
    itcm = _map(cells, score, lift=0.2)
    task = make_task(TaskSettings(), itcm.grid)
    T_world_task = pose_xy_yaw(1.0, 2.0, math.pi / 2)
    tm = merge_task(itcm, task, T_world_task=T_world_task)
    assert 0 < len(tm) < len(itcm)
    best, worst = tm.best, tm.worst
    assert best.score > worst.score and best.lift == pytest.approx(0.2)
    # every cell reaches both positions: within the ring of both, for some orientation
    for x, y in zip(tm.x, tm.y, strict=True):
        assert min(math.hypot(x, y), math.hypot(x, y + 0.15)) >= 0.45 - 1e-9
    bw = tm.best_world
    np.testing.assert_allclose(bw.matrix(), T_world_task @ best.matrix(), atol=1e-12)
    assert tm.cells.flags.writeable is False
    with pytest.raises(InvalidSetting, match="floor"):
        merge_task(itcm, task, T_world_task=pose_xy_yaw(1.0, 2.0, 0.0, z=0.1))


def test_keep_out_drops_bases_whose_footprint_overlaps_the_table():
    rng = np.random.default_rng(3)
    itcm = _random_map(rng, lift=0.1)
    task = _task([(0.0, 0.0)], [[0.0, 90.0, -90.0]])
    free = merge_task(itcm, task)
    table = KeepOut(xy_min=(-0.10, -0.45), xy_max=(0.40, 0.30))
    kept = merge_task(itcm, task, keep_out=[table], base_radius=0.2)
    # By hand: a cell stays iff its centre is ≥ 0.2 m from the rectangle.
    dx = np.maximum(np.maximum(-0.10 - free.x, 0), free.x - 0.40)
    dy = np.maximum(np.maximum(-0.45 - free.y, 0), free.y - 0.30)
    expected = np.hypot(dx, dy) >= 0.2
    assert 0 < expected.sum() < len(free)
    np.testing.assert_array_equal(kept.cells, free.cells[expected])
    np.testing.assert_array_equal(kept.score, free.score[expected])
    with pytest.raises(NoFeasibleBase, match="keep-out"):
        merge_task(itcm, task, keep_out=[table], base_radius=5.0)
    with pytest.raises(InvalidSetting, match="xy_min < xy_max"):
        KeepOut(xy_min=(0.0, 0.0), xy_max=(0.0, 1.0))


def test_task_on_another_grid_is_refused():
    itcm = _map([[-8, 0, 0, 0, 0, 0]], [0.5])
    coarse = Grid(step=0.10, rot_step=ROT, z_origin=-0.41)
    task = make_task(TaskSettings(), coarse)
    with pytest.raises(GridMismatch, match=r"step 0\.1"):
        merge_task(itcm, task)


def _level_samples(kin, rng, n, lift, height=0.41, tilt=0.0):
    """About n in-limit arm samples at `lift` [m] whose TCP lies at `height` [m] and is
    tilted by `tilt` [rad] about a random horizontal axis: random starts pulled there
    by damped least squares on the TCP's height and z axis (rows v_z, ω_x, ω_y)."""
    q = rng.uniform(kin.arm_lower, kin.arm_upper, (3 * n, 7))
    phi = rng.uniform(-math.pi, math.pi, 3 * n)
    goal_z = np.c_[
        np.sin(tilt) * np.cos(phi), np.sin(tilt) * np.sin(phi), np.full(3 * n, math.cos(tilt))
    ]
    for _ in range(40):
        T = kin.fk(TCP_FRAME, q, lift)
        w = np.cross(T[:, :3, 2], goal_z)  # turns the TCP's z axis onto the goal
        e = np.c_[height - T[:, 2, 3], w[:, :2]]
        J = kin.arm_jacobian(q, TCP_FRAME, lift)[:, [2, 3, 4], :]
        JJt = J @ np.swapaxes(J, 1, 2) + 1e-4 * np.eye(3)
        q = q + np.einsum("nji,nj->ni", J, np.linalg.solve(JJt, e[..., None])[..., 0])
        q = np.clip(q, kin.arm_lower, kin.arm_upper)
    T = kin.fk(TCP_FRAME, q, lift)
    got = np.arccos(np.clip(np.einsum("ni,ni->n", T[:, :3, 2], goal_z), -1, 1))
    ok = (np.abs(T[:, 2, 3] - height) < 0.01) & (got < math.radians(0.5))
    assert ok.sum() >= n // 2
    return q[ok][:n], np.full(min(n, int(ok.sum())), lift)


def test_every_ts_itcm_lift_is_a_recorded_lift(kin):
    """Level recordings at lifts 0.03 and 0.13 m (and samples tilted 13°, beyond the
    level bin of 11.25° though roll and pitch may each be within it, at a lift 0.23 m
    never recorded level): every TS-ITCM lift of the paper's
    task lies within half a step of a recorded lift, and each recording's cells
    give its own lift."""
    rng = np.random.default_rng(11)
    parts = [_level_samples(kin, rng, 1500, lift) for lift in (0.03, 0.13)]
    tilted = _level_samples(kin, rng, 600, 0.23, tilt=math.radians(13.0))
    q = np.concatenate([p[0] for p in parts] + [tilted[0]])
    lift = np.concatenate([p[1] for p in parts] + [tilted[1]])
    itcm = build_map(q, lift, kin, BuildSettings(), reference_lift=0.03)
    settings = TaskSettings(keep_out=())
    _, tm = plan(itcm, settings)
    recorded = np.array([0.03, 0.13])
    gap = np.abs(tm.lift[:, None] - recorded[None]).min(axis=1)
    assert len(tm) > 20 and gap.max() <= itcm.grid.step / 2 + 1e-9
    assert set(np.round(tm.lift, 6)) == {0.03, 0.13}  # both recordings, kept apart
    # A map of each lift alone: its TS-ITCM has that lift in ≥ 95 % of its cells.
    for (q_one, lift_one), value in zip(parts, recorded, strict=True):
        _, one = plan(build_map(q_one, lift_one, kin), settings)
        assert np.mean(np.abs(one.lift - value) < 1e-6) >= 0.95
    # The tilted samples land in no level cell.
    only_tilted = build_map(*tilted, kin)
    level = (only_tilted.cells[:, 3] == 0) & (only_tilted.cells[:, 4] == 0)
    assert len(only_tilted) > 100 and not level.any()
