"""Strategy: the pick-and-place as the thesis' participants were briefed to do it.

Raise the pen to `couple_at` and couple (the master maps the pen absolutely: on
coupling the gripper jumps to the pen's goal, so the operator starts it high over
the table's near edge, above the cup, wherever the cup stands); approach the cup
from above its pre-grasp (the table is in the way from below; when the pen stops at
its workspace edge short of it, from `step_in` nearer, looking again); down to the
pre-grasp (a push up felt on the way, well above the table, is the fingers on the
cup's rim: back and up, the pre-grasp `step_in` further back, looking again); coming
down (to the pre-grasp, feeling for the table, lowering the cup) the operator stops
the pen where it feels a contact; on down until the table is felt (reaching the
depth without feeling it, the gripper went down in front of the table's edge:
straight up by `clearance`, to the pre-grasp `step_in` further in, and down again;
felt pressed down, it is caught under the edge: back out and in again from above),
then up by `touch_rise` until it is no longer felt and once more (the thesis'
participants felt the table to find the height); in at that pen height to enclose
the cup, until it is seen between the fingers or the palm is felt against it (a push
straight back along the approach: the cup is between the fingers; a push from the
side is a finger on the cup, and the operator backs off); close the gripper; lift
(by hand: the pen up); transfer low over the table; lower until the table is felt
(aiming `touch_depth` below the place height) — while lifting, transferring or
lowering, the cup seen standing away from the gripper was missed: open and grasp it
again; release; up (by hand), clear of the cup; retreat (back and up; where the pen
meets its workspace edge, as far up, or aside and up: `retreat_target`); look for
the cup (moving the gripper aside, one side then the other, while the arm hides it;
after `look_tries` such moves without seeing it the operator trusts its placing); if
the cup is then seen outside the place circle, re-grasp it (up to `corrections`
times); uncouple. A phase that takes longer than `phase_timeout` ends the trial as
failed (stuck).

Targets are TCP positions in `base_footprint` built from what the operator
believes (the cup, the place marker), with `a` the approach direction: level,
perpendicular to the table edge (the line from the cup to the place marker),
pointing away from the robot.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from itcm.errors import InvalidSetting

PHASES = (
    "couple",
    "watch",
    "above",
    "pre-grasp",
    "touch-down",
    "touch-up",
    "enclose",
    "close",
    "lift",
    "transfer",
    "lower",
    "release",
    "clear",
    "retreat",
    "check",
    "uncouple",
)
"""The phases in order (after a failed "check" the operator goes back to "above")."""

TARGETED = ("above", "pre-grasp", "touch-down", "enclose", "transfer", "lower", "retreat")
"""The phases moved by eye toward a `target`."""


@dataclass(frozen=True)
class StrategySettings:
    """Strategy numbers (a scenario's `[operator.strategy]`); distances at the slave [m].

    Attributes:
        reaction: simple reaction time before coupling [s] (200–250 ms,
            OPERATOR-MODELS.md).
        couple_at: slave position [m] in `base_footprint` the pen is raised to before
            coupling ((0.40, 0, 0.80): over the table's near edge, 0.34 m above the
            cup's top, near the pen's near edge (0.30 m); ours: from the TIAGo's home
            pose the arm reaches it without sweeping the table, measured from the
            expert's, ITCM-high's and ITCM-low's poses of the demo map).
        watch: longest wait for the gripper to come into view after coupling [s].
        clearance: height of the approach above the pre-grasp (0.12: our guess).
        pre_grasp: distance of the pre-grasp back along the approach (0.12: the
            fingertips 0.05 m short of the cup, still over the table, whose front
            edge lies 0.10 m before the cup's centre; our figure).
        touch_rise: step up [m] at the slave after the table was felt, repeated
            until it is no longer felt (0.025: felt with the fingertips, whose lower
            edge lies 0.014 m below the TCP, the palm's 0.025 m below it must clear
            the table's front edge).
        touch_depth: how far below the believed cup height the operator reaches
            down looking for the table (0.08: our guess).
        step_in: how much further in along the approach the operator tries again after
            reaching down in front of the table, or when the pen stops at its
            workspace edge short of the approach (0.03: our guess, about the fingers'
            half-opening beyond the table's front edge).
        fingers_clear: the approach comes no nearer the cup than this [m] (0.06: the
            cup's 0.04-m radius and 0.02 m for the fingertips to pass it).
        lift: lift height after closing (0.10, as `sim.reach`'s pick check).
        transfer_height: height above the place position while transferring
            ("low over the table"; 0.06: our guess).
        retreat: distance back along the approach and up to retreat to (0.30, 0.25:
            0.39 m from the place position, beyond the 0.30 m where tct ends even
            when misjudged by a few cm; inside the pen's depth: 0.36 m back hit its
            edge in 8 of 20 Expert trials); where the pen meets its edge the
            operator retreats as far another way (`retreat_target`).
        look_aside: sideways move [m] when the retreated gripper still hides the cup.
        look_tries: look-aside moves (alternating sides, the later ones twice as far)
            before the operator stops looking and trusts its placing (4: our guess).
        palm_push: a felt push while enclosing counts as the palm against the cup when
            its level part across the approach is below this fraction of its level
            part along it (0.3: our figure; a finger on the cup is pushed sideways by
            the cup's curved side).
        finger_reach: factor on the enclosing tolerance along the approach: the
            fingers, 0.08 m long, straddle the cup over a longer stretch along the
            approach than across it (2.5: our figure).
        coarse: tolerance of the free moves (above, pre-grasp, lift, transfer, retreat,
            clear) [m] (0.03: our guess).
        place_radius: the cup's centre must be this close to the marker's [m] (the
            place circle: the 0.06-m marker less 0.01 m margin; our guess).
        corrections: re-grasps allowed after a check.
        close_wait, release_wait: time given to the gripper [s].
        phase_timeout: a phase longer than this is stuck [s] (our guess).
        settle: a seen gripper moving less than this per update is at rest [m].
    """

    reaction: float = 0.25
    couple_at: tuple[float, float, float] = (0.40, 0.0, 0.80)
    watch: float = 2.0
    clearance: float = 0.12
    pre_grasp: float = 0.12
    touch_rise: float = 0.025
    touch_depth: float = 0.08
    step_in: float = 0.03
    fingers_clear: float = 0.06
    lift: float = 0.10
    transfer_height: float = 0.06
    retreat: tuple[float, float] = (0.30, 0.25)
    look_aside: float = 0.15
    look_tries: int = 4
    palm_push: float = 0.3
    finger_reach: float = 2.5
    coarse: float = 0.03
    place_radius: float = 0.05
    corrections: int = 2
    close_wait: float = 0.8
    release_wait: float = 0.6
    phase_timeout: float = 25.0
    settle: float = 0.004

    def __post_init__(self) -> None:
        if min(self.clearance, self.pre_grasp, self.coarse, self.place_radius) <= 0:
            raise InvalidSetting(f"strategy distances must be > 0: {self}")
        if self.phase_timeout <= 0 or self.corrections < 0:
            raise InvalidSetting(f"phase_timeout must be > 0, corrections ≥ 0: {self}")


def approach_direction(cup: np.ndarray, place: np.ndarray) -> np.ndarray:
    """Unit level approach direction (3,): perpendicular to the edge cup → place (both
    (3,) in `base_footprint`), pointing away from the robot (positive along base x)."""
    e = np.array([place[0] - cup[0], place[1] - cup[1], 0.0])
    n = np.linalg.norm(e)
    if n < 1e-6:
        return np.array([1.0, 0.0, 0.0])
    a = np.array([-e[1], e[0], 0.0]) / n
    return a if a[0] >= 0 else -a


def target(
    settings: StrategySettings,
    phase: str,
    cup: np.ndarray,
    place: np.ndarray,
    a: np.ndarray,
) -> np.ndarray:
    """TCP target (3,) [m] in `base_footprint` of a phase moved by eye ("lift" and
    "clear" are moved by hand: straight up by `lift`, by half the `clearance`).

    Args:
        cup: believed cup grasp point (3,); place: believed place point (3,) (the
            marker at the cup's grasp height); a: approach direction (3,). The
            enclosing height is the operator's pen height (see `sim.operator.human`).
    """
    s = settings
    up = np.array([0.0, 0.0, 1.0])
    if phase == "above":
        return cup - s.pre_grasp * a + s.clearance * up
    if phase == "pre-grasp":
        return cup - s.pre_grasp * a
    if phase == "touch-down":
        return cup - s.pre_grasp * a - s.touch_depth * up
    if phase == "enclose":
        return cup
    if phase == "transfer":
        return place + s.transfer_height * up
    if phase == "lower":
        return place - s.touch_depth * up
    if phase == "retreat":
        return retreat_target(s, 0, place, place, a)
    raise InvalidSetting(f"phase {phase!r} has no target")


RETREAT_WAYS = 4
"""Ways of retreating, tried in turn while the pen meets its workspace edge: back along
the approach and up, straight up from where the gripper is, aside to the left and up,
aside to the right and up."""


def retreat_target(
    settings: StrategySettings, way: int, place: np.ndarray, at: np.ndarray, a: np.ndarray
) -> np.ndarray:
    """TCP target (3,) [m] in `base_footprint` of the `way`-th retreat (0 ≤ way <
    `RETREAT_WAYS`), each as far from the place point `place` (3,) as the planned
    retreat (‖`retreat`‖): a retreat ends at a distance from the place, in any
    direction that clears the cup (SPEC.md §6), so a person whose pen meets its edge
    goes another way where the pen has room. `at` (3,): the gripper now (believed);
    `a` (3,): the approach direction."""
    back, rise = settings.retreat
    reach = float(np.hypot(back, rise))
    up = np.array([0.0, 0.0, 1.0])
    if way == 0:
        return place - back * a + rise * up
    if way == 1:
        level = np.array([at[0] - place[0], at[1] - place[1], 0.0])
        level_sq = min(float(level @ level), reach**2)
        return place + level + np.sqrt(reach**2 - level_sq) * up
    side = np.array([-a[1], a[0], 0.0]) * (1 if way == 2 else -1)
    return place + back * side + rise * up
