"""Why simulated trials fail: per-trial phase times and the failing phase's evidence.

Runs seeded trials of one participant from a base pose (the Expert pose by default,
or `--pose x,y,yaw,lift` in the task frame) and watches each one at every operator
update: the operator's phase, its target and belief, its pen (and the workspace
edge), the commanded slave goal, the true TCP, the cup, the felt force, and the arm
joints at their limits. For a failed trial it prints, over the last seconds of the
failing phase, what stood in the way:

- pen: the pen within 1 cm of its workspace edge (edge hits counted);
- arm: the true TCP far from the commanded goal (the QP falling short, a joint at
  its limit);
- seen: the operator's belief far from the true TCP, or the gripper unseen;
- aim: the operator's remaining error to its target.

Run: `.venv/bin/python benchmarks/diagnose_trials.py --seeds 0-19 [--workers 2]`.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from itcm.taskmap import BasePose
from sim.operator import strategy as strat
from sim.operator.trial import TrialScenario, run_trial
from sim.physics import ARM_JOINTS, ROBOT_JOINTS
from sim.scene import SceneSettings, base_pose_from_task

EXPERT = BasePose(*base_pose_from_task(SceneSettings().expert_task), 0.03, 0.0)

LIMIT_MARGIN = 0.03
"""A joint this close to its range's end [rad] counts as at its limit."""


@dataclasses.dataclass
class Row:
    """One operator update's evidence (positions (3,) [m] in `base_footprint`)."""

    t: float
    phase: str
    target: np.ndarray | None
    belief: np.ndarray | None
    seen: bool
    tcp: np.ndarray
    goal: np.ndarray
    pen_room: float
    edge_hits: int
    force: float
    at_limit: tuple[str, ...]
    cup: np.ndarray | None
    cup_belief: np.ndarray | None


class Watcher:
    """A sink recording a `Row` at the end of each operator update."""

    def __init__(self) -> None:
        self.rows: list[Row] = []
        self.limits: dict[str, tuple[float, float]] | None = None

    def period(self, loop) -> None:
        if not loop.window_end:
            return
        op = loop.operator
        model = loop.physics.model
        if self.limits is None:
            self.limits = {
                n: tuple(model.jnt_range[model.joint(n).id])
                for n in ARM_JOINTS
                if model.jnt_limited[model.joint(n).id]
            }
        truth = loop.truth()
        q = dict(zip(ROBOT_JOINTS, truth.q, strict=True))
        at_limit = tuple(
            n for n, (lo, hi) in self.limits.items() if min(q[n] - lo, hi - q[n]) < LIMIT_MARGIN
        )
        target = None
        if op.cup is not None and op.place is not None and op.phase in strat.TARGETED:
            place = np.array([op.place[0], op.place[1], op.held_z])
            target = strat.target(op.settings.strategy, op.phase, op.cup, place, op.a)
        half = np.asarray(op.master.workspace) / 2
        self.rows.append(
            Row(
                t=loop.time,
                phase=op.phase,
                target=target,
                belief=None if op.gripper_belief is None else op.gripper_belief.copy(),
                seen=op.gripper_seen,
                tcp=truth.T_base_tcp[:3, 3].copy(),
                goal=loop.goal[:3, 3].copy(),
                pen_room=float(np.min(half - np.abs(op.pen))),
                edge_hits=op.outcome.edge_hits,
                force=float(np.linalg.norm(loop.force_m())),
                at_limit=at_limit,
                cup=None if truth.T_base_cup is None else truth.T_base_cup[:3, 3].copy(),
                cup_belief=None if op.cup is None else op.cup.copy(),
            )
        )

    def close(self) -> None:
        return None


def _cm(v: float) -> str:
    return f"{v * 100:5.1f}"


