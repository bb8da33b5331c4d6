"""Whole-body differential-IK controller (mink QP) that tracks a TCP goal pose.

The slave side of the telemanipulation chain: every control period it solves a QP
for joint velocities that move the controlled frame (the TCP, or `arm_7_link`)
toward a goal pose in `base_footprint`, subject to joint position limits, joint
velocity limits (the URDF's) and self-collision avoidance between the forearm and
gripper and the base, torso and head. It integrates its own joint command (like
PAL's whole-body controller) and hands it to the position servos; the lift is
frozen or solved for.

Orientation and height before horizontal position. The thesis' chain held the
commanded orientation: where a goal is out of reach the TCP falls short in position
and stays level. Two ways to get that from the QP were measured (kinematic model,
1.5 s toward level goals at 0.41 m from the default posture; `benchmarks/
bench_fidelity.py` gives the recording-level figures):

- an orientation *constraint* (the frame task's three rotation rows as an equality
  of the QP): infeasible from the first period whenever the start is more than one
  period's joint speed away from the commanded orientation, which is always at
  coupling: daqp found no solution for 5 of 5 goals;
- a far higher *weight*: with position 1 : orientation 0.05 (the old default) the TCP
  tilted by 17.6° toward a goal 1.2 m out; with 1 : 10 the tilt was 0.2°, but the
  arm rose 0.10 m to stretch; weighting the height like the orientation (x, y, z =
  1, 1, 10 in the goal's frame, which is the base's when the goal is level) held it
  to 1 mm and the tilt to 0.2° while x/y fell 0.31 m short. Reachable goals are
  tracked as before (≤ 1 cm, ≤ 2° in 1 s; `tests/test_controller.py`).

Where the yaw swing drives the wrist (`arm_5`/`arm_7`) with `arm_1`/`arm_3` into
their limits, a yaw weighted like roll and pitch (1, 1, 10 : 10, 10, 10) made the QP
escape by a reconfiguration of the whole arm: replayed kinematically from the 7
worst episodes of the thesis-length sweep (the recorded joints 2 s before, the
recorded pen stream for 12 s), the TCP rose or fell by 121–699 mm and tilted up to
79°. Letting the yaw give way first (yaw 1 against roll and pitch 10) and holding
the height harder (z 30) kept it to ≤ 8 mm and ≤ 0.8° in all seven (yaw 0.3 with
z 10: ≤ 7 mm, ≤ 0.4°; yaw 1 with z 10: ≤ 46 mm). The thesis' scenario
(`scenarios/workspace_sweep.toml`) records with them; `LEVEL_HOLDING` keeps yaw 10
and z 10 for the short default sweep, which meets the height target with them (std
5.5 mm; 2.1 mm with yaw 1, z 30): with yaw 1 the table-aware best pose of its
4-minute map no longer picked the cup (4 cm and 8° short; `tests/test_pipeline.py`).

The weights are the choice: they never make the QP infeasible. They are the
recording's (`LEVEL_HOLDING`, `sim.recorder.RecordSettings`' default and
`scenarios/workspace_sweep.toml`). The class defaults stay position first (1, 1, 1
: 0.05): from the tucked home posture the level-holding weights leave the scripted
pick 15 cm and 31° short after its 2-s phases (the orientation and height terms
hold the arm in a local minimum), where position first grasps to 4 mm and 0.4°
(`tests/test_reach.py`); the simulated operator's trials were measured with them.

The model keeps the head joints, frozen at the angles the robot's head really has
(`reset`), so the self-collision constraints see the head where the scene points it.

The controller owns a separate MuJoCo model of the robot alone, rooted at
`base_footprint`, so its world frame is the base frame.
"""

from __future__ import annotations

import copy
import functools
from ctypes import c_int
from dataclasses import dataclass

import daqp
import mink
import mujoco
import numpy as np
import qpsolvers
from mink.limits.collision_avoidance_limit import compute_contact_normal_jacobian
from scipy.spatial.transform import Rotation

