"""Speed of the Gymnasium pick-and-place and the simulated participant's success on it.

1. Environment steps per second (one step = one 20-ms control period) with random
   actions, without rendering and with the 320 × 240 head-camera image observed, in one
   process and in `gymnasium.vector.AsyncVectorEnv` over 2 (steps of both
   environments counted). Target: ≥ 2,000 steps/s without rendering on one core, taken
   as steps per CPU second of the process (the machine may be shared).
2. `OperatorPolicy`'s success rate over --episodes seeded episodes from ITCM-high,
   ITCM-low and the expert's pose (ITCM-high/low planned on --map for the scenario's
   task). Target: ≥ 90 % from ITCM-high.

Run: `MUJOCO_GL=egl .venv/bin/python benchmarks/bench_env.py --map MAP [--episodes 50]`;
`--part speed` or `--part success` runs one half. Exits 1 when a target is missed.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import gymnasium as gym
import numpy as np

import sim  # noqa: F401  (registers the environments)
from sim.envs import operator_policy
from sim.envs.evaluation import run_episode, summary

ENV_ID = "itcm/PickPlace-v0"
STEPS = 500
IMAGE_STEPS = 50  # software GL renders a 320×240 frame in tens of ms
TARGET_STEPS_PER_S = 2000.0
TARGET_HIGH_SUCCESS = 0.90


def _make(image: bool):
    def make() -> gym.Env:
        # "module:id": a spawned or forkserver worker imports sim.envs, which registers
        return gym.make(f"sim.envs:{ENV_ID}", image=image)

    return make


def single_rate(image: bool) -> tuple[float, float]:
    """(steps per wall second, steps per CPU second of this process): on a shared
    machine the second is what one core of its own would give."""
    env = _make(image)()
    env.reset(seed=0)
    env.action_space.seed(0)
    steps = IMAGE_STEPS if image else STEPS
    t, cpu = time.perf_counter(), time.process_time()
    for _ in range(steps):
        env.step(env.action_space.sample())
    rates = steps / (time.perf_counter() - t), steps / (time.process_time() - cpu)
    env.close()
    return rates


def vector_rate(image: bool, n: int = 2) -> float:
    # forkserver: a worker forked from a process that has rendered inherits its GL state
    envs = gym.vector.AsyncVectorEnv([_make(image) for _ in range(n)], context="forkserver")
    envs.reset(seed=0)
    envs.action_space.seed(0)
    steps = IMAGE_STEPS if image else STEPS
    t = time.perf_counter()
    for _ in range(steps):
        envs.step(envs.action_space.sample())
    rate = n * steps / (time.perf_counter() - t)
    envs.close()
    return rate


def speed() -> bool:
    cpu_rate = 0.0
    for image in (False, True):
        wall, cpu = single_rate(image)
        cpu_rate = cpu_rate or cpu
        name = f"one process, {'320×240 image' if image else 'no image'}"
        print(f"{name:34s} {wall:8.0f} env steps/s wall, {cpu:6.0f} per CPU second", flush=True)
    for image in (False, True):
        name = f"AsyncVectorEnv ×2, {'320×240 image' if image else 'no image'}"
        print(f"{name:34s} {vector_rate(image):8.0f} env steps/s wall", flush=True)
    ok = cpu_rate >= TARGET_STEPS_PER_S
    verdict = "met" if ok else "MISSED"
    print(f"target ≥ {TARGET_STEPS_PER_S:.0f} steps per CPU second without rendering: {verdict}")
    return ok


def success(map_path: str, episodes: int, poses: list[str]) -> bool:
    rates = {}
    for pose in poses:
        env = gym.make(ENV_ID, base_pose=pose, map_path=map_path)
        wall = time.perf_counter()
        eps = []
        for seed in range(episodes):
            eps.append(run_episode(env, operator_policy, seed))
            e = eps[-1]
            verdict = "success" if e.success else e.failure + (", cup placed" if e.placed else "")
            print(f"  {pose} seed {seed}: {verdict}", flush=True)
        env.close()
        s = summary(eps)
        rates[pose] = s["success_rate"]
        print(
            f"{pose:10s} success {s['successes']}/{episodes} = {100 * s['success_rate']:.0f} %; "
            f"cup placed at the end (itcm trial's success) {100 * s['placed_rate']:.0f} %; "
            f"failures {json.dumps(s['failures'], ensure_ascii=False)}; "
            f"tct {s['tct']}; {time.perf_counter() - wall:.0f} s wall",
            flush=True,
        )
    if "itcm-high" not in rates:
        return True
    ok = rates["itcm-high"] >= TARGET_HIGH_SUCCESS
    print(f"target ≥ {100 * TARGET_HIGH_SUCCESS:.0f} % from ITCM-high: {'met' if ok else 'MISSED'}")
    return ok


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--map", help="ITCM for itcm-high / itcm-low (needed by --part success)")
    p.add_argument("--episodes", type=int, default=50)
    p.add_argument("--part", choices=("speed", "success", "both"), default="both")
    p.add_argument("--poses", default="itcm-high,itcm-low,expert")
    args = p.parse_args()
    ok = True
    if args.part in ("speed", "both"):
        ok &= speed()
    if args.part in ("success", "both"):
        if args.map is None:
            p.error("--part success needs --map")
        ok &= success(args.map, args.episodes, args.poses.split(","))
    return 0 if ok else 1


if __name__ == "__main__":
    np.set_printoptions(precision=3)
    sys.exit(main())