def diagnose(record: dict, rows: list[Row], window: float = 5.0) -> list[str]:
    """Lines describing the trial: phase durations and, when it failed, the last
    `window` seconds [s] of the phase it failed in."""
    events = record["events"]
    lines = []
    spans = []
    for (t0, p), (t1, _) in zip(events, [*events[1:], (record["sim_seconds"], "")], strict=True):
        spans.append(f"{p} {t1 - t0:.1f}")
    lines.append("  phases: " + ", ".join(spans))
    if record["success"]:
        return lines
    last = rows[-1].phase
    tail = [r for r in rows if r.phase == last and r.t >= rows[-1].t - window]
    if not tail:
        return lines
    aim = [
        np.linalg.norm(r.target - r.belief)
        for r in tail
        if r.target is not None and r.belief is not None
    ]
    seen_err = [np.linalg.norm(r.belief - r.tcp) for r in tail if r.belief is not None]
    lag = [np.linalg.norm(r.goal - r.tcp) for r in tail]
    truth_aim = [np.linalg.norm(r.target - r.tcp) for r in tail if r.target is not None]
    limits = sorted({n for r in tail for n in r.at_limit})
    r = tail[-1]
    lines.append(
        f"  in {last} (last {window:.0f} s): aim {_cm(np.mean(aim)) if aim else '  -  '} cm "
        f"(truth {_cm(np.mean(truth_aim)) if truth_aim else '  -  '}), belief-TCP "
        f"{_cm(np.mean(seen_err))} cm, goal-TCP (arm lag) {_cm(np.mean(lag))} cm, "
        f"seen {np.mean([x.seen for x in tail]) * 100:.0f} %, pen room "
        f"{_cm(min(x.pen_room for x in tail))} cm, edge hits {tail[0].edge_hits}→{r.edge_hits}, "
        f"force {max(x.force for x in tail):.2f} N, at limit {limits or '-'}"
    )
    fmt = lambda v: "None" if v is None else np.array2string(v, precision=3)  # noqa: E731
    lines.append(
        f"  last: target {fmt(r.target)} belief {fmt(r.belief)} tcp {fmt(r.tcp)} "
        f"goal {fmt(r.goal)}; cup {fmt(r.cup)} believed {fmt(r.cup_belief)}"
    )
    return lines


def _one(args: tuple[BasePose, int, int]) -> tuple[dict, list[str]]:
    pose, participant, seed = args
    start = time.perf_counter()
    w = Watcher()
    record = run_trial(TrialScenario(), pose, participant, 1, seed, watchers=[w])
    head = (
        f"seed {seed}: {'ok' if record['success'] else 'FAILED: ' + str(record['failure'])}"
        f" (sim {record['sim_seconds']:.0f} s, wall {time.perf_counter() - start:.0f} s,"
        f" edge hits {record['edge_hits']}, pushes {record['pushes_felt']},"
        f" corrections {record['corrections']}, missed grasps {record['missed_grasps']})"
    )
    return record, [head, *diagnose(record, w.rows)]


def _seeds(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        a, _, b = part.partition("-")
        out += list(range(int(a), int(b or a) + 1))
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="0-19", help="e.g. 0-19 or 3,5,7")
    parser.add_argument("--participant", type=int, default=0)
    parser.add_argument("--pose", help="x,y,yaw,lift in the task frame [m, rad, m]")
    parser.add_argument("--workers", type=int, default=1)
    args = parser.parse_args()
    pose = EXPERT
    if args.pose:
        x, y, yaw, lift = (float(v) for v in args.pose.split(","))
        pose = BasePose(x, y, yaw, lift, 0.0)
    jobs = [(pose, args.participant, s) for s in _seeds(args.seeds)]
    results = []
    with ProcessPoolExecutor(args.workers) as pool:
        for record, lines in pool.map(_one, jobs):  # in order, as they finish
            print("\n".join(lines), flush=True)
            results.append((record, lines))
    ok = sum(r["success"] for r, _ in results)
    print(f"\n{ok}/{len(results)} succeeded")
    return 0 if ok == len(results) else 1


if __name__ == "__main__":
    sys.exit(main())