from itcm.errors import InvalidSetting
from itcm.robot import (
    ARM_JOINTS,
    HEAD_JOINTS,
    LIFT_JOINT,
    TCP_FRAME,
    TOOL_FRAME,
    WRIST_FRAME,
    RobotSettings,
    TiagoKinematics,
)
from itcm.transforms import norm
from sim.robot_spec import tiago_spec
from sim.scene import ASSETS

FOREARM_GEOMS = (
    "arm_4_link_collision",
    "arm_5_link_collision",
    "arm_6_link_collision",
    "gripper_palm",
    "gripper_left_finger",
    "gripper_right_finger",
)
BODY_GEOMS = (
    "base_link_collision",
    "base_cover_link_collision",
    "torso_fixed_link_collision",
    "head_1_link_collision",
    "head_2_link_collision",
)


@dataclass(frozen=True)
class ControllerSettings:
    """Whole-body controller.

    Attributes:
        rate_hz: control rate [Hz].
        frame: controlled frame, `gripper_grasp_link` (TCP) or `arm_7_link`.
        position_cost: task weights (x, y, z) [1/m] in the goal's frame (the base's
            axes for a level goal); z ≫ x, y holds the height where x/y fall short.
        orientation_cost: task weight [1/rad]; ≫ the x/y weight holds the commanded
            orientation where the goal is out of reach (measured: module docstring).
        yaw_cost: weight [1/rad] of the rotation about the controlled frame's z axis
            (a level TCP's yaw); None: `orientation_cost`. Below it, the yaw gives way
            first where the wrist meets its limits (measured: module docstring).
        posture_cost: weight of a pull toward `posture` in the null space [1/rad].
        lm_damping: Levenberg–Marquardt damping of the frame task.
        use_lift: solve for the lift too (else it is held where it is).
        velocity_scale: fraction of the URDF joint velocity limits used.
        limit_margin: distance [rad, m] kept from the joint limits, so that the servos'
            overshoot never takes a joint past its URDF limit (measured: 0.025 rad past
            a 0.02 margin on `arm_3_joint` in the thesis-length level sweep).
        collision_margin: minimum distance [m] kept between forearm/gripper and body.
        collision_detection: distance [m] under which a pair becomes a constraint.
        posture: arm posture (7,) [rad] of the null-space task.
        solver: QP solver for qpsolvers.
    """

    rate_hz: float = 50.0
    frame: str = TCP_FRAME
    position_cost: tuple[float, float, float] = (1.0, 1.0, 1.0)
    orientation_cost: float = 0.05
    yaw_cost: float | None = None
    posture_cost: float = 1e-3
    lm_damping: float = 1e-3
    use_lift: bool = False
    velocity_scale: float = 1.0
    limit_margin: float = 0.03
    collision_margin: float = 0.02
    collision_detection: float = 0.10
    posture: tuple[float, ...] = (1.2, -0.6, -1.6, 1.5, -1.2, 0.8, 0.0)
    solver: str = "daqp"

    def __post_init__(self) -> None:
        if self.frame not in (TCP_FRAME, WRIST_FRAME):
            raise InvalidSetting(f"controller frame must be {TCP_FRAME} or {WRIST_FRAME}")
        if not self.rate_hz > 0:
            raise InvalidSetting(f"controller rate must be > 0 Hz, got {self.rate_hz}")
        if len(self.posture) != 7:
            raise InvalidSetting(f"controller posture needs 7 values, got {self.posture}")


LEVEL_HOLDING = ControllerSettings(position_cost=(1.0, 1.0, 10.0), orientation_cost=10.0)
"""The recording's weights: out of reach the TCP falls short in x/y, level and at height."""


@dataclass(frozen=True)
class TrackingError:
    """Error of the controller's own state to the goal: position [m], angle [rad]."""

    position: float
    orientation: float


