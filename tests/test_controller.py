"""Whole-body controller: level goals tracked in the physics; out of reach, the TCP
stays level and at height while the position falls short; the head is where it is."""

from __future__ import annotations

import mink
import numpy as np
import pytest
import qpsolvers

from itcm.errors import InvalidSetting
from itcm.grid import matrix_from_rpy
from itcm.robot import ARM_JOINTS, HEAD_JOINTS, LIFT_JOINT
from sim.commands.record import record_settings
from sim.controller import LEVEL_HOLDING, ControllerSettings, WholeBodyController
from sim.physics import Physics
from sim.scene import SceneSettings
from sim.slave import Slave
from tests.paths import SCENARIOS

FREE_SPACE = SceneSettings(furniture=False, base_pose=(0.0, 0.0, 0.0))
LIFT = FREE_SPACE.lift
HEIGHT = 0.41  # the recording filter's TCP height [m]


@pytest.fixture(scope="module")
def physics():
    p = Physics(FREE_SPACE)
    yield p
    p.close()


def _level_goals(xyyaw: np.ndarray) -> np.ndarray:
    """Level goals (N, 4, 4) at the filter height from (N, 3) x [m], y [m], yaw [rad]."""
    T = np.tile(np.eye(4), (len(xyyaw), 1, 1))
    T[:, :3, :3] = matrix_from_rpy(np.column_stack([np.zeros((len(xyyaw), 2)), xyyaw[:, 2]]))
    T[:, :2, 3] = xyyaw[:, :2]
    T[:, 2, 3] = HEIGHT
    return T


def _tilt(T: np.ndarray) -> float:
    """Angle [rad] between the frame's z axis and the base's."""
    return float(np.arccos(np.clip(T[2, 2], -1.0, 1.0)))


def _reachable_level_goals(rng, n):
    """Random level goals in front of the robot that the controller's own model reaches
    from its posture (run to convergence: ≤ 1 mm, ≤ 0.1°), each with the joints that
    reach it."""
    controller = WholeBodyController()
    found = []
    while len(found) < n:
        (T,) = _level_goals(rng.uniform([0.3, -0.6, -1.2], [0.9, 0.6, 1.2], (1, 3)))
        controller.reset(LIFT, np.array(controller.settings.posture))
        for _ in range(200):
            controller.step(T)
        e = controller.error(T)
        if e.position < 1e-3 and e.orientation < np.radians(0.1):
            found.append((controller.q_arm, T))
    return found


def test_reachable_level_goals_tracked_within_1cm_2deg_in_1s(physics, kin, rng):
    worst = np.zeros(2)
    for q_goal, T_goal in _reachable_level_goals(rng, 20):
        start = np.clip(q_goal + rng.uniform(-0.2, 0.2, 7), kin.arm_lower, kin.arm_upper)
        physics.set_joints({LIFT_JOINT: LIFT} | dict(zip(ARM_JOINTS, start, strict=True)))
        physics.forward()
        slave = Slave(physics, LEVEL_HOLDING)
        position, _ = slave.hold(T_goal, 1.0)
        tilt = _tilt(physics.in_base(physics.tcp_pose()))
        worst = np.maximum(worst, [position, tilt])
    assert worst[0] <= 0.01, worst
    assert worst[1] <= np.radians(2.0), worst


def test_out_of_reach_the_position_falls_short_and_the_tcp_stays_level(physics, kin, rng):
    """From a reached level pose, the goal pushed 0.5 m further from the shoulder."""
    shoulder = kin.shoulder_position(LIFT)
    for q_goal, T_reached in _reachable_level_goals(rng, 5):
        out = T_reached[:3, 3] - shoulder
        out[2] = 0.0
        T_goal = T_reached.copy()
        T_goal[:3, 3] += 0.5 * out / np.linalg.norm(out)
        physics.set_joints({LIFT_JOINT: LIFT} | dict(zip(ARM_JOINTS, q_goal, strict=True)))
        physics.forward()
        slave = Slave(physics, LEVEL_HOLDING)
        position, _ = slave.hold(T_goal, 2.0)
        T = physics.in_base(physics.tcp_pose())
        where = (T_goal[:3, 3], T[:3, 3], np.degrees(_tilt(T)))
        assert position > 0.1, where
        assert _tilt(T) <= np.radians(3.0), where
        assert abs(T[2, 3] - HEIGHT) <= 0.01, where


