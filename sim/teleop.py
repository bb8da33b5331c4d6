"""The one teleoperation loop: operator → master → whole-body controller → physics → sinks.

Everything that drives the robot (the recording sweep, the reach check, the film,
the simulated human operator, the gymnasium environment) goes through
`TeleopLoop`. Per operator update the loop builds a `Percept` (what an operator
can know at that instant) and asks the operator for the pen samples of the next
window at the master's rate; the master maps them (clutch, scaling, filter) onto
slave goals, the slave steps the controller, servos and physics once per control
period, and every sink sees each period.

Frames: pen poses `T_m_pen` in the master frame; goals and robot poses in
`base_footprint` unless a name says `world`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from types import TracebackType
from typing import Protocol, Self

import numpy as np

from itcm.errors import InvalidSetting
from itcm.transforms import norm
from sim.master import Clutch, MasterDevice, PenSamples
from sim.physics import Physics
from sim.scene import GRIPPER_CLOSED, GRIPPER_OPEN
from sim.slave import Slave


@dataclass(frozen=True)
class MasterState:
    """The master device as the operator's hand feels it.

    Attributes:
        T_m_pen: (4, 4) pen pose of the last sample [m].
        coupled: coupling (clutch) button held.
        gripper: gripper button held.
        force_m: (3,) force rendered at the pen, in the master frame [N]: the
            slave's contact force, scaled (the Touch renders forces, no torques).
    """

    T_m_pen: np.ndarray
    coupled: bool
    gripper: bool
    force_m: np.ndarray


@dataclass(frozen=True)
class CameraFrame:
    """One head-camera image and what the renderer knows of it.

    Attributes:
        rgb: (H, W, 3) uint8 image.
        segmentation: (H, W, 2) int32 (object id, object type) per pixel, MuJoCo's
            segmentation rendering; -1 where nothing is seen.
        fovy: vertical field of view [rad].
        T_base_cam: (4, 4) pose of the optical frame (z forward, y down) in
            `base_footprint`.
    """

    rgb: np.ndarray
    segmentation: np.ndarray
    fovy: float
    T_base_cam: np.ndarray


@dataclass(frozen=True)
class Truth:
    """The simulator's ground truth, for scripted operators, sinks and tests only.

    A simulated human operator must not read it: it knows the world through
    `Percept.camera` and `Percept.master` alone.

    Attributes:
        T_base_tcp: (4, 4) TCP pose in `base_footprint` [m].
        T_base_cup: (4, 4) cup pose in `base_footprint` [m]; None in a scene without
            furniture (no cup).
        q: (17,) robot joint positions in `sim.physics.ROBOT_JOINTS` order.
        goal_error: distance [m] of the controlled frame (the controller's command) to
            the slave's current goal: the lag a sweeping operator feels for.
    """

    T_base_tcp: np.ndarray
    T_base_cup: np.ndarray | None
    q: np.ndarray
    goal_error: float = 0.0


@dataclass(frozen=True)
class Percept:
    """What the loop hands an operator at one update.

    Attributes:
        t: simulated time [s].
        master: the master device's state.
        camera: the head-camera frame, or None when perception rendering is off.
        truth: ground truth (see `Truth` for who may read it).
    """

    t: float
    master: MasterState
    camera: CameraFrame | None
    truth: Truth


class Operator(Protocol):
    """Anything that holds the pen: a sweep, a scripted replay, a simulated human.

    `act` is called once per operator update (every `1 / update_hz` s of simulated
    time) with what can be perceived then; it returns the pen samples for the
    times `t` (the master-rate grid of the next window).
    """

    update_hz: float

    def act(self, percept: Percept, t: np.ndarray) -> PenSamples: ...

    @property
    def finished(self) -> bool: ...


class Sink(Protocol):
    """Receives every control period of the loop (bags, video, live metrics)."""

    def period(self, loop: TeleopLoop) -> None: ...

    def close(self) -> None: ...


@dataclass(frozen=True)
class LoopSettings:
    """What the loop renders and feeds back (a scenario's `[loop]` table).

    Attributes:
        perception: render the head camera (RGB and segmentation) for the operator at
            every operator update; off, `Percept.camera` is None.
        perception_rgb: with perception, render the RGB image too; off, `rgb` is an
            empty (0, 0, 3) array (an operator that reads the segmentation only saves
            the RGB frame, several times the cost of a segmentation frame with the
            lamp's shadows in software GL).
        force_scale: master force per slave contact force [N/N]. 0.1 maps the ~30 N a
            firm push of the arm on the table gives onto the Touch's 3.3 N (chosen here,
            the thesis gives no figure).
        force_limit: largest force the master renders [N]: the Geomagic Touch's maximum
            exertable force, 3.3 N (its data sheet).
    """

    perception: bool = False
    perception_rgb: bool = True
    force_scale: float = 0.1
    force_limit: float = 3.3

    def __post_init__(self) -> None:
        if not (self.force_scale >= 0 and self.force_limit >= 0):
            raise InvalidSetting(f"loop force_scale and force_limit must be ≥ 0: {self}")


@dataclass(frozen=True)
class LoopState:
    """A snapshot of the loop for `TeleopLoop.restore` (the operator keeps its own).

    Attributes:
        physics: `Physics.get_state()` (flat).
        controller_q: the controller's commanded configuration (its model's nq,).
        hold: (4, 4) the slave's goal while uncoupled.
        goal: (4, 4) the last goal sent.
        periods: control periods run since the loop started.
        master: the master's state then.
        clutch: the master's indexing state then.
    """

    physics: np.ndarray
    controller_q: np.ndarray
    hold: np.ndarray
    goal: np.ndarray
    periods: int
    master: MasterState
    clutch: Clutch


class TeleopLoop:
    """The one loop: operator → master → whole-body controller → physics → sinks.

    Per operator update (every `1 / operator.update_hz` s) the loop asks the operator
    for the pen samples of the next window, on the master-rate grid
    `start + (k + j / n) · dt` (period k, sample j of the n per period, dt the
    control period). The master maps the samples at the start of each period onto
    goals (clutch: uncoupled holds the last coupled goal, or the measured TCP pose at
    the start; with the master's `indexing`, a re-coupling goes on from the held
    goal), the gripper button commands the fingers, and the slave runs one
    control period per goal; after each period every sink's `period(loop)` is
    called, the loop's state then being that period's (`periods`, `stamp_ns`,
    `goal`, `period_pen`, `window_end`).

    Args:
        operator: holds the pen; `update_hz` must divide the control rate.
        master: the pen device and its mapping.
        slave: the controller and the physics it drives (starts from where they are).
        sinks: each sees every control period.
        settings: perception rendering and force feedback.
        start: the loop's clock [s] at its first period (a recording shard's start);
            stamps and operator times are on this clock.
    """

    def __init__(
        self,
        operator: Operator,
        master: MasterDevice,
        slave: Slave,
        sinks: Sequence[Sink] = (),
        settings: LoopSettings | None = None,
        start: float = 0.0,
    ) -> None:
        self.operator, self.master, self.slave = operator, master, slave
        self.physics: Physics = slave.physics
        self.sinks = tuple(sinks)
        self.settings = settings or LoopSettings()
        self.start = float(start)
        self.dt = slave.controller.dt
        self.samples_per_period = _ratio(master.settings.rate_hz * self.dt, "master rate", "period")
        self.periods_per_update = _ratio(
            1.0 / (operator.update_hz * self.dt), "control rate", "operator update"
        )
        self.periods = 0
        self.hold = slave.controller.frame_pose()  # the controlled frame (TCP or wrist)
        self.goal = self.hold.copy()
        self.clutch = Clutch()
        self.window_pen: PenSamples | None = None
        self.window_end = False
        self._k = 0  # period within the window
        self._in_sinks = False  # the sinks of a period are being called
        self._period_truth: Truth | None = None  # their shared `truth()`
        # before the first update: pen level at the workspace centre, buttons released
        self._pen = MasterState(np.eye(4), False, False, np.zeros(3))

    # -- clock -----------------------------------------------------------------
    @property
    def time(self) -> float:
        """The loop's clock [s] after the periods run so far."""
        return self.start + self.periods * self.dt

    @property
    def stamp_ns(self) -> int:
        """`time` in integer nanoseconds (bag stamps)."""
        return round(self.time * 1e9)

    # -- what can be perceived --------------------------------------------------
    @property
    def period_pen(self) -> PenSamples:
        """The master samples of the period just run (`samples_per_period` of them)."""
        if self.window_pen is None:
            raise InvalidSetting("no period has run yet")
        n = self.samples_per_period
        return self.window_pen.at(slice((self._k) * n, (self._k + 1) * n))

    def force_m(self) -> np.ndarray:
        """(3,) force rendered at the pen [N] in the master frame (= `base_footprint`'s
        axes): the slave's contact force on arm and gripper, scaled and limited."""
        s = self.settings
        f = self.physics.base_pose()[:3, :3].T @ self.physics.arm_contact_force()
        f *= s.force_scale
        size = norm(f)
        return f * (s.force_limit / size) if size > s.force_limit else f

    def master_state(self) -> MasterState:
        """The master as the hand feels it now (last pen sample, buttons, force)."""
        return MasterState(
            self._pen.T_m_pen.copy(), self._pen.coupled, self._pen.gripper, self.force_m()
        )

    def truth(self) -> Truth:
        """The simulator's ground truth now (copies); within a period's sinks, one
        `Truth` made at the first call and handed to every sink (read, not changed)."""
        if self._period_truth is not None:
            return self._period_truth
        p = self.physics
        cup = p.in_base(p.cup_pose()) if p.settings.furniture else None
        goal_error = self.slave.controller.position_error(self.hold[:3, 3])
        truth = Truth(p.in_base(p.tcp_pose()), cup, p.joint_positions(), goal_error)
        if self._in_sinks:
            self._period_truth = truth
        return truth

    def camera(self) -> CameraFrame:
        """The head camera now: RGB, segmentation, field of view, pose in the base."""
        p = self.physics
        return CameraFrame(
            rgb=p.render() if self.settings.perception_rgb else np.zeros((0, 0, 3), np.uint8),
            segmentation=p.render_segmentation(),
            fovy=math.radians(p.settings.camera.fovy_deg),
            T_base_cam=p.in_base(p.camera_pose()),
        )

    def percept(self) -> Percept:
        return Percept(
            t=self.time,
            master=self.master_state(),
            camera=self.camera() if self.settings.perception else None,
            truth=self.truth(),
        )

    # -- running ---------------------------------------------------------------
    def update(self, max_periods: int | None = None) -> int:
        """One operator update: its window of periods (at most `max_periods`); returns
        the number of periods run."""
        n = (
            self.periods_per_update
            if max_periods is None
            else min(max_periods, self.periods_per_update)
        )
        per = self.samples_per_period
        t = self.start + (self.periods + np.arange(n * per) / per) * self.dt
        pen = self.operator.act(self.percept(), t)
        if pen.t.shape != t.shape:
            raise InvalidSetting(
                f"operator gave {pen.t.shape[0]} pen samples for {t.shape[0]} times"
            )
        at_control = pen.at(slice(None, None, per))
        goals, self.clutch = self.master.map_window(at_control, self.hold, self.clutch)
        self.hold = goals[-1]
        self.window_pen = pen
        physics = self.physics
        for k in range(n):
            self._k, self.window_end, self.goal = k, k == n - 1, goals[k]
            physics.set_gripper(
                GRIPPER_CLOSED if at_control.gripper[k] else GRIPPER_OPEN, teleport=False
            )
            self.slave.step(goals[k])
            self.periods += 1
            self._in_sinks = True
            try:
                for sink in self.sinks:
                    sink.period(self)
            finally:
                self._in_sinks, self._period_truth = False, None
        T_last = pen.at(slice(-1, None)).poses()[0]
        self._pen = MasterState(T_last, bool(pen.coupled[-1]), bool(pen.gripper[-1]), np.zeros(3))
        return n

    def run(self, seconds: float) -> float:
        """Run for `seconds` [s] of simulated time (whole control periods), or until the
        operator is finished; returns the seconds run."""
        left = round(seconds / self.dt)
        done = 0
        while left > 0 and not self.operator.finished:
            n = self.update(left)
            left -= n
            done += n
        return done * self.dt

    # -- snapshots ---------------------------------------------------------------
    def snapshot(self) -> LoopState:
        """The loop's state now (physics, controller, clutch, clock, master)."""
        return LoopState(
            physics=self.physics.get_state(),
            controller_q=self.slave.controller.configuration.q.copy(),
            hold=self.hold.copy(),
            goal=self.goal.copy(),
            periods=self.periods,
            master=self._pen,
            clutch=self.clutch,
        )

    def restore(self, state: LoopState) -> None:
        """Go back to a `snapshot`: the loop continues exactly as it did from there."""
        self.physics.set_state(state.physics)
        self.slave.controller.configuration.update(state.controller_q.copy())
        self.hold, self.goal = state.hold.copy(), state.goal.copy()
        self.periods, self._pen, self.clutch = state.periods, state.master, state.clutch

    # -- sinks -------------------------------------------------------------------
    def close(self) -> None:
        """Close every sink (in order; all are closed even if one fails)."""
        errors = []
        for sink in self.sinks:
            try:
                sink.close()
            except BaseException as err:
                errors.append(err)
        if errors:
            raise errors[0]

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


def _ratio(value: float, what: str, per: str) -> int:
    """`value` as a whole number ≥ 1, else `InvalidSetting` naming the rates."""
    n = round(value)
    if n < 1 or abs(value - n) > 1e-9:
        raise InvalidSetting(
            f"the {what} must give a whole number of samples per {per}, got {value}"
        )
    return n
