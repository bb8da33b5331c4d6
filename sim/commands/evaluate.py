"""`itcm evaluate POLICY --pose P --episodes N`: a policy's success rate and metrics.

POLICY is `module:callable`, a factory `f(env, seed)` returning the policy
(`policy(observation) -> action`), e.g. `sim.envs:operator_policy`, the simulated
participant of `itcm trial`. Episode i is reset with seed `--seed` + i; the time
limit is the scenario's `[trial] max_seconds`. Prints the
summary (success rate, failures, mean and SD of tct, csa, cst, sal over the
successes) as JSON; with --out also writes it and every episode there.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import gymnasium as gym

from itcm import outputs
from itcm.atomic import atomic_path
from itcm.errors import InvalidSetting
from sim.commands.trial import trial_scenario
from sim.envs.evaluation import load_policy, run_episode, summary
from sim.envs.pick_place import DEFAULT_SCENARIO
from sim.envs.registration import VARIANTS

OUTPUT_KIND = "itcm-evaluate"


def _earlier_evaluation(path: Path) -> str | None:
    """None if `path` is an earlier `itcm evaluate` output, else why not."""
    try:
        kind = json.loads(path.read_text()).get("kind")
    except (OSError, ValueError, AttributeError):
        return "it is not a JSON object"
    return None if kind == OUTPUT_KIND else "it is not an `itcm evaluate` output"


EVALUATION = outputs.OutputKind("evaluation (JSON)", (".json",), _earlier_evaluation)


def _evaluate(args: argparse.Namespace) -> int:
    if args.episodes < 1:
        raise InvalidSetting(f"--episodes must be ≥ 1, got {args.episodes}")
    if args.env not in VARIANTS:
        raise InvalidSetting(f"--env must be one of {sorted(VARIANTS)}, got {args.env!r}")
    out = Path(args.out) if args.out else None
    inputs = [args.scenario, *([args.map] if args.map else [])]
    with outputs.claimed([(out, EVALUATION)], overwrite=args.overwrite, inputs=inputs):
        return _run(args, out)


def _run(args: argparse.Namespace, out: Path | None) -> int:
    factory = load_policy(args.policy)
    scenario = trial_scenario(args.scenario)
    limit = round(scenario.trial.max_seconds * scenario.controller.rate_hz)
    env = gym.make(
        args.env,
        max_episode_steps=limit,
        base_pose=args.pose,
        map_path=args.map,
        scenario=args.scenario,
    )
    try:
        episodes = [run_episode(env, factory, args.seed + i) for i in range(args.episodes)]
    finally:
        env.close()
    result = {
        "kind": OUTPUT_KIND,
        "policy": args.policy,
        "env": args.env,
        "pose": args.pose,
        "seed": args.seed,
        **summary(episodes),
    }
    print(json.dumps(result, indent=1))
    if out is not None:
        result["episode_list"] = [e.as_dict() for e in episodes]
        with atomic_path(out, ".json") as tmp:
            tmp.write_text(json.dumps(result, indent=1, allow_nan=False) + "\n")
    return 0


def add_evaluate_command(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "evaluate",
        help="a policy's success rate and metrics on the pick-and-place environment",
        description="Runs POLICY (module:callable, a factory f(env, seed) of the policy) "
        "for N seeded episodes of the Gymnasium pick-and-place from a base pose; prints "
        "the success rate and the mean tct, csa, cst and sal of the successes.",
    )
    p.add_argument("policy", help="module:callable, e.g. sim.envs:operator_policy")
    p.add_argument(
        "--pose",
        default="expert",
        help="expert, itcm-high, itcm-low, or X,Y,YAW_DEG of the base in the task frame",
    )
    p.add_argument("--map", help="ITCM (.itcm.npz) for --pose itcm-high / itcm-low")
    p.add_argument("--episodes", type=int, default=10, help="episodes (default 10)")
    p.add_argument("--seed", type=int, default=0, help="seed of the first episode (default 0)")
    p.add_argument(
        "--scenario", default=str(DEFAULT_SCENARIO), help="scenario TOML (default operator.toml)"
    )
    p.add_argument("--env", default="itcm/PickPlace-v0", help="registered variant")
    p.add_argument("--out", help="also write the summary and every episode to this JSON")
    p.add_argument("--overwrite", action="store_true", help="replace an earlier --out")
    p.set_defaults(func=_evaluate)
