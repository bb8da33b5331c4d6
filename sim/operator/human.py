"""The simulated human operator: perception, mental rotation, submovements, touch, strategy.

Per update (`update_hz`, the rate at which it looks at the screen) it perceives
the gripper, the cup and the place marker in the head-camera frame, updates what
it believes, follows the strategy's phases and, when its last movement has ended,
the visuomotor delay has passed and the gripper is seen at rest, plans the next
submovement toward the phase's target through its mental rotation. It never reads
`Percept.truth`.

Frames: beliefs and targets in `base_footprint`; the pen in the master frame,
whose axes are those of `base_footprint` (the mapping of `sim.master`, with the
offset of its indexing clutch when that is on: the operator knows it from its own
clutches).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from sim.master import MasterSettings, PenSamples
from sim.operator import strategy as strat
from sim.operator.frames import FrameSettings, mental_rotation, view_yaw
from sim.operator.movement import MovementSettings, Submovement, submovement
from sim.operator.participant import Participant, ParticipantSettings
from sim.operator.perception import Perception, PerceptionSettings, SeenObject
from sim.operator.strategy import StrategySettings
from sim.operator.touch import (
    TouchSettings,
    back_off,
    felt,
    palm_contact,
    pressed_down,
    pushed_down,
)
from sim.operator.workspace import WorkspaceSettings, limit_move, recentre
from sim.teleop import CameraFrame, Percept

CUP_GRASP_BELOW_CENTRE = 0.005
"""The TCP closes 0.005 m below the cup's seen centre (0.045 m up; grasp site at 0.04 m)."""

PALM_TO_TCP = 0.0725
"""The TCP lies 0.0725 m ahead of the palm's centre along the gripper's x axis
(assets/gripper.xml: palm at 0.0475 m, TCP at 0.12 m): the operator looks at the
palm (the fingers open to either side) and knows where the fingertips are."""


@dataclass(frozen=True)
class OperatorSettings:
    """The simulated operator (a scenario's `[operator]` table).

    Attributes:
        update_hz: how often it looks and decides [Hz] (≈ 10 Hz: a visuomotor
            loop of ~100 ms; the head camera is rendered at this rate).
        participants: how participants differ.
        perception, frames, movement, workspace, touch, strategy: the models.
    """

    update_hz: float = 10.0
    participants: ParticipantSettings = field(default_factory=ParticipantSettings)
    perception: PerceptionSettings = field(default_factory=PerceptionSettings)
    frames: FrameSettings = field(default_factory=FrameSettings)
    movement: MovementSettings = field(default_factory=MovementSettings)
    workspace: WorkspaceSettings = field(default_factory=WorkspaceSettings)
    touch: TouchSettings = field(default_factory=TouchSettings)
    strategy: StrategySettings = field(default_factory=StrategySettings)


@dataclass(frozen=True)
class SceneKnowledge:
    """What the operator knows things look like: geom ids per object in the segmentation
    (`robot`: every geom of the robot, which can hide the others)."""

    gripper: tuple[int, ...]
    cup: tuple[int, ...]
    place_marker: tuple[int, ...]
    table: tuple[int, ...]
    robot: tuple[int, ...]
    cup_size: tuple[float, float] = (0.04, 0.09)
    marker_size: tuple[float, float] = (0.06, 0.001)


@dataclass
class Outcome:
    """How the trial went, as the operator saw it (the experimenter judges success).

    Attributes:
        phase_times: simulated time [s] at which each phase began (the last entry
            of a phase repeated by corrections).
        events: (time [s], phase) in order, every entry.
        gave_up: the reason when the operator stopped before finishing, else None.
        corrections: re-grasps done after a check; missed: grasps the cup did not
            come up with (seen on the table after the lift: grasped again); pushes:
            pushes felt on the cup; edge_hits: planned pen moves cut at the workspace
            edge; clutches: uncouple–re-centre–re-couple strokes (with the master's
            indexing); submovements: count (not those of re-centring).
        thinking: total mental-rotation time [s].
    """

    phase_times: dict[str, float] = field(default_factory=dict)
    events: list[tuple[float, str]] = field(default_factory=list)
    gave_up: str | None = None
    corrections: int = 0
    missed: int = 0
    pushes: int = 0
    edge_hits: int = 0
    clutches: int = 0
    submovements: int = 0
    thinking: float = 0.0


