"""Scripted sweeps of the pen's workspace: what an operator does while recording.

A recording runs one `Session` per shard (a time slice run in its own process):
`session.pen(t, error)` gives the pen signals for the next reaction period, from
the tracking error the operator sees. Three strategies:

- `edge` (the default): the thesis' operator. The master holds roll, pitch and
  height (the filter); the operator moves the pen along lines across the device's
  width, one `line_spacing` apart, both sides of the shoulder, while swinging the
  yaw back and forth, and feels for the workspace edge: when the tracking error
  exceeds `feel_error` the yaw swing turns back first; if the error is still there
  `settle` seconds later it is the position that is out of reach and the pen backs
  off along the line until the lag clears. A line is done at its far end (felt, or
  the device's limit); the pen then steps to the next line; where a step or a whole
  line lags, or at the device's depth limit, a new pass starts back the other way,
  between the earlier lines (golden-ratio offsets). The operator also watches the
  gripper's yaw: where it stays more than `feel_yaw` behind the pen's (the wrist at
  its limit; the level-holding controller lets the yaw give way first) the swing
  turns back toward it, so the swing keeps to the yaws the arm reaches there.
  With `revisit`, the last part of each session is a second phase: the operator
  goes back to what its own log lacks. It logs where the pen has been while the arm
  followed (no lag seen) and at which gripper yaw (the pen's less the yaw lag it
  saw), on a grid of half a line spacing and `revisit_yaw` bins; a place has a yaw
  when it was logged within one line spacing of it (what a map cell centred there
  would hold). It then visits, nearest first (pen travel plus yaw turn), each logged
  place at the yaws it lacks between the lowest and highest it has, holds each for a
  reaction period, and gives a place and yaw up where it still sees a lag `settle`
  after choosing it; with nothing left it sweeps on. (Its log, not the truth of what
  the arm reaches; with `log_gripper` the log is where it saw the gripper, at every
  look; the sessions do not share their logs.)
  Shards are sessions: shard j of J starts at line (j + ½)/J of pass j, its yaw
  from the seed (or, with `branch_every`, every so many shards at the low end of the
  range: the arm's other branch; with `others_high` the other shards' seeded yaw in
  the upper half, the usual branch), so the same scenario, seed and shard count give
  the same recording.
- `raster`: open loop, boustrophedon lines across the workspace width, the line
  spacing one map cell in slave metres; the yaw swings sinusoidally through its range while
  the pen moves, slow enough that every cell along a line sees every yaw bin.
  Later passes shift the lines by a fraction of the spacing (golden ratio) so
  repeated passes fill between earlier ones; without the recording filter the
  passes also step through heights.
- `random`: open loop, random waypoints (seeded) in the workspace and the yaw
  range, reached with minimum-jerk profiles at random speeds, with short dwells: an operator
  exploring freely.

The open-loop strategies are functions of time `pen(t)` over the whole recording,
so their shards are time slices of one schedule. Every session starts with the
clutch open for `grab` seconds (the operator takes the pen).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.ndimage import maximum_filter

from itcm.errors import InvalidSetting
from sim.master import MasterSettings, PenSamples
from sim.teleop import Percept

_GOLDEN = (math.sqrt(5) - 1) / 2


@dataclass(frozen=True)
class SweepSettings:
    """Sweep strategy and pace, in slave units (metres at the TCP) where named so.

    Attributes:
        strategy: "edge", "raster" or "random".
        line_spacing: line spacing at the slave [m] (half a map cell for `edge`, so a
            2.5 cm grid sees a line through every row; one cell for `raster`).
        speed: pen speed mapped to the slave [m/s].
        yaw_period: period of the raster's yaw swing [s].
        yaw_span: fraction of the pen's yaw range swept (0–1].
        dwell: random sweep's pause at each waypoint [s].
        seed: random seed of the random sweep (and the raster's pass offsets).
        yaw_rate: `edge`'s yaw swing speed [rad/s] (our guess: a slow wrist turn).
        feel_error: `edge`'s tracking error [m] at which the operator sees the arm
            lag and backs off (our guess: a clear lag on the camera, 3 cm).
        feel_yaw: `edge`'s yaw lag [rad] of the gripper behind the pen at which the
            operator turns the swing back (our guess: 0.2 rad, a turn as clearly
            seen as the 3 cm lag).
        settle: `edge`'s wait [s] after turning the yaw back before judging that the
            position is out of reach (a reaction time plus the yaw's way back).
        reaction: [s] how often the operator acts on what it sees (OPERATOR-MODELS.md:
            corrections start 120–200 ms after an error is seen).
        grab: [s] clutch open at the start of a session.
        branch_every: `edge`: every `branch_every`-th shard (0: none) starts with the
            pen's yaw at the low end of its range, swinging up, so the approach from
            the home pose brings the arm onto its right-hand branch (shoulder
            `arm_1` ≈ 2.1 rad), which reaches the yaws −125°…−5° that the other
            branch misses near the body on the right; the other shards start at a
            seeded yaw, as without it. A session stays on the branch it starts on.
        others_high: `edge`, with `branch_every`: the other shards' seeded start yaw
            lies in the upper half of the range (the usual branch): a seeded start
            near the low end also brings the arm onto the right-hand branch, where
            the session then stays (shards 2 and 7 of the thesis' sweep: README).
        revisit: `edge`: share [0, 1) of each session's time spent in the second
            phase, revisiting what its own log lacks (module docstring; 0: none).
        revisit_yaw: [rad] yaw bin of that log (the map's rotation step π/8, SPEC.md).
        log_gripper: `edge`: log where the gripper was, as the operator sees it, at
            every look (also while it sees a lag: the arm lags by more than
            `feel_error` at most looks of the thesis' sweep, README): the pen's states
            since the last look moved back along their travel by the lag seen (the
            gripper trails the pen by it), at the pen's yaws less the yaw lag
            interpolated between the two looks (False: the pen's own places, at the
            pen's yaw less the lag seen now, only between looks that saw no lag).
    """

    strategy: Literal["edge", "raster", "random"] = "edge"
    line_spacing: float = 0.025
    speed: float = 0.03
    yaw_period: float = 3.0
    yaw_span: float = 1.0
    dwell: float = 0.3
    seed: int = 0
    yaw_rate: float = 1.0
    feel_error: float = 0.03
    feel_yaw: float = 0.2
    settle: float = 0.6
    reaction: float = 0.2
    grab: float = 0.5
    branch_every: int = 0
    others_high: bool = False
    revisit: float = 0.0
    revisit_yaw: float = math.pi / 8
    log_gripper: bool = False

    def __post_init__(self) -> None:
        positive = (self.line_spacing, self.speed, self.yaw_period, self.yaw_rate)
        if min(positive) <= 0 or min(self.feel_error, self.feel_yaw, self.reaction) <= 0:
            raise InvalidSetting(f"sweep spacing, speeds, periods and errors must be > 0: {self}")
        if self.grab < 0 or self.settle < 0:
            raise InvalidSetting(f"sweep grab and settle must be ≥ 0 s: {self}")
        if not 0 < self.yaw_span <= 1:
            raise InvalidSetting(f"sweep yaw_span must be in (0, 1], got {self.yaw_span}")
        if self.seed < 0:
            raise InvalidSetting(f"sweep seed must be ≥ 0, got {self.seed}")
        if self.branch_every < 0:
            raise InvalidSetting(f"sweep branch_every must be ≥ 0, got {self.branch_every}")
        if not 0 <= self.revisit < 1 or self.revisit_yaw <= 0:
            raise InvalidSetting(
                f"sweep revisit must be in [0, 1) and revisit_yaw > 0: {self.revisit}, "
                f"{self.revisit_yaw}"
            )


class Sweep:
    """A pen trajectory over [0, duration] s.

    Args:
        master: the device (workspace, yaw range, scale).
        settings: strategy and pace.
        duration: length of the whole recording [s].
    """

    def __init__(self, master: MasterSettings, settings: SweepSettings, duration: float) -> None:
        if duration <= 0:
            raise InvalidSetting(f"sweep duration must be > 0 s, got {duration}")
        self.master, self.settings, self.duration = master, settings, float(duration)
        rng = np.random.default_rng(settings.seed)
        if settings.strategy == "raster":
            self._knots_t, self._knots_p = self._raster_path(rng)
        elif settings.strategy == "random":
            self._knots_t, self._knots_p, self._yaw_knots = self._random_path(rng)
        self._yaw_phase = rng.uniform(0, 2 * math.pi)

    def session(self, start: float, index: int = 0, count: int = 1) -> Session:
        """The operator of shard `index` of `count`, starting at `start` [s]."""
        if self.settings.strategy == "edge":
            return EdgeOperator(self, start, index, count)
        return OpenLoop(self, start)

    # -- paths ---------------------------------------------------------------
    def _raster_path(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """Knot times (K,) and pen positions (K, 3) of boustrophedon passes."""
        m, s = self.master, self.settings
        h = m.half_workspace
        spacing = s.line_spacing / m.scale
        speed = s.speed / m.scale
        n_lines = max(1, math.floor(2 * h[0] / spacing) + 1)
        points, t, k = [], 0.0, 0
        last = None
        while t <= self.duration:
            offset = (k * _GOLDEN) % 1.0 * spacing
            z = 0.0 if m.filter else -h[2] + (k * _GOLDEN % 1.0) * 2 * h[2]
            xs = np.clip(-h[0] + offset + spacing * np.arange(n_lines), -h[0], h[0])
            for i, x in enumerate(xs):
                ys = (-h[1], h[1]) if (i + k) % 2 == 0 else (h[1], -h[1])
                for y in ys:
                    p = np.array([x, y, z])
                    if last is not None:
                        t += float(np.linalg.norm(p - last)) / speed
                    points.append((t, p))
                    last = p
            k += 1
        times = np.array([pt[0] for pt in points])
        return times, np.array([pt[1] for pt in points])

    def _random_path(self, rng: np.random.Generator) -> tuple[np.ndarray, ...]:
        """Waypoint times (K,), positions (K, 3) and yaws (K,) of a random exploration."""
        m, s = self.master, self.settings
        h = m.half_workspace
        lo, hi = self._yaw_range()
        t, times, positions, yaws = 0.0, [0.0], [np.zeros(3)], [0.0]
        while t <= self.duration:
            p = rng.uniform(-h, h)
            if m.filter:
                p[2] = 0.0
            yaw = rng.uniform(lo, hi)
            dist = float(np.linalg.norm(p - positions[-1])) * m.scale
            move = max(dist / (s.speed * rng.uniform(0.5, 2.0)), abs(yaw - yaws[-1]) / 1.0, 0.2)
            t += move
            times.append(t)
            positions.append(p)
            yaws.append(yaw)
            t += s.dwell
            times.append(t)
            positions.append(p)
            yaws.append(yaw)
        return np.array(times), np.array(positions), np.array(yaws)

    def _yaw_range(self) -> tuple[float, float]:
        lo, hi = self.master.yaw_limits
        mid, half = (lo + hi) / 2, (hi - lo) / 2 * self.settings.yaw_span * 0.98
        return mid - half, mid + half

    # -- evaluation ----------------------------------------------------------
    def pen(self, t: np.ndarray) -> PenSamples:
        """Open-loop pen signals at times t (N,) [s]; coupled throughout, gripper open."""
        t = np.asarray(t, float)
        if self.settings.strategy == "edge":
            raise InvalidSetting("the edge sweep reacts to the tracking error: use session()")
        if self.settings.strategy == "raster":
            position = np.stack(
                [np.interp(t, self._knots_t, self._knots_p[:, i]) for i in range(3)], axis=1
            )
            lo, hi = self._yaw_range()
            w = 2 * math.pi / self.settings.yaw_period
            yaw = (lo + hi) / 2 + (hi - lo) / 2 * np.sin(w * t + self._yaw_phase)
        else:
            position, yaw = self._min_jerk(t)
        rpy = np.zeros((t.shape[0], 3))
        rpy[:, 2] = yaw
        ones = np.ones(t.shape[0], bool)
        return PenSamples(t=t, position=position, rpy=rpy, coupled=ones, gripper=~ones)

    def _min_jerk(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Minimum-jerk blend between consecutive waypoints (vectorised over t)."""
        knots = self._knots_t
        i = np.clip(np.searchsorted(knots, t, side="right") - 1, 0, len(knots) - 2)
        span = np.maximum(knots[i + 1] - knots[i], 1e-9)
        tau = np.clip((t - knots[i]) / span, 0.0, 1.0)
        blend = tau**3 * (10 - 15 * tau + 6 * tau**2)
        p = self._knots_p[i] + blend[:, None] * (self._knots_p[i + 1] - self._knots_p[i])
        yaw = self._yaw_knots[i] + blend * (self._yaw_knots[i + 1] - self._yaw_knots[i])
        return p, yaw


class Session(ABC):
    """One shard's operator: pen signals for the next reaction period."""

    def __init__(self, sweep: Sweep, start: float) -> None:
        self.sweep, self.start = sweep, float(start)

    def pen(self, t: np.ndarray, error: float, yaw_lag: float = 0.0) -> PenSamples:
        """Pen signals at times t (N,) [s], the next reaction period, given the
        position tracking `error` [m] and the gripper's `yaw_lag` [rad] (pen yaw minus
        gripper yaw, wrapped to ±π) the operator sees at t[0]; the clutch is open for
        the first `grab` seconds of the session."""
        samples = self._pen(np.asarray(t, float), float(error), float(yaw_lag))
        coupled = samples.t >= self.start + self.sweep.settings.grab
        return PenSamples(samples.t, samples.position, samples.rpy, coupled, samples.gripper)

    @abstractmethod
    def _pen(self, t: np.ndarray, error: float, yaw_lag: float) -> PenSamples:
        """The strategy's pen signals at times t, before the clutch of `grab`."""

    @property
    def log(self) -> np.ndarray | None:
        """The operator's log so far (an edge operator's, with `revisit`): (I, J, B)
        bool, place (x, y on a grid of half a line spacing over the device) and
        gripper-yaw bin had there; else None."""
        return None


class OpenLoop(Session):
    """A raster or random sweep: the schedule, blind to the error."""

    def _pen(self, t: np.ndarray, error: float, yaw_lag: float) -> PenSamples:
        return self.sweep.pen(t)


class EdgeOperator(Session):
    """The `edge` strategy (module docstring), in pen coordinates of the master frame.

    The state (pen x, y, yaw and their directions, the line, the pass) advances in
    steps of `_DT` and is interpolated to the requested times.
    """

    _DT = 0.01  # [s] state step; the pen at 1 kHz is interpolated between steps

    def __init__(self, sweep: Sweep, start: float, index: int, count: int) -> None:
        super().__init__(sweep, start)
        m, s = sweep.master, sweep.settings
        self._h = m.half_workspace
        self._spacing = s.line_spacing / m.scale
        self._speed = s.speed / m.scale
        self._yaw_lo, self._yaw_hi = sweep._yaw_range()
        rng = np.random.default_rng([s.seed, index])
        self._pass = index
        lines = self._lines(self._pass)
        self._line = min(len(lines) - 1, int((index + 0.5) / max(count, 1) * len(lines)))
        self._x, self._y = float(lines[self._line]), 0.0
        self._x_to = self._x
        self._yaw = float(rng.uniform(self._yaw_lo, self._yaw_hi))
        self._dir_yaw = float(rng.choice([-1.0, 1.0]))
        if s.branch_every and s.others_high:
            self._yaw = (self._yaw + self._yaw_hi) / 2  # the seeded yaw, mapped up
        if s.branch_every and index % s.branch_every == 0:
            self._yaw, self._dir_yaw = self._yaw_lo, 1.0
        self._dir_y, self._dir_x = 1.0, 1.0
        self._ends = 0
        self._judge_at: float | None = None
        self._backing_since: float | None = None
        self._t = self.start
        self._previous = (self._t, self._x, self._y, self._yaw)
        self._log = (
            _YawLog(self._h[:2], self._spacing / 2, self._yaw_lo, self._yaw_hi, s.revisit_yaw)
            if s.revisit
            else None
        )
        length = sweep.duration / max(count, 1)  # [s] the shard's window
        self._revisit_at = self.start + (1 - s.revisit) * length if s.revisit else math.inf
        self._revisiting = self._followed = False
        self._yaw_lag = 0.0  # [rad] the yaw lag seen at the last look
        self._logged = False
        self._trail: list[tuple[float, float, float]] = []
        self._target: tuple[int, int, int] | None = None
        self._target_pose = (0.0, 0.0, 0.0)
        self._target_since, self._arrived_at = 0.0, math.inf

    def _lines(self, k: int) -> np.ndarray:
        """Pen x [m] of pass k's lines: one spacing apart, offset by golden ratios."""
        h, sp = self._h[0], self._spacing
        first = -h + (k * _GOLDEN) % 1.0 * sp
        return first + sp * np.arange(max(1, math.floor((h - first) / sp) + 1))

    def _feel(self, t: float, error: float) -> None:
        """The operator's reaction to the error seen at t [s].

        First sight of a lag turns the yaw swing back; a lag still there `settle`
        later turns the line back (or, while stepping between lines, the pass), and
        the operator then backs off until the lag clears. A lag that outlasts the
        way back means the whole line is out of reach: the pass turns back.
        """
        s = self.sweep.settings
        if t < self.start + s.grab or error <= s.feel_error:
            self._judge_at = self._backing_since = None
            return
        if self._backing_since is not None:
            way_back = 2 * s.settle + (s.feel_error + s.speed * s.settle) / s.speed
            if t - self._backing_since > way_back:
                self._turn_pass()
                self._backing_since = t
            return
        if self._judge_at is None:
            self._dir_yaw = -self._dir_yaw
            self._judge_at = t + s.settle
        elif t >= self._judge_at - 1e-9:  # periods' float sums
            if self._x == self._x_to:
                self._turn_line()
            else:
                self._turn_pass()
            self._judge_at = None
            self._backing_since = t

    def _feel_yaw(self, yaw_lag: float) -> None:
        """The swing turns toward the gripper's yaw when it lags by over `feel_yaw`."""
        if abs(yaw_lag) > self.sweep.settings.feel_yaw:
            self._dir_yaw = -math.copysign(1.0, yaw_lag)

    def _turn_line(self) -> None:
        """Back along the line; after its second end, on to the next line."""
        self._dir_y = -self._dir_y
        self._ends += 1
        if self._ends >= 2:
            self._ends = 1  # the next line starts at this end
            lines = self._lines(self._pass)
            nxt = self._line + int(self._dir_x)
            if not 0 <= nxt < len(lines):
                self._pass += 1
                self._dir_x = -self._dir_x
                lines = self._lines(self._pass)
                nxt = len(lines) - 1 if self._dir_x < 0 else 0
            self._line = nxt
            self._x_to = float(lines[nxt])

    def _turn_pass(self) -> None:
        """The depth edge: a new pass toward the device's centre, from the nearest line."""
        self._dir_x = -math.copysign(1.0, self._x) if self._x else -self._dir_x
        self._pass += 1
        self._ends = 0
        lines = self._lines(self._pass)
        ahead = np.flatnonzero((lines - self._x) * self._dir_x > 0)
        nxt = (
            int(ahead[0] if self._dir_x > 0 else ahead[-1])
            if len(ahead)
            else int(np.argmin(np.abs(lines - self._x)))
        )
        self._line = nxt
        self._x_to = float(lines[nxt])

    def _advance(self) -> None:
        """One state step of `_DT`."""
        if self._revisiting:
            self._approach(self._DT)
        else:
            self._sweep_step(self._DT)
        self._t += self._DT
        if self._log is not None:
            self._trail.append((self._x, self._y, self._yaw))

    def _sweep_step(self, dt: float) -> None:
        """The first phase's step of dt [s]: along the lines, the yaw swinging."""
        h = self._h
        if self._x != self._x_to:
            dx = self._x_to - self._x
            self._x = (
                self._x_to
                if abs(dx) <= self._speed * dt
                else self._x + math.copysign(self._speed * dt, dx)
            )
        else:
            self._y += self._dir_y * self._speed * dt
            if abs(self._y) >= h[1]:
                self._y = math.copysign(h[1], self._y)
                self._turn_line()
        self._yaw += self._dir_yaw * self.sweep.settings.yaw_rate * dt
        if not self._yaw_lo <= self._yaw <= self._yaw_hi:
            self._yaw = min(max(self._yaw, self._yaw_lo), self._yaw_hi)
            self._dir_yaw = -self._dir_yaw

    def _approach(self, dt: float) -> None:
        """The second phase's step of dt [s]: straight toward the target, the yaw turning
        to the target's; the arrival time is noted."""
        if self._target is None:
            return
        x, y, yaw = self._target_pose
        d, step = math.hypot(x - self._x, y - self._y), self._speed * dt
        if d <= step:
            self._x, self._y = x, y
        else:
            self._x += (x - self._x) / d * step
            self._y += (y - self._y) / d * step
        turn = self.sweep.settings.yaw_rate * dt
        self._yaw = (
            yaw
            if abs(yaw - self._yaw) <= turn
            else self._yaw + math.copysign(turn, yaw - self._yaw)
        )
        if (self._x, self._y, self._yaw) == self._target_pose and self._arrived_at == math.inf:
            self._arrived_at = self._t + dt

    def _log_trail(self, t: float, error: float, yaw_lag: float) -> None:
        """Log the pen's states since the last look if the arm followed then and now,
        at the gripper's yaw (the pen's less the lag seen now); with `log_gripper`,
        at every look, where the gripper was (`SweepSettings.log_gripper`)."""
        s = self.sweep.settings
        followed = t >= self.start + s.grab and error <= s.feel_error
        followed = followed and abs(yaw_lag) <= s.feel_yaw
        logged = followed or (s.log_gripper and t >= self.start + s.grab)
        if logged and self._logged and self._trail:
            states = np.array(self._trail)
            lag = np.full(len(states), yaw_lag)
            if s.log_gripper:
                lag = np.linspace(self._yaw_lag, yaw_lag, len(states) + 1)[1:]
                travel = states[-1, :2] - states[0, :2]
                norm = float(np.hypot(*travel))
                if norm > 0:  # the gripper `error` behind, in pen metres
                    states[:, :2] -= travel / norm * error / self.sweep.master.scale
            self._log.add(states[:, :2], states[:, 2] - lag)
        self._followed, self._logged, self._trail, self._yaw_lag = followed, logged, [], yaw_lag

    def _revisit(self, t: float) -> None:
        """The second phase's look at t [s]: a target held for a reaction period, or
        lagging for `settle`, is done; the next is the nearest (pen travel plus yaw
        turn) that the log lacks. With none left the first phase resumes."""
        s = self.sweep.settings
        self._revisiting = True
        if self._target is not None:
            held = t >= self._arrived_at + s.reaction - 1e-9
            lost = not self._followed and t >= self._target_since + s.settle - 1e-9
            if held or lost:
                self._log.tried[self._target] = True
                self._target = None
        if self._target is None:
            missing = self._log.missing()
            if not len(missing):
                self._revisiting, self._revisit_at = False, math.inf
                self._turn_pass()
                return
            x, y, yaw = self._log.pose(missing)
            cost = np.hypot(x - self._x, y - self._y) / self._speed
            k = int(np.argmin(cost + np.abs(yaw - self._yaw) / s.yaw_rate))
            self._target = (int(missing[k, 0]), int(missing[k, 1]), int(missing[k, 2]))
            self._target_pose = (float(x[k]), float(y[k]), float(yaw[k]))
            self._target_since, self._arrived_at = t, math.inf

    @property
    def log(self) -> np.ndarray | None:
        return None if self._log is None else self._log.seen.copy()

    def _pen(self, t: np.ndarray, error: float, yaw_lag: float) -> PenSamples:
        if len(t) and self._log is not None:
            self._log_trail(float(t[0]), error, yaw_lag)
        if len(t) and float(t[0]) >= self._revisit_at:
            self._revisit(float(t[0]))
        elif len(t):
            self._feel(float(t[0]), error)
            if float(t[0]) >= self.start + self.sweep.settings.grab:
                self._feel_yaw(yaw_lag)
        knots = [self._previous, (self._t, self._x, self._y, self._yaw)]
        while len(t) and self._t < t[-1]:
            self._advance()
            knots.append((self._t, self._x, self._y, self._yaw))
        self._previous = knots[-2]
        k = np.array(knots[1:] if knots[0][0] >= knots[1][0] else knots)
        position = np.zeros((len(t), 3))
        position[:, 0] = np.interp(t, k[:, 0], k[:, 1])
        position[:, 1] = np.interp(t, k[:, 0], k[:, 2])
        rpy = np.zeros((len(t), 3))
        rpy[:, 2] = np.interp(t, k[:, 0], k[:, 3])
        ones = np.ones(len(t), bool)
        return PenSamples(t=t, position=position, rpy=rpy, coupled=ones, gripper=~ones)


class _YawLog:
    """An edge operator's log: where the pen has been with the arm following, at which
    gripper yaw. A grid (I, J, B) over the device's x/y, half a line spacing apart, and
    the yaw bins whose centres (multiples of the bin) lie in the pen's yaw range. A
    place has a yaw when it was logged within two steps (one line spacing, i.e. half a
    map cell: what a map cell centred there would hold).

    Args:
        half: the device's half width in x and y (2,) [m].
        spacing: the grid step [m] (pen metres).
        yaw_lo, yaw_hi: the pen's yaw range [rad].
        yaw_bin: the yaw bin [rad].
    """

    def __init__(
        self, half: np.ndarray, spacing: float, yaw_lo: float, yaw_hi: float, yaw_bin: float
    ) -> None:
        self._half, self._spacing, self._bin = np.asarray(half, float), spacing, yaw_bin
        self._b0 = math.ceil(yaw_lo / yaw_bin - 1e-9)
        bins = math.floor(yaw_hi / yaw_bin + 1e-9) - self._b0 + 1
        ni, nj = (np.round(2 * self._half / spacing).astype(int) + 1).tolist()
        self.seen = np.zeros((ni, nj, bins), bool)
        self.tried = np.zeros_like(self.seen)

    def add(self, xy: np.ndarray, yaw: np.ndarray) -> None:
        """Log pen positions (N, 2) [m] at gripper yaws (N,) [rad]."""
        ij = np.round((xy + self._half) / self._spacing).astype(int)
        ij = np.clip(ij, 0, np.array(self.seen.shape[:2]) - 1)
        b = np.round(yaw / self._bin).astype(int) - self._b0
        ok = (b >= 0) & (b < self.seen.shape[2])
        self.seen[ij[ok, 0], ij[ok, 1], b[ok]] = True

    def missing(self) -> np.ndarray:
        """(K, 3) indices (i, j, bin) of logged places' yaws not had there (within two
        steps), between yaws had there, and not yet tried."""
        near = maximum_filter(self.seen, size=(5, 5, 1), mode="constant")
        above = np.cumsum(near, axis=2) > 0
        below = np.cumsum(near[:, :, ::-1], axis=2)[:, :, ::-1] > 0
        place = self.seen.any(axis=2, keepdims=True)
        return np.argwhere(above & below & place & ~near & ~self.tried)

    def pose(self, index: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pen x, y [m] and yaw [rad] (each (K,)) of grid indices (K, 3)."""
        xy = np.clip(index[:, :2] * self._spacing - self._half, -self._half, self._half)
        return xy[:, 0], xy[:, 1], (index[:, 2] + self._b0) * self._bin


class SweepOperator:
    """A recording `Session` as a loop `Operator`: every reaction period it reads the
    tracking error it sees (`Truth.goal_error`: a scripted sweep may read the truth)
    and plays the session's pen signals for the next one.

    Args:
        session: the shard's operator (`Sweep.session`).
        end: the loop time [s] at which the shard ends.
    """

    def __init__(self, session: Session, end: float) -> None:
        self.session, self.end = session, float(end)
        self.update_hz = 1.0 / session.sweep.settings.reaction
        self._finished = False

    def act(self, percept: Percept, t: np.ndarray) -> PenSamples:
        """The session's pen samples at times t (N,) [s], reacting to the lag seen now:
        the position lag and the gripper's yaw behind the pen's (the master frame's
        axes are the slave's, `sim.master`)."""
        sample = 1.0 / self.session.sweep.master.rate_hz  # [s]
        self._finished = bool(t[-1] + 1.5 * sample >= self.end)  # the next would be past it
        pen, tcp = percept.master.T_m_pen, percept.truth.T_base_tcp
        lag = math.atan2(pen[1, 0], pen[0, 0]) - math.atan2(tcp[1, 0], tcp[0, 0])
        lag = (lag + math.pi) % (2 * math.pi) - math.pi
        return self.session.pen(t, percept.truth.goal_error, lag)

    @property
    def finished(self) -> bool:
        """The shard's end has been played."""
        return self._finished