def test_the_old_weights_tilt_the_tcp_out_of_reach(physics):
    """The measured reason for the weights: position 1 : orientation 0.05 gives way."""
    (T_goal,) = _level_goals(np.array([[1.3, -0.2, 0.0]]))
    physics.reset()
    Slave(physics, LEVEL_HOLDING).hold(_level_goals(np.array([[0.7, -0.2, 0.0]]))[0], 2.0)
    old = ControllerSettings()  # position first, the class default
    Slave(physics, old).hold(T_goal, 2.0)
    assert _tilt(physics.in_base(physics.tcp_pose())) > np.radians(10.0)


def test_at_the_wrist_limits_the_yaw_gives_way_not_the_height():
    """A state of the thesis-length sweep (arm_5 and arm_7 at their limits, TCP level at
    (0.69, -0.25) m): the yaw turned on by 2 rad at the edge operator's 1 rad/s. With
    the yaw weighted like roll and pitch (`LEVEL_HOLDING`) the QP reconfigured the arm
    and the TCP rose by 0.2 m and tilted 17°; with the thesis scenario's weights (yaw
    1, z 30) the yaw falls short."""
    q0 = np.array([1.883, -0.645, 1.392, 1.071, -2.063, 0.486, -2.064])
    thesis = record_settings(str(SCENARIOS / "workspace_sweep.toml")).controller
    assert thesis.yaw_cost < thesis.orientation_cost
    results = {}
    for name, settings in (("like roll", LEVEL_HOLDING), ("yaw first", thesis)):
        controller = WholeBodyController(settings)
        controller.reset(LIFT, q0)
        yaw0 = np.arctan2(*controller.frame_pose()[[1, 0], 0])
        rise, tilt = 0.0, 0.0
        for k in range(200):  # 4 s at 50 Hz: 2 s of turning, 2 s held
            (T_goal,) = _level_goals(np.array([[0.691, -0.245, yaw0 + min(k / 50, 2.0)]]))
            controller.step(T_goal)
            T = controller.frame_pose()
            rise, tilt = max(rise, abs(T[2, 3] - HEIGHT)), max(tilt, _tilt(T))
        results[name] = (rise, tilt, controller.error(T_goal).orientation)
    assert results["like roll"][0] > 0.1, results
    assert results["yaw first"][0] <= 0.01, results
    assert results["yaw first"][1] <= np.radians(2.0), results
    assert results["yaw first"][2] > 0.5, results  # the yaw gave way


def test_the_controller_sees_the_head_where_the_scene_points_it(physics):
    physics.reset()
    head = np.array([0.6, -0.5])  # turned right and down, as at a task on the right
    physics.set_joints(dict(zip(HEAD_JOINTS, head, strict=True)))
    physics.forward()
    slave = Slave(physics)
    np.testing.assert_allclose(slave.controller.head, head, atol=1e-12)
    model, data = slave.controller.model, slave.controller.configuration.data
    for body in ("head_2_link", "xtion_rgb_optical_frame"):
        T = np.eye(4)
        T[:3, :3] = data.xmat[model.body(body).id].reshape(3, 3)
        T[:3, 3] = data.xpos[model.body(body).id]
        np.testing.assert_allclose(T, physics.in_base(physics.body_pose(body)), atol=1e-9)


def test_lift_frozen_unless_solved_for(physics):
    T_goal = np.eye(4)
    T_goal[:3, 3] = [0.6, -0.3, 1.0]  # high: the lift helps
    heights = {}
    for use_lift in (False, True):
        physics.reset()
        slave = Slave(physics, ControllerSettings(use_lift=use_lift))
        slave.hold(T_goal, 2.0)
        heights[use_lift] = slave.controller.lift
    assert heights[False] == pytest.approx(LIFT, abs=1e-9)
    assert heights[True] > LIFT + 0.02