def ik_model(robot: RobotSettings) -> mujoco.MjModel:
    """The robot alone, base fixed at the origin, lift, arm and head joints, gripper on."""
    spec = tiago_spec(robot.urdf_path, actuated=False)
    gripper = mujoco.MjSpec.from_file(str(ASSETS / "gripper.xml"))
    spec.body(TOOL_FRAME).add_frame().attach_body(gripper.worldbody.first_body(), "gripper_", "")
    spec.site(TCP_FRAME).pos = [robot.tcp_offset, 0.0, 0.0]
    if WRIST_FRAME not in [s.name for s in spec.sites]:
        spec.body(WRIST_FRAME).add_site().name = WRIST_FRAME
    keep = {LIFT_JOINT, *ARM_JOINTS, *HEAD_JOINTS}
    for joint in list(spec.joints):
        if joint.name not in keep:
            spec.delete(joint)
    for equality in list(spec.equalities):
        spec.delete(equality)
    for tendon in list(spec.tendons):
        spec.delete(tendon)
    for actuator in list(spec.actuators):
        spec.delete(actuator)
    # mink pairs only geoms whose contype/conaffinity let them touch; in the scene the
    # robot never collides with itself (the controller keeps it apart), here it must.
    for geom in spec.geoms:
        if geom.contype:
            geom.conaffinity = geom.contype
    return spec.compile()


@functools.lru_cache(maxsize=4)
def _compiled_ik_model(robot: RobotSettings) -> mujoco.MjModel:
    """`ik_model(robot)`, compiled once per process and robot (a trial's controller is
    made anew for each trial: the compile cost 17 ms of its 26, a copy costs 6). Never
    handed out: each controller takes a copy (`mj_copyModel`), which it may change.
    The URDF is read at the first call; a file changed later in the process is not
    read again."""
    return ik_model(robot)


