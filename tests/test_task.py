"""Task generation: grid snapping, linear spacing, pre-grasps, door orientations, TOML."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from itcm.errors import InvalidSetting, NoFeasibleBase
from itcm.grid import Grid
from itcm.task import load_task_settings, make_task, task_from_targets
from itcm.task_paths import wrist_hits_table
from itcm.task_settings import CurvedSettings, KeepOut, LinearSettings, TaskSettings
from itcm.transforms import pose_xy_yaw
from tests.paths import SCENARIOS

GRID = Grid(step=0.05, rot_step=math.pi / 8, z_origin=-0.41)


def _xy(task) -> np.ndarray:
    return np.array([p.T_task_tcp[0, :2, 3] for p in task.positions])


@pytest.mark.parametrize(
    ("distance", "n", "spacing"),
    [(0.15, 4, 0.05), (0.20, 3, 0.10), (0.30, 4, 0.10), (0.0, 1, 0.0)],
)
def test_linear_path_spacing_is_a_multiple_of_the_step(distance, n, spacing):
    lin = LinearSettings(distance=distance, samples=3, heading_deg=90.0)
    task = make_task(TaskSettings(kind="linear", linear=lin, grasp_yaws_deg=(0.0,)), GRID)
    xy = _xy(task)
    assert xy.shape == (n, 2)
    np.testing.assert_allclose(xy[:, 0], 0.0, atol=1e-12)
    np.testing.assert_allclose(xy[:, 1], np.arange(n) * spacing, atol=1e-12)


def test_linear_path_orientation_runs_from_start_to_end():
    lin = LinearSettings(distance=0.20, samples=2, heading_deg=0.0, start_deg=0.0, end_deg=45.0)
    task = make_task(
        TaskSettings(kind="linear", linear=lin, grasp_yaws_deg=(0.0, 90.0), pre_grasp_steps=0),
        GRID,
    )
    yaws = np.degrees([p.yaws for p in task.positions])
    np.testing.assert_allclose(yaws, [[0, 90], [22.5, 112.5], [45, 135]])
    assert task.n_poses == 6


def test_pick_and_place_is_the_papers_task():
    task = make_task(TaskSettings(), GRID)
    assert task.kind == "pick_and_place" and task.n_poses == 12
    np.testing.assert_allclose(_xy(task), [[0, 0], [0, -0.15]], atol=1e-12)
    for p in task.positions:
        np.testing.assert_allclose(p.T_task_tcp[:, 2, 3], 0.41)
        np.testing.assert_allclose(p.T_task_tcp[:, :2, 0], [[1, 0], [0, 1], [0, -1]], atol=1e-12)
        np.testing.assert_allclose(p.snap_error, 0.0, atol=1e-12)
    pre = task.positions[0].T_task_pre[:, :3, 3]
    # frontal comes from -x, left (+y approach) from -y, right from +y: 5 cm back
    np.testing.assert_allclose(
        pre, [[-0.05, 0, 0.41], [0, -0.05, 0.41], [0, 0.05, 0.41]], atol=1e-12
    )


def test_pre_grasp_is_k_steps_back_along_the_approach():
    yaw = math.pi / 4
    task = task_from_targets(
        np.array([[0.1, 0.2, 0.41]]), [np.array([yaw])], GRID, 0.41, pre_grasp_steps=2
    )
    p = task.positions[0]
    exact = p.T_task_tcp[0] @ pose_xy_yaw(-0.10, 0.0, 0.0)
    np.testing.assert_allclose(exact[:2, 3], [0.1 - 0.1 / math.sqrt(2), 0.2 - 0.1 / math.sqrt(2)])
    np.testing.assert_allclose(p.T_task_pre[0, :3, 3], [0.05, 0.15, 0.41], atol=1e-12)
    np.testing.assert_allclose(p.T_task_pre[0, :3, :3], p.T_task_tcp[0, :3, :3])
    np.testing.assert_allclose(p.pre_snap_error[0, :3], p.T_task_pre[0, :3, 3] - exact[:3, 3])
    assert 0.02 < p.pre_snap_error[0, 0] < 0.025


def test_snapping_errors_are_reported_and_at_most_half_a_step():
    rng = np.random.default_rng(3)
    centres = 0.15 * np.stack(np.meshgrid(np.arange(-3, 4), np.arange(-3, 3)), -1).reshape(-1, 2)
    xy = centres + rng.uniform(-0.0249, 0.0249, centres.shape)
    targets = np.column_stack([xy, np.full(len(xy), 0.41)])
    yaws = [np.array([a]) for a in rng.uniform(-math.pi, math.pi, len(xy))]
    task = task_from_targets(targets, yaws, GRID, 0.41, pre_grasp_steps=1)
    for p in task.positions:
        snapped = p.T_task_tcp[0, :3, 3]
        np.testing.assert_allclose(snapped - p.snap_error[0, :3], p.target, atol=1e-12)
        yaw = math.atan2(p.T_task_tcp[0, 1, 0], p.T_task_tcp[0, 0, 0])
        assert math.isclose(
            math.remainder(yaw - p.snap_error[0, 3] - p.yaws[0], 2 * math.pi), 0, abs_tol=1e-9
        )
    dxyz, dyaw = task.max_snap_error()
    assert 0.01 < dxyz <= 0.025 + 1e-12
    assert 0.05 < dyaw <= math.pi / 16 + 1e-12


def test_task_height_is_a_layer_of_the_task_grid():
    task = make_task(TaskSettings(height=0.43), GRID)
    assert task.grid.z_origin == 0.43
    assert task.grid.step == GRID.step and task.grid.rot_step == GRID.rot_step
    assert np.all(task.poses()[:, 2, 3] == 0.43)


def test_door_task_leaves_out_colliding_orientations():
    settings = TaskSettings(kind="curved", grasp_yaws_deg=(0.0, 90.0, 180.0, -90.0))
    task = make_task(settings, GRID)
    assert len(task.positions) == 4
    kept = [sorted(np.degrees(p.yaws).round(6).tolist()) for p in task.positions]
    out = [sorted(np.degrees(p.left_out_yaws).round(6).tolist()) for p in task.positions]
    assert kept == [[-90, 0, 90]] * 3 + [[0, 90]]
    assert out == [[180]] * 3 + [[-90, 180]]
    handle = np.array([p.target[:2] for p in task.positions])
    np.testing.assert_allclose(np.hypot(*(handle - CurvedSettings().hinge_xy).T), 0.40)
    err = np.concatenate([p.snap_error for p in task.positions])
    assert np.all(np.abs(err[:, :3]) <= 0.025 + 1e-12) and np.any(np.abs(err[:, :2]) > 0.01)


def test_bad_tasks_are_clear_errors():
    with pytest.raises(InvalidSetting, match="same"):
        make_task(TaskSettings(grasp_yaws_deg=(0.0, 5.0)), GRID)
    with pytest.raises(InvalidSetting, match="same grid point"):
        make_task(TaskSettings(kind="curved", curved=CurvedSettings(samples=40)), GRID)
    with pytest.raises(InvalidSetting, match="no grasp orientation"):
        make_task(TaskSettings(kind="curved", grasp_yaws_deg=(180.0,)), GRID)
    with pytest.raises(InvalidSetting, match="side"):
        make_task(TaskSettings(kind="curved", curved=CurvedSettings(side=0)), GRID)
    task = make_task(TaskSettings(), GRID)
    bad = task.positions[0].T_task_tcp.copy()
    bad[0, 0, 3] += 0.01
    with pytest.raises(InvalidSetting, match="not a level pose on the grid"):
        type(task)(
            kind="x",
            grid=task.grid,
            pre_grasp_steps=0,
            positions=(
                type(task.positions[0])(np.zeros(3), [0.0], bad[:1], None, [[0] * 4], None),
            ),
        )


def test_task_arrays_are_read_only():
    p = make_task(TaskSettings(), GRID).positions[0]
    with pytest.raises(ValueError, match="read-only"):
        p.T_task_tcp[0, 0, 3] = 1.0


def test_loader_reads_only_the_task_table(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(
        "[scene]\nwhatever = 1\n[record]\nminutes = 3\n"
        '[task]\nkind = "linear"\nheight = 0.45\ngrasp_yaws_deg = [0]\n'
        "[task.linear]\ndistance = 0.2\nsamples = 3\n[task.world]\nx = 1.0\nyaw_deg = 90\n"
    )
    s = load_task_settings(f)
    assert s.kind == "linear" and s.height == 0.45 and s.linear.distance == 0.2
    np.testing.assert_allclose(s.world.matrix(), pose_xy_yaw(1.0, 0.0, math.pi / 2))
    f.write_text("[task]\nhieght = 0.4\n")
    with pytest.raises(InvalidSetting, match="hieght"):
        load_task_settings(f)
    f.write_text("[scene]\nx = 1\n")
    with pytest.raises(InvalidSetting, match=r"no \[task\] table"):
        load_task_settings(f)


def test_scenarios_make_their_tasks():
    settings = load_task_settings(SCENARIOS / "pick_and_place.toml")
    pp = make_task(settings, GRID)
    # The thesis' task: frontal, left and right grasps with pre-grasps at two positions.
    assert pp.n_poses == 12 and pp.positions[1].T_task_tcp[0, 1, 3] == pytest.approx(-0.15)
    assert all(p.left_out_yaws.size == 0 for p in pp.positions)
    assert settings.keep_out and settings.keep_out[0].top is None  # the base stays off it
    assert (settings.expert.x, settings.expert.y, settings.expert.theta_deg) == (0.88, 0.2, 2.9)
    aware = make_task(load_task_settings(SCENARIOS / "pick_and_place_table_aware.toml"), GRID)
    # The testbed's table leaves the frontal grasp only (the side grasps' wrist is on it).
    assert aware.n_poses == 4
    for position in aware.positions:
        np.testing.assert_allclose(np.sort(position.left_out_yaws), np.radians([-90.0, 90.0]))
    door = make_task(load_task_settings(SCENARIOS / "door.toml"), GRID)
    assert len(door.positions) == 4
    drawer = make_task(load_task_settings(SCENARIOS / "drawer.toml"), GRID)
    np.testing.assert_allclose(_xy(drawer)[:, 0], [0, -0.1, -0.2, -0.3], atol=1e-12)


def test_grasps_that_put_the_wrist_on_the_table_are_left_out():
    table = KeepOut(xy_min=(-0.10, -0.45), xy_max=(0.40, 0.30), top=0.37)
    settings = TaskSettings(keep_out=(table,))
    yaws = np.radians([0.0, 90.0, -90.0, 180.0])
    # Cup 10 cm behind the edge, TCP 4 cm above the top: the wrist lies 0.12–0.27 m
    # behind the TCP, off the table only for the frontal grasp (x from -0.12 to -0.27).
    hit = wrist_hits_table(np.array([0.0, 0.0, 0.41]), yaws, settings)
    np.testing.assert_array_equal(hit, [False, True, True, True])
    high = wrist_hits_table(np.array([0.0, 0.0, 0.50]), yaws, settings)
    np.testing.assert_array_equal(high, [False] * 4)  # 13 cm above the top: all clear
    flat = TaskSettings(keep_out=(KeepOut(xy_min=(-0.10, -0.45), xy_max=(0.40, 0.30)),))
    assert not wrist_hits_table(np.array([0.0, 0.0, 0.41]), yaws, flat).any()
    task = make_task(settings, GRID)
    for position in task.positions:
        np.testing.assert_allclose(position.yaws, [0.0])
        np.testing.assert_allclose(np.sort(position.left_out_yaws), np.radians([-90.0, 90.0]))
    with pytest.raises(NoFeasibleBase, match="wrist on a table"):
        make_task(dataclasses.replace(settings, grasp_yaws_deg=(90.0,)), GRID)