def test_the_qp_is_mink_s_bit_for_bit(rng):
    """The controller's own QP assembly against `mink.build_ik` and `mink.solve_ik`
    (what it replaced), run by a twin controller beside it: the same arrays every
    period and the same commanded joints, to the last bit, along runs toward goals in
    reach, out of reach and against the body, under both weights and with the lift
    solved for (collision rows and position limits active in some periods)."""
    goals = _level_goals(np.array([[0.6, -0.3, 0.3], [1.4, 0.2, 0.0], [0.1, -0.25, 1.0]]))
    goals[2, 2, 3] = 0.2  # beside the base, below the arm: the collision rows act
    active = {"collision": 0, "position limit": 0}
    for settings in (LEVEL_HOLDING, ControllerSettings(use_lift=True)):
        ours, twin = WholeBodyController(settings), WholeBodyController(settings)
        conf = twin.configuration
        args = (conf, [twin.task, twin.posture], twin.dt)
        kwargs = {"damping": 1e-6, "limits": twin.limits, "constraints": twin.constraints}
        pairs = twin.limits[2].max_num_contacts
        limit_rows = 2 * len(twin.limits[0].indices)
        for T_goal in goals:
            q0 = np.array(settings.posture) + rng.uniform(-0.3, 0.3, 7)
            ours.reset(LIFT, q0)
            twin.reset(LIFT, q0)
            for _ in range(60):
                twin.task.set_target(mink.SE3.from_matrix(T_goal))
                problem = mink.build_ik(*args, **kwargs)
                ours.task.set_target(mink.SE3.from_matrix(T_goal))
                H, c, A, b = ours._qp.arrays()
                k = len(problem.h)
                for mine, theirs in ((H, problem.P), (c, problem.q), (A[:k], problem.G)):
                    assert mine.tobytes() == theirs.tobytes()
                assert A[k:].tobytes() == problem.A.tobytes()
                assert b.tobytes() == np.concatenate([problem.h, problem.b]).tobytes()
                solution = qpsolvers.solve_problem(problem, solver=settings.solver)
                active["collision"] += bool(np.isfinite(problem.h[-pairs:]).any())
                active["position limit"] += bool((solution.z[:limit_rows] > 0).any())
                conf.integrate_inplace(mink.solve_ik(*args, settings.solver, **kwargs), twin.dt)
                ours.step(T_goal)
                assert ours.configuration.q.tobytes() == conf.q.tobytes()
    assert min(active.values()) > 0, active


def test_a_solver_other_than_daqp_is_asked_through_qpsolvers():
    controller = WholeBodyController(ControllerSettings(solver="no_such_solver"))
    with pytest.raises(qpsolvers.SolverNotFound, match="no_such_solver"):
        controller.step(controller.frame_pose())


def test_controller_settings_are_checked():
    with pytest.raises(InvalidSetting, match="frame"):
        ControllerSettings(frame="arm_tool_link")
    with pytest.raises(InvalidSetting, match="posture"):
        ControllerSettings(posture=(0.0,))


def test_controllers_share_one_compile_but_not_its_model():
    """Each controller gets its own copy of the model compiled once per robot: one that
    freezes the lift (unlimits it in its model) leaves the next one's lift limited, and
    the copy holds every array of a fresh compile, byte for byte."""
    from itcm.robot import RobotSettings
    from sim.controller import _compiled_ik_model, ik_model

    frozen = WholeBodyController(ControllerSettings(use_lift=False))
    solved = WholeBodyController(ControllerSettings(use_lift=True))
    lift = frozen.model.joint(LIFT_JOINT).id
    assert frozen.model.jnt_limited[lift] == 0 and solved.model.jnt_limited[lift] == 1
    assert _compiled_ik_model(RobotSettings()).jnt_limited[lift] == 1
    fresh, copied = ik_model(RobotSettings()), WholeBodyController().model
    arrays = [n for n in dir(fresh) if isinstance(getattr(fresh, n, None), np.ndarray)]
    assert len(arrays) > 100
    changed = {"jnt_limited"}  # the controller unlimits its frozen head and lift
    for name in arrays:
        if name not in changed:
            assert getattr(copied, name).tobytes() == getattr(fresh, name).tobytes(), name