def _opposes(force: np.ndarray, move: np.ndarray) -> bool:
    """Does a felt force (3,) push back against a pen move (3,), within 60° of straight
    against it (a contact ahead of the move, not one it slides along; 60°: our guess)?"""
    n = float(np.linalg.norm(force) * np.linalg.norm(move))
    return n > 0 and float(force @ move) < -0.5 * n


class HumanOperator:
    """A simulated participant doing the pick-and-place (implements `sim.teleop.Operator`).

    Args:
        settings: the operator's models.
        participant: its drawn parameters; repetition: n ≥ 1 (for learning).
        master: the master's settings (workspace, scale, origin: what it was told).
        scene: what objects look like in the segmentation.
        seed: seeds its generator (perception noise, motor noise); an int or a tuple.
    """

    def __init__(
        self,
        settings: OperatorSettings,
        participant: Participant,
        repetition: int,
        master: MasterSettings,
        scene: SceneKnowledge,
        seed: int | tuple[int, ...],
    ) -> None:
        self.settings = settings
        self.update_hz = settings.update_hz
        self.participant = participant
        self.movement: MovementSettings = participant.movement(settings.movement, repetition)
        self.frames: FrameSettings = participant.frames(settings.frames, repetition)
        self.master = master
        self.scene = scene
        self.rng = np.random.default_rng(seed)
        objects = {
            "gripper": SeenObject(scene.gripper),
            "cup": SeenObject(scene.cup, cylinder=scene.cup_size),
            "place": SeenObject(scene.place_marker, cylinder=scene.marker_size),
        }
        self.perception = Perception(
            settings.perception, objects, scene.table, scene.robot, self.rng
        )
        self.outcome = Outcome()
        self.phase = "couple"
        self.phase_start = 0.0
        self.pen = np.zeros(3)
        self.yaw = 0.0
        self.coupled = False
        self.gripper = False
        self.sub: Submovement | None = None
        self.ready = 0.0
        self.gripper_belief: np.ndarray | None = None
        self.left_behind: np.ndarray | None = None
        self.gripper_seen = False
        self.cup: np.ndarray | None = None
        self.place_reading: tuple[CameraFrame, np.ndarray, float] | None = None
        self.place: np.ndarray | None = None
        self.a = np.array([1.0, 0.0, 0.0])
        self.held_z = 0.0
        self.enclose_pen_z = 0.0
        self.cup_looks: list[np.ndarray] = []
        self.yaw_target = 0.0
        self.psi = 0.0
        self.moved = np.inf
        self.judgement = self.perception.judgement(3)
        self.judged_at: np.ndarray | None = None
        self.approach_known = False
        self.step_in = 0.0
        self.at_edge = False
        self.retreat_way = 0
        self.offset = np.zeros(3)
        self.rest: np.ndarray | None = None
        self.clutch_step: str | None = None
        self.clutch_from = np.zeros(3)
        self._finished = False
        self._enter("couple", 0.0)

    # -- Operator protocol -------------------------------------------------
    @property
    def finished(self) -> bool:
        return self._finished

    def act(self, percept: Percept, t: np.ndarray) -> PenSamples:
        """Look, decide and return the pen samples for the window `t` (N,) [s]."""
        if not self._finished:
            self._perceive(percept)
            self._decide(percept)
        if self.sub is not None:
            position, yaw = self.sub.position(t), self.sub.yaw(t)
            self.pen, self.yaw = position[-1].copy(), float(yaw[-1])
        else:
            position, yaw = np.tile(self.pen, (len(t), 1)), np.full(len(t), self.yaw)
        rpy = np.column_stack([np.zeros((len(t), 2)), yaw])
        n = len(t)
        return PenSamples(
            t=np.asarray(t, float),
            position=position,
            rpy=rpy,
            coupled=np.full(n, self.coupled),
            gripper=np.full(n, self.gripper),
        )

    # -- perceiving ----------------------------------------------------------
    def expected_gripper(self) -> np.ndarray:
        """Where the operator expects the TCP [m] in `base_footprint`: its pen through
        the master's mapping (what it was told, and the offset of its clutches)."""
        return self.slave_of(self.pen)

    def slave_of(self, pen: np.ndarray) -> np.ndarray:
        """The slave position (3,) [m] a pen position (3,) [m] maps to, as the operator
        knows the mapping."""
        return np.asarray(self.master.slave_origin) + self.offset + self.master.scale * pen

    def heading(self) -> np.ndarray:
        """The gripper's level x axis (3,) as the pen's yaw tells it."""
        return np.array([math.cos(self.yaw), math.sin(self.yaw), 0.0])

    def _perceive(self, percept: Percept) -> None:
        frame = percept.camera
        if frame is None:
            return
        self.psi = view_yaw(frame.T_base_cam)
        if self.place_reading is None:
            self._look_for_place(frame)
        table_z = None if self.place is None else float(self.place[2])
        ahead = PALM_TO_TCP * self.heading()
        g = (
            self.perception.estimate(
                frame, "gripper", self.expected_gripper() - ahead, table_z, self.judgement[0]
            )
            if self.coupled
            else None
        )
        previous = self.gripper_belief
        self.gripper_seen = g is not None
        if g is None:
            self.gripper_belief = self.expected_gripper() if self.coupled else None
        else:
            self.gripper_belief = g.position + ahead
        self.moved = (
            np.inf
            if previous is None or self.gripper_belief is None
            else float(np.linalg.norm(self.gripper_belief - previous))
        )
        if self.gripper and self.phase in ("lift", "transfer", "lower"):
            # does the cup come along? A held cup is seen at the gripper (or hidden by
            # its fingers); one seen whole, away from the gripper, stayed behind
            c = self.perception.estimate(frame, "cup", z=self.judgement[1])
            self.left_behind = None if c is None else c.position - [0, 0, CUP_GRASP_BELOW_CENTRE]
            if self.left_behind is not None and self.gripper_belief is not None:
                lift = self.settings.strategy.lift
                if self.phase == "lift":
                    apart = self.gripper_belief[2] - self.left_behind[2] >= 0.5 * lift
                else:
                    apart = np.linalg.norm(self.gripper_belief - self.left_behind) >= lift
                if not apart:
                    self.left_behind = None  # seen at the gripper: held
            if self.gripper_belief is not None:
                self.cup = self.gripper_belief.copy()
            return
        c = self.perception.estimate(frame, "cup", z=self.judgement[1])
        if c is not None:
            seen = c.position - np.array([0.0, 0.0, CUP_GRASP_BELOW_CENTRE])
            if self.cup is not None and np.linalg.norm(seen - self.cup) > 3 * c.along_sd:
                self.cup_looks.clear()  # it moved: start judging afresh
            self.cup_looks.append(seen)
            self.cup = np.mean(self.cup_looks[-50:], axis=0)

    def _look_for_place(self, frame: CameraFrame) -> None:
        reading = self.perception.measure(frame, "place")
        if reading is not None:
            self.place_reading = (frame, *reading)
            self._judge_place()

    def _judge_place(self) -> None:
        """Judge the place marker with this look's misjudgement (shared in part with the
        gripper's and the cup's): the head does not move, so the operator knows where
        the marker lies in the image from its first sight of it, before the cup covers
        part of it, and judges the cup against it, both in one look."""
        if self.place_reading is not None:
            self.place = self.perception.judge(*self.place_reading, self.judgement[2]).position

    # -- deciding ------------------------------------------------------------
    def _enter(self, phase: str, now: float) -> None:
        self.phase = phase
        self.phase_moves = 0
        self.phase_start = now
        self.retreat_way = 0
        self.outcome.phase_times[phase] = now
        self.outcome.events.append((now, phase))

    def _give_up(self, reason: str) -> None:
        self.outcome.gave_up = reason
        self.coupled = False
        self._finished = True

    def _decide(self, percept: Percept) -> None:
        now = percept.t
        s = self.settings.strategy
        if now - self.phase_start > s.phase_timeout:
            self._give_up(f"stuck in {self.phase} for {s.phase_timeout:.0f} s")
            return
        if self.rest is not None and self._clutch(now):
            return
        phase = self.phase
        if phase == "couple":
            if self.sub is None:
                self._raise_pen(now)
            elif now >= max(s.reaction, self.sub.t_end):
                self.coupled = True
                self._enter("watch", now)
        elif phase == "watch":
            if self.cup is None or self.place is None:
                return
            if self.gripper_seen or now - self.phase_start >= s.watch:
                self._start_grasp(now)
        elif phase == "close":
            if now - self.phase_start >= s.close_wait:
                self.held_z = float(self.gripper_belief[2])
                self._enter("lift", now)
        elif phase == "release":
            if now - self.phase_start >= s.release_wait:
                self._enter("clear", now)
        elif phase == "check":
            self._check(now)
        elif phase == "uncouple":
            self.coupled = False
            self._finished = True
        else:
            self._move(percept, now)

    def _raise_pen(self, now: float) -> None:
        """Move the pen, uncoupled, to where it maps onto the strategy's `couple_at`."""
        s = self.settings.strategy
        goal = (np.asarray(s.couple_at) - self.slave_of(np.zeros(3))) / self.master.scale
        delta, _ = limit_move(
            self.settings.workspace,
            np.asarray(self.master.workspace) / 2,
            self.pen,
            goal - self.pen,
        )
        self.sub = submovement(
            self.movement,
            now,
            self.pen,
            delta,
            self.yaw,
            0.0,
            self.master.scale,
            s.coarse,
            self.rng,
        )

    def _start_grasp(self, now: float) -> None:
        self.step_in = 0.0
        if not self.approach_known:
            self.a = strat.approach_direction(self.cup, self.place)
            self.approach_known = True
        d, think = mental_rotation(self.frames, self.psi, self.a, self.rng)
        self.yaw_target = math.atan2(d[1], d[0])
        self.ready = max(self.ready, now + think)
        self.outcome.thinking += think
        self._enter("above", now)

    def _check(self, now: float) -> None:
        s = self.settings.strategy
        if not self.cup_looks:
            if now < self.ready + 1.0 or now - self.phase_start < 1.0:
                return
            if self.phase_moves >= s.look_tries:
                self._enter("uncouple", now)  # never saw it again: trusts its placing
                return
            k = self.phase_moves  # the arm hides the cup: aside, then to the other side
            side = np.array([-self.a[1], self.a[0], 0.0]) * s.look_aside
            self._plan(now, side * (1 if k == 0 else 2) * (-1) ** k, s.coarse)
            return
        off = np.linalg.norm((self.cup - self.place)[:2])
        if off <= s.place_radius:
            self._enter("uncouple", now)
        elif self.outcome.corrections < s.corrections:
            self.outcome.corrections += 1
            self._start_grasp(now)
        else:
            self._enter("uncouple", now)

    def _place_point(self) -> np.ndarray:
        return np.array([self.place[0], self.place[1], self.held_z])

    def _move(self, percept: Percept, now: float) -> None:
        s, m = self.settings.strategy, self.movement
        force = percept.master.force_m
        touch = self.settings.touch
        moving = self.sub is not None and now < self.sub.t_end
        against = moving and _opposes(force, self.sub.end - self.sub.start)
        if self.phase in ("pre-grasp", "touch-down", "lower") and against and felt(touch, force):
            self.sub = None  # a contact felt ahead: stop pressing on, where the pen is
            self.ready = now + m.delay
            return
        if now < self.ready or self.gripper_belief is None:
            return
        if self.sub is not None and self.moved > s.settle and now < self.ready + 1.0:
            return
        phase = self.phase
        if phase == "lower" and pushed_down(touch, force):
            self._advance(now)
            return
        if phase == "pre-grasp" and pushed_down(touch, force):
            rim = self.place[2] + 0.5 * self.scene.cup_size[1]
            if self.gripper_belief[2] < rim:  # the table, lower than believed: feel it
                self._advance(now)
                return
            self.step_in -= s.step_in  # coming down onto the cup's rim: back, look again
            self.judged_at = None
            up = np.array([0.0, 0.0, 0.5 * s.clearance])
            self._plan(now, up - touch.back_off * self.a, m.tolerance, rotate=False)
            return
        if phase in ("pre-grasp", "touch-down", "touch-up") and pressed_down(touch, force):
            self.step_in = 0.0  # caught under the table's edge: back out, in from above
            self._enter("above", now)
            self._plan(now, -2 * touch.back_off * self.a, m.tolerance, rotate=False)
            return
        if phase == "touch-down" and felt(touch, force):  # the table's top or its edge
            self._plan(now, np.array([0.0, 0.0, s.touch_rise]), m.tolerance, rotate=False)
            self._advance(now)
            return
        if phase == "touch-up":
            if felt(touch, force):
                self._plan(now, np.array([0.0, 0.0, s.touch_rise]), m.tolerance, rotate=False)
            else:
                self._plan(now, np.array([0.0, 0.0, s.touch_rise]), m.tolerance, rotate=False)
                self.enclose_pen_z = float(self.sub.end[2])
                self._advance(now)
            return
        if phase == "enclose" and not self.gripper and felt(touch, force):
            self.outcome.pushes += 1
            if palm_contact(touch, force, self.a, s.palm_push):
                self._advance(now)  # the cup is between the fingers, at the palm
                return
            self._plan(now, back_off(touch, force, self.a), m.tolerance, rotate=False)
            return
        held = phase in ("transfer", "lower") or (phase == "lift" and self.phase_moves)
        if self.gripper and held and self.left_behind is not None:
            self.outcome.missed += 1  # the cup stayed on the table: open, grasp again
            self.gripper = False
            self.cup, self.cup_looks = self.left_behind, [self.left_behind]
            self._start_grasp(now)
            return
        if phase in ("lift", "clear"):  # straight up by hand, not by eye
            if self.phase_moves:
                self._advance(now)
            else:
                rise = s.lift if phase == "lift" else 0.5 * s.clearance
                self._plan(now, np.array([0.0, 0.0, rise]), s.coarse, rotate=False)
            return
        if phase in ("above", "pre-grasp") and self.phase_moves and self.at_edge:
            self.at_edge = False  # the pen at its edge, the gripper short: come in nearer
            self.step_in = min(self.step_in + s.step_in, s.pre_grasp - s.fingers_clear)
            self.judged_at = None  # and look again
        if phase == "retreat" and self.phase_moves and self.at_edge:
            self.at_edge = False  # the pen meets its edge: retreat another way
            self.retreat_way += 1
            if self.retreat_way >= strat.RETREAT_WAYS:
                self._advance(now)  # back as far as the pen goes
                return
        near = ("above", "pre-grasp", "touch-down")
        cup = self.cup + self.step_in * self.a if phase in near else self.cup
        if phase == "retreat":
            goal = strat.retreat_target(
                s, self.retreat_way, self._place_point(), self.gripper_belief, self.a
            )
        else:
            goal = strat.target(s, phase, cup, self._place_point(), self.a)
        tol = m.tolerance if phase in ("enclose", "lower", "touch-down") else s.coarse
        err = goal - self.gripper_belief
        miss = float(np.linalg.norm(err))
        if phase == "enclose":
            err[2] = (self.enclose_pen_z - self.pen[2]) * self.master.scale
            along = float(err @ self.a)
            across = float(np.linalg.norm(err - along * self.a))
            miss = max(across, abs(along) / s.finger_reach)
        done = miss <= tol and abs(self.yaw_target - self.yaw) <= m.yaw_tolerance
        if done:
            if phase == "touch-down":  # down as far as it meant, no table: in front of it
                self.step_in += s.step_in
                self._enter("pre-grasp", now)  # straight up first, clear of the edge
                self._plan(now, np.array([0.0, 0.0, s.clearance]), s.coarse, rotate=False)
                return
            self._advance(now)
            return
        self._plan(now, err, tol)

    def _plan(self, now: float, err: np.ndarray, tol: float, rotate: bool = True) -> None:
        """Plan a submovement for a wanted slave displacement `err` (3,) [m] seen in the
        image (`rotate`: through the mental rotation; off for a felt vertical move)."""
        d, think = mental_rotation(self.frames, self.psi, err, self.rng) if rotate else (err, 0.0)
        self.outcome.thinking += think
        delta, cut = limit_move(
            self.settings.workspace,
            np.asarray(self.master.workspace) / 2,
            self.pen,
            d / self.master.scale,
        )
        self.outcome.edge_hits += int(cut)
        indexing = self.master.indexing
        self.at_edge = cut and not indexing
        self.rest = d / self.master.scale - delta if cut and indexing else None
        self.sub = submovement(
            self.movement,
            now + think,
            self.pen,
            delta,
            self.yaw,
            self.yaw_target - self.yaw,
            self.master.scale,
            tol,
            self.rng,
        )
        self.outcome.submovements += 1
        self.phase_moves += 1
        self.ready = self.sub.t_end + self.movement.delay
        there = self.slave_of(self.sub.end)
        rejudge = self.settings.perception.rejudge
        if self.judged_at is None or np.linalg.norm(there - self.judged_at) > rejudge:
            self.judgement = self.perception.judgement(3)
            self.judged_at = there
            self._judge_place()

    def _clutch(self, now: float) -> bool:
        """The clutch after a stroke cut at the edge (`rest`: the pen move left [m]):
        when the stroke has ended, release the coupling button (`press` s), move the pen
        back toward the centre (`recentre`, a submovement at the free moves' tolerance)
        while the slave holds, press the button again (`press` s) and look before the
        next move (the visuomotor delay). Returns whether the clutch took this update
        (False while the stroke runs, so a contact felt on it stops it as any move)."""
        w, scale = self.settings.workspace, self.master.scale
        half = np.asarray(self.master.workspace) / 2
        if self.clutch_step is None:
            if self.sub is None:  # the stroke stopped on a contact: no clutch
                self.rest = None
                return False
            if now < self.sub.t_end:
                return False
            self.clutch_step, self.ready = "uncouple", self.sub.t_end + w.press
        if now < self.ready:
            return True
        if self.clutch_step == "uncouple":
            self.coupled = False
            self.clutch_from = np.clip(self.pen, -half, half)
            back = recentre(w, half, self.rest) - self.pen
            coarse = self.settings.strategy.coarse
            self.sub = submovement(
                self.movement, now, self.pen, back, self.yaw, 0.0, scale, coarse, self.rng
            )
            self.outcome.clutches += 1
            self.clutch_step, self.ready = "re-centre", self.sub.t_end + w.press
            return True
        self.coupled = True  # the goal goes on from where it held
        shift = np.clip(self.pen, -half, half) - self.clutch_from
        self.offset = self.offset - scale * shift
        self.enclose_pen_z += float(shift[2])  # the felt table's height, at the pen
        self.rest, self.clutch_step = None, None
        self.ready = now + self.movement.delay
        return True

    def _advance(self, now: float) -> None:
        nxt = {
            "above": "pre-grasp",
            "pre-grasp": "touch-down",
            "touch-down": "touch-up",
            "touch-up": "enclose",
            "enclose": "close",
            "lift": "transfer",
            "transfer": "lower",
            "lower": "release",
            "clear": "retreat",
            "retreat": "check",
        }[self.phase]
        if nxt == "close":
            self.gripper = True
            self.cup_looks.clear()
        if nxt == "release":
            self.gripper = False
        if nxt == "check":
            self.cup_looks.clear()  # look afresh, the gripper out of the way
        self._enter(nxt, now)
