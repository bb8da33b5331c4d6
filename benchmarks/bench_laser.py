"""Accuracy of the laser's table pose (sim/laser.py) against the scene's truth.

For three base poses (the expert's, and two turned ±25–29° away from the table) and
range noise 0, 1, 2, 3 cm: the task frame from 10 scans at 10 Hz, over 10 seeds;
prints the mean and largest position error [mm] and the RMS and largest yaw error
[deg], and the largest base-pose error of driving to the expert pose by the
estimate. Target at the default noise (1 cm): position ≤ 10 mm, yaw ≤ 1.5°, the
placed base ≤ 20 mm. Run: `.venv/bin/python benchmarks/bench_laser.py`.
"""

from __future__ import annotations

import math
import sys

import numpy as np

from sim.laser import LaserSettings, locate_table, placement_error
from sim.physics import Physics
from sim.scene import base_pose_from_task

POSES = {
    "expert": (0.88, 0.20, math.radians(2.9)),
    "turned right": (0.75, -0.30, math.radians(-25.0)),
    "turned left": (1.10, 0.10, 0.5),
}
NOISES = (0.0, 0.01, 0.02, 0.03)  # m
SEEDS = range(10)
EXPERT_BASE_IN_TASK = (-0.9, -0.15, -math.radians(2.9))  # roughly the expert's base


def main() -> int:
    physics = Physics()
    failed = False
    for name, task in POSES.items():
        physics.reset()
        physics.set_base_pose(base_pose_from_task(task))
        physics.forward()
        for noise in NOISES:
            pos, yaw, placed = [], [], []
            for seed in SEEDS:
                est = locate_table(
                    physics, np.random.default_rng(seed), LaserSettings(range_noise=noise)
                )
                pos.append(1e3 * math.hypot(est[0] - task[0], est[1] - task[1]))
                yaw.append(math.degrees(math.remainder(est[2] - task[2], 2 * math.pi)))
                placed.append(1e3 * placement_error(est, task, EXPERT_BASE_IN_TASK)[1])
            yaw_a = np.abs(yaw)
            print(
                f"{name:>12}, noise {100 * noise:.0f} cm: position mean {np.mean(pos):.1f} "
                f"max {max(pos):.1f} mm; yaw rms {math.sqrt(np.mean(np.square(yaw))):.2f} "
                f"max {yaw_a.max():.2f} deg; placed base max {max(placed):.1f} mm"
            )
            if noise == LaserSettings().range_noise and (
                max(pos) > 10 or yaw_a.max() > 1.5 or max(placed) > 20
            ):
                failed = True
    physics.close()
    print("target missed" if failed else "targets met")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
