"""How faithful a map is to its recording: offsets, lifts, the nearest-sample rule.

    python benchmarks/bench_map_fidelity.py [BAGS...]

Without BAGS it records the default 4-minute raster sweep (`scenarios/
workspace_sweep.toml` cut to 4 minutes, 2 shards) into a temporary folder. Then,
for the map built with each nearest-sample rule (`[build] nearest`):

- the offsets of the kept samples from their cell centres: per axis mean and
  largest |offset|, the total (Euclidean) offset and the rotation [deg];
- the level cells (roll and pitch bins 0) per base layer;
- for `pick_and_place.toml` and `pick_and_place_table_aware.toml`: the TS-ITCM's
  cells, their lifts, the share at a recorded lift, and the best and worst pose
  (task frame; the task frame seen from the base, as the thesis' Table 1; distance
  and turn from the Expert pose);
- how many cells keep another sample, and whether best and worst change, under
  the thesis' literal rule.

Target (issue 8): ≥ 95 % of the TS-ITCM cells of the default task at a recorded
lift (within 1 mm); exits 1 when missed. The merge uses only level cells in a
recorded lift's layer (`itcm.merge`), so the target holds by construction; what the
recording's tilt costs shows as the level cells off those layers, printed here.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

from itcm.build_settings import BuildSettings
from itcm.builder import build_map
from itcm.commands.plan import expert_pose, table1
from itcm.lifts import file_lifts
from itcm.map import ItcmMap
from itcm.merge import plan
from itcm.recording import expand_paths, load_recording
from itcm.robot import TiagoKinematics
from itcm.scenario import load_task_settings
from itcm.selection import cell_offsets

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ("pick_and_place.toml", "pick_and_place_table_aware.toml")
TARGET_SHARE = 0.95
DEFAULT_MINUTES = 4.0  # `itcm demo`'s default sweep


def _record(out: Path) -> list[Path]:
    from sim.recorder import RecordSettings, record
    from sim.scene import SceneSettings

    settings = RecordSettings(minutes=DEFAULT_MINUTES, shards=2, master_log=False)
    record(SceneSettings(), settings, out, show_progress=False)
    return expand_paths([out])


def _offsets(m: ItcmMap) -> str:
    dp, angle = cell_offsets(m.grid, m.cells, m.T_tcp_base)
    mean, big = 100 * np.abs(dp).mean(axis=0), 100 * np.abs(dp).max(axis=0)
    total = 100 * np.linalg.norm(dp, axis=1)
    return (
        f"  offsets from the cell centres [cm]: mean x {mean[0]:.2f} y {mean[1]:.2f} "
        f"z {mean[2]:.2f}, largest x {big[0]:.2f} y {big[1]:.2f} z {big[2]:.2f}; total mean "
        f"{total.mean():.2f}, largest {total.max():.2f}; rotation mean "
        f"{math.degrees(angle.mean()):.1f} deg, largest {math.degrees(angle.max()):.1f} deg"
    )


def _pose(name: str, pose, expert) -> str:
    row = table1(pose, expert)
    return (
        f"    {name}: base x {pose.x:+.3f} y {pose.y:+.3f} m yaw {math.degrees(pose.yaw):+.1f} "
        f"deg lift {pose.lift:.3f} m score {pose.score:.3f} | task from the base x "
        f"{row['x']:+.3f} y {row['y']:+.3f} m θ {row['theta_deg']:+.1f} deg | from Expert "
        f"{row['from_expert_m']:.3f} m {row['from_expert_deg']:+.1f} deg"
    )


def main(argv: list[str]) -> int:
    kin = TiagoKinematics()
    with tempfile.TemporaryDirectory() as tmp:
        paths = expand_paths(argv) if argv else _record(Path(tmp) / "sweep")
        recordings = [load_recording([p]) for p in paths]
    settings = BuildSettings()
    lifts = [r.lift() for r in recordings]
    sources = [s for r in recordings for s in r.sources]
    ref, per_file = file_lifts(lifts, sources, settings.grid.step, settings.lift_tolerance)
    recorded = np.unique([ref + f.layer * settings.grid.step for f in per_file])
    q = np.concatenate([r.arm() for r in recordings])
    lift = np.concatenate(lifts)
    print(f"{len(q)} samples from {len(paths)} file(s); recorded lifts {np.round(recorded, 4)} m")
    maps = {}
    for rule in ("closeness", "distance_product"):
        rule_settings = dataclasses.replace(settings, nearest=rule)
        m = build_map(q, lift, kin, rule_settings, sources, ref)
        maps[rule] = m
        level = (m.cells[:, 3] == 0) & (m.cells[:, 4] == 0)
        layers, counts = np.unique(m.cells[level, 2], return_counts=True)
        on = np.isin(m.cells[:, 2], m.meta.lift_layers)
        print(
            f"rule {rule}: {len(m)} cells, {level.sum()} level, of which {(level & on).sum()} in "
            f"a recorded lift's layer {m.meta.lift_layers} (the merge uses only those); "
            "level cells per layer"
        )
        per_layer = zip(layers, counts, strict=True)
        print("  " + ", ".join(f"{int(a):+d}: {int(b)}" for a, b in per_layer))
        print(_offsets(m))
    a, b = maps["closeness"], maps["distance_product"]
    same_cells = np.array_equal(a.cells, b.cells)
    moved = np.any(np.abs(a.T_tcp_base - b.T_tcp_base) > 1e-12, axis=(1, 2)) if same_cells else None
    changed = int(moved.sum()) if moved is not None else -1
    delta = np.abs(a.score - b.score) if same_cells else np.full(1, np.nan)
    print(
        f"literal rule: {changed} of {len(a)} cells keep another sample, "
        f"{int(np.sum(delta > 1e-3))} change their score by more than 0.001 "
        f"(largest change {delta.max():.3f})"
    )
    share_default = 1.0
    for name in SCENARIOS:
        task_settings = load_task_settings(ROOT / "scenarios" / name)
        expert = expert_pose(task_settings)
        results = {}
        for rule, m in maps.items():
            _, tm = plan(m, task_settings)
            results[rule] = tm
            at = np.abs(tm.lift[:, None] - recorded[None]).min(axis=1) < 1e-3
            values, counts = np.unique(tm.lift.round(4), return_counts=True)
            per_lift = ", ".join(f"{v:.3f}: {c}" for v, c in zip(values, counts, strict=True))
            print(
                f"{name} ({rule}): {len(tm)} base cells, {100 * at.mean():.1f} % at a recorded "
                f"lift; cells per lift {per_lift}"
            )
            print(_pose("best", tm.best, expert))
            print(_pose("worst", tm.worst, expert))
            if rule == "closeness" and name == SCENARIOS[0]:
                share_default = float(at.mean())
        for which in ("best", "worst"):
            p, r = getattr(results["closeness"], which), getattr(results["distance_product"], which)
            same = (p.x, p.y, p.yaw, p.lift) == (r.x, r.y, r.yaw, r.lift)
            print(f"  {which} under the literal rule: {'unchanged' if same else 'changed'}")
    ok = share_default >= TARGET_SHARE
    print(
        f"target: ≥ {100 * TARGET_SHARE:.0f} % of the default task's TS-ITCM at a recorded lift: "
        f"{100 * share_default:.1f} % {'met' if ok else 'MISSED'}"
    )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