class WholeBodyController:
    """Tracks `T_base_goal` of the controlled frame with a mink QP per period."""

    def __init__(
        self, settings: ControllerSettings | None = None, robot: RobotSettings | None = None
    ) -> None:
        self.settings = s = settings or ControllerSettings()
        self.dt = 1.0 / s.rate_hz
        self.model = copy.copy(_compiled_ik_model(robot or RobotSettings()))
        m = self.model
        self.configuration = mink.Configuration(m)
        self._site = int(m.site(s.frame).id)
        self._qadr = {
            n: int(m.joint(n).qposadr[0]) for n in (LIFT_JOINT, *ARM_JOINTS, *HEAD_JOINTS)
        }
        self._arm = np.array([self._qadr[n] for n in ARM_JOINTS])
        self._head = np.array([self._qadr[n] for n in HEAD_JOINTS])
        self._lift = self._qadr[LIFT_JOINT]
        for name in (*HEAD_JOINTS, *([] if s.use_lift else [LIFT_JOINT])):
            m.jnt_limited[m.joint(name).id] = 0  # frozen where it is: no margin moves it
        margin = s.limit_margin + 1e-9
        self._lower = np.full(m.nq, -np.inf)
        self._upper = np.full(m.nq, np.inf)
        for name, adr in self._qadr.items():
            if not m.jnt_limited[m.joint(name).id]:
                continue
            lo, hi = m.joint(name).range
            self._lower[adr], self._upper[adr] = lo + margin, hi - margin
        self.task = mink.FrameTask(
            frame_name=s.frame,
            frame_type="site",
            position_cost=np.asarray(s.position_cost),
            orientation_cost=np.array(
                [
                    s.orientation_cost,
                    s.orientation_cost,
                    s.orientation_cost if s.yaw_cost is None else s.yaw_cost,
                ]
            ),
            lm_damping=s.lm_damping,
        )
        dof = {n: int(m.joint(n).dofadr[0]) for n in (LIFT_JOINT, *HEAD_JOINTS)}
        posture_cost = np.full(m.nv, s.posture_cost)
        posture_cost[list(dof.values())] = 0.0
        self.posture = mink.PostureTask(m, cost=posture_cost)
        q_posture = np.zeros(m.nq)
        q_posture[self._arm] = s.posture
        self.posture.set_target(q_posture)
        velocities = {n: s.velocity_scale * v for n, v in _urdf_velocity_limits(robot).items()}
        self.limits = [
            mink.ConfigurationLimit(m, min_distance_from_limits=s.limit_margin),
            mink.VelocityLimit(m, velocities),
            mink.CollisionAvoidanceLimit(
                m,
                geom_pairs=[(list(FOREARM_GEOMS), list(BODY_GEOMS))],
                minimum_distance_from_collisions=s.collision_margin,
                collision_detection_distance=s.collision_detection,
            ),
        ]
        frozen = [dof[n] for n in HEAD_JOINTS] + ([] if s.use_lift else [dof[LIFT_JOINT]])
        self.constraints = [mink.DofFreezingTask(m, dof_indices=frozen)]
        self._qp = _IkProblem(self, damping=1e-6)

    def reset(self, lift: float, q_arm: np.ndarray, head: np.ndarray | None = None) -> None:
        """Start from the measured state: lift [m], arm (7,) [rad], head (2,) [rad].

        The head stays where it is given (default 0, 0) until the next reset. A joint
        closer to a limit than `limit_margin` starts from the margin's edge (the servo
        then pulls it in), so the first QP is feasible.
        """
        q = self.configuration.q.copy()
        q[self._lift] = lift
        q[self._arm] = q_arm
        q[self._head] = np.zeros(2) if head is None else head
        self.configuration.update(np.clip(q, self._lower, self._upper))

    @property
    def q_arm(self) -> np.ndarray:
        """Commanded arm joints (7,) [rad] (a copy: indexed by an array)."""
        return self.configuration.data.qpos[self._arm]

    @property
    def lift(self) -> float:
        return float(self.configuration.data.qpos[self._lift])

    @property
    def head(self) -> np.ndarray:
        """Head joints (2,) [rad] of the controller's model (a copy: indexed by an array)."""
        return self.configuration.data.qpos[self._head]

    def frame_pose(self) -> np.ndarray:
        """`T_base_frame` (4, 4) of the controlled frame at the commanded joints."""
        return self.configuration.get_transform_frame_to_world(
            self.settings.frame, "site"
        ).as_matrix()

    def position_error(self, p_base_goal: np.ndarray) -> float:
        """Distance [m] of the controlled frame (the command) to a goal position (3,)
        in `base_footprint`: `error(...).position` without the rotation, read from the
        configuration's kinematics (which mink updates with every command)."""
        return norm(p_base_goal - self.configuration.data.site_xpos[self._site])

    def error(self, T_base_goal: np.ndarray) -> TrackingError:
        T = self.frame_pose()
        angle = Rotation.from_matrix(T_base_goal[:3, :3] @ T[:3, :3].T).magnitude()
        return TrackingError(self.position_error(T_base_goal[:3, 3]), float(angle))

    def step(self, T_base_goal: np.ndarray) -> None:
        """One control period toward `T_base_goal` (4, 4); updates the joint command.

        The QP is `mink.solve_ik`'s with tasks [frame, posture], the limits and the
        DOF freezing as equality (damping 1e-6), assembled by `_IkProblem`."""
        goal = np.empty(7)  # `mink.SE3.from_matrix`'s wxyz_xyz, without its copies
        mujoco.mju_mat2Quat(goal[:4], T_base_goal[:3, :3].ravel())
        goal[4:] = T_base_goal[:3, 3]
        self.task.transform_target_to_world = mink.SE3(goal)
        self.configuration.integrate_inplace(self._qp.velocity(), self.dt)


class _IkProblem:
    """The controller's QP, the same arrays as `mink.build_ik` gives and solved as
    qpsolvers' DAQP interface solves it, bit for bit (`tests/test_controller.py`).

    Why not `mink.solve_ik` itself: it rebuilds every part each period, and at 50 Hz
    that generic assembly (Python per task and per limit, stacking, qpsolvers'
    problem and solution objects) cost more than the physics (measured in a
    recording: 256 µs of the controller's period, 43 µs of it in qpsolvers and DAQP,
    against 162 µs of physics; now ≈ 125 µs). Here the parts that never change for
    this controller are built once, from mink's own objects, when the controller is
    made (the tasks' costs and the limits are not read again): the posture task's
    weighted Jacobian, the rows of the position and velocity limits and the velocity
    bounds, the DOF freezing equality. Per period only the frame task (mink's
    `compute_qp_residual`), the posture error, the position-limit bounds and the
    collision rows are computed, in mink's arithmetic. `mink.Configuration.
    check_limits`, which `solve_ik` calls first, is left out: without `safety_break`
    it only logs.
    """

    def __init__(self, controller: WholeBodyController, damping: float) -> None:
        c = controller
        m, dt = c.model, c.dt
        if (m.jnt_type == mujoco.mjtJoint.mjJNT_BALL).any():
            raise InvalidSetting("the controller's model must have no ball joints")
        self.configuration, self.dt, self.solver = c.configuration, dt, c.settings.solver
        self.frame, self.posture = c.task, c.posture
        self.position, velocity, self.collision = c.limits
        self.damping = damping
        self.model, self.nv = m, m.nv
        # the posture task's weighted Jacobian: cost · I (mink's `_weighted_residual`)
        self._W = np.zeros((6 + m.nv, m.nv))
        self._W[6:] = self.posture.cost[:, None] * np.eye(m.nv)
        self._e = np.zeros(6 + m.nv)
        self._posture_error = np.empty(m.nv)
        self._dq_max, self._dq_min = np.empty(m.nv), np.empty(m.nv)
        P, Pv = self.position.projection_matrix, velocity.projection_matrix
        G_fixed = np.vstack([P, -P, Pv, -Pv])
        h_velocity = np.hstack([dt * velocity.limit, dt * velocity.limit])
        (freeze,) = c.constraints
        A = freeze.compute_jacobian(c.configuration)
        b = -freeze.gain * freeze.compute_error(c.configuration)
        self._npos = 2 * len(self.position.indices)
        self._ncol = self.collision.max_num_contacts
        self._nineq = len(G_fixed) + self._ncol
        # DAQP's constraint matrix: inequalities, then the equalities (qpsolvers' order)
        self._A = np.zeros((self._nineq + len(A), m.nv))
        self._A[: len(G_fixed)] = G_fixed
        self._A[self._nineq :] = A
        self._bupper = np.empty(len(self._A))
        self._bupper[self._npos : len(G_fixed)] = h_velocity
        self._bupper[self._nineq :] = b
        self._blower = np.full(len(self._A), -1e30)
        self._sense = np.zeros(len(self._A), dtype=c_int)
        self._sense[self._nineq :] = 5  # equality
        self._collision_rows = slice(self._nineq - self._ncol, self._nineq)
        pairs = np.array(self.collision.geom_id_pairs, dtype=int).reshape(-1, 2)
        if not (m.geom_rbound[pairs] > 0).all():
            raise InvalidSetting("the controller's collision geoms must be bounded (no planes)")
        self._pairs = [(int(g1), int(g2)) for g1, g2 in pairs]
        self._g1, self._g2 = pairs[:, 0], pairs[:, 1]
        bound = m.geom_rbound[self._g1] + m.geom_rbound[self._g2]
        bound = bound + self.collision.collision_detection_distance
        self._bound_sq = bound * bound
        self._fromto, self._normal = np.empty(6), np.empty(3)
        self._jac1, self._jac2 = np.empty((3, m.nv)), np.empty((3, m.nv))

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The QP at the configuration now, as DAQP takes it: `H` (nv, nv), `c` (nv,),
        the constraint rows `A` (m, nv) (`G`, then the equality rows) and their upper
        bounds (m,) (`h`, then `b`); `A` and the bounds are this object's buffers,
        rewritten by the next call."""
        conf, m, nv = self.configuration, self.model, self.nv
        W, e = self._W, self._e
        W[:6], e[:6], mu_frame = self.frame.compute_qp_residual(conf)
        q = conf.data.qpos
        mujoco.mj_differentiatePos(m, self._posture_error, 1.0, self.posture.target_q, q)
        e[6:] = self.posture.cost * (-self.posture.gain * self._posture_error)
        mu_posture = self.posture.lm_damping * float(e[6:] @ e[6:])
        H = W.T @ W
        c = -(e @ W)
        H.flat[:: nv + 1] += self.damping + (0.0 + mu_frame + mu_posture)
        A, bupper = self._A, self._bupper  # DAQP leaves its inputs as they are
        limit, n = self.position, self._npos // 2
        mujoco.mj_differentiatePos(m, self._dq_max, 1.0, q, limit.upper)
        mujoco.mj_differentiatePos(m, self._dq_min, 1.0, limit.lower, q)
        bupper[:n] = limit.gain * self._dq_max[limit.indices]
        bupper[n : 2 * n] = limit.gain * self._dq_min[limit.indices]
        self._collisions(A[self._collision_rows], bupper[self._collision_rows])
        return H, c, A, bupper

    def _collisions(self, G: np.ndarray, h: np.ndarray) -> None:
        """`mink.CollisionAvoidanceLimit.compute_qp_inequalities` into the rows `G`
        (pairs, nv) and bounds `h` (pairs,): the same bounding-sphere broadphase and
        per-pair rows (mink's `compute_contact_normal_jacobian`), without its per-call
        buffers."""
        limit, m, data = self.collision, self.model, self.configuration.data
        distmax = limit.collision_detection_distance
        min_dist = limit.minimum_distance_from_collisions
        G[:] = 0.0
        h[:] = np.inf
        diff = data.geom_xpos[self._g1] - data.geom_xpos[self._g2]
        near = np.flatnonzero(np.einsum("ij,ij->i", diff, diff) <= self._bound_sq)
        fromto = self._fromto
        for k in near.tolist():
            g1, g2 = self._pairs[k]
            dist = mujoco.mj_geomDistance(m, data, g1, g2, distmax, fromto)
            if abs(dist - distmax) < 1e-12:  # farther than distmax
                continue
            row = compute_contact_normal_jacobian(
                m, data, g1, g2, fromto, self._normal, self._jac1, self._jac2
            )
            if dist > min_dist:
                h[k] = (limit.gain * (dist - min_dist) / self.dt) + limit.bound_relaxation
            else:
                h[k] = limit.bound_relaxation
            G[k] = (-1.0 if dist >= 0 else 1.0) * row

    def velocity(self) -> np.ndarray:
        """The QP's joint velocity (nv,) at the configuration now [rad/s, m/s].

        Raises:
            mink.NoSolutionFound: the solver found none (as `mink.solve_ik`).
        """
        H, c, A, bupper = self.arrays()
        if self.solver == "daqp":  # qpsolvers' DAQP call, without its problem objects
            x, _, exitflag, _ = daqp.solve(H, c, A, bupper, self._blower, self._sense)
            found = exitflag > 0
        else:
            k = self._nineq
            problem = qpsolvers.Problem(H, c, A[:k], bupper[:k], A[k:], bupper[k:])
            solution = qpsolvers.solve_problem(problem, solver=self.solver)
            x, found = solution.x, solution.found
        if not found:
            raise mink.NoSolutionFound(self.solver)
        return x / self.dt


@functools.lru_cache(maxsize=4)
def _urdf_velocity_limits(robot: RobotSettings | None) -> dict[str, float]:
    """Joint velocity limits [rad/s, m/s] of the lift and arm, from the URDF (read once
    per process and robot, as `_compiled_ik_model`; callers do not change the dict)."""
    kin = TiagoKinematics(robot)
    return {
        n: float(kin.model.velocityLimit[kin.model.joints[kin.model.getJointId(n)].idx_v])
        for n in (LIFT_JOINT, *ARM_JOINTS)
    }
