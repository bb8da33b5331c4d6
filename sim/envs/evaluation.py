"""Running a policy on the environment for N seeded episodes: success and the metrics.

A policy is given as a factory `f(env, seed) -> policy`, called after each episode's
`reset(seed=seed)`; `policy(observation) -> action` is then called once per step. A
policy may say it is done (a true `finished` attribute, as `OperatorPolicy` when the
operator has uncoupled or given up; its `gave_up` then says why): the episode ends
there, failed unless the last step was a success.

The experiment's metrics (`itcm.metrics.trial_metrics`: tct, csa, cst, sal) come from
the pen as the master sampled it once per control period (the sample each goal is
mapped from) and the TCP's distance from the place position after every period.
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from itcm.errors import InvalidSetting
from itcm.metrics import MasterSignals, trial_metrics

PolicyFactory = Callable[[gym.Env, int], Callable[[dict[str, np.ndarray]], np.ndarray]]


def load_policy(spec: str) -> PolicyFactory:
    """The factory named `module:callable` (e.g. `sim.envs:operator_policy`)."""
    module_name, sep, name = spec.partition(":")
    if not sep or not module_name or not name:
        raise InvalidSetting(f"policy must be given as module:callable, got {spec!r}")
    try:
        module = importlib.import_module(module_name)
    except ImportError as err:
        raise InvalidSetting(f"policy {spec!r}: cannot import {module_name!r}: {err}") from None
    factory = getattr(module, name, None)
    if not callable(factory):
        raise InvalidSetting(f"policy {spec!r}: {module_name} has no callable {name!r}")
    return factory


@dataclass(frozen=True)
class Episode:
    """One evaluated episode.

    Attributes:
        seed: the reset's seed.
        success: the cup was placed and the TCP retreated (the environment's success).
        placed: at the end the cup stood released and upright inside the place circle,
            retreat or not (`itcm trial`'s success, which judges the cup where the
            operator left it).
        failure: why not ("" on success): the environment's reason, "time limit", or
            "policy finished" (with the policy's `gave_up` reason in brackets).
        steps: environment steps; seconds: simulated time [s].
        metrics: `TrialMetrics.as_dict()` of the pen and TCP, or None when the pen did
            not move (SPARC undefined).
    """

    seed: int
    success: bool
    placed: bool
    failure: str
    steps: int
    seconds: float
    metrics: dict[str, Any] | None

    def as_dict(self) -> dict[str, Any]:
        return {
            "seed": self.seed,
            "success": self.success,
            "placed": self.placed,
            "failure": self.failure,
            "steps": self.steps,
            "seconds": self.seconds,
            "metrics": self.metrics,
        }


def run_episode(env: gym.Env, factory: PolicyFactory, seed: int) -> Episode:
    """Run one episode from `reset(seed=seed)` until it terminates, is truncated or the
    policy is finished."""
    obs, info = env.reset(seed=seed)
    policy = factory(env, seed)
    u = env.unwrapped
    dt = u.loop.dt
    pen, buttons, tcp_t, tcp_d = [], [], [], []
    steps, failure, success = 0, "", False
    while True:
        action = policy(obs)
        pen.append(obs["pen"])
        buttons.append((action[7] > 0, action[6] > 0))
        obs, _, terminated, truncated, info = env.step(action)
        steps += 1
        tcp_t.append(info["time"])
        tcp_d.append(info["tcp_to_place"])
        if terminated or truncated:
            success = bool(info["is_success"])
            failure = "" if success else info["failure"] or "time limit"
            break
        if getattr(policy, "finished", False):
            reason = getattr(policy, "gave_up", None)
            failure = f"policy finished ({reason})" if reason else "policy finished"
            break
    b = np.asarray(buttons, bool)
    pen_a = np.asarray(pen)
    master = MasterSignals(
        t=np.arange(steps) * dt,
        position=pen_a[:, :3],
        rpy=np.unwrap(pen_a[:, 3:], axis=0),
        coupled=b[:, 0],
        gripper=b[:, 1],
        t0_ns=0,
    )
    try:
        metrics = trial_metrics(master, np.asarray(tcp_t), np.asarray(tcp_d)).as_dict()
    except InvalidSetting:
        metrics = None
    return Episode(seed, success, bool(info["placed"]), failure, steps, steps * dt, metrics)


def summary(episodes: list[Episode]) -> dict[str, Any]:
    """Success rate, the rate of episodes ending with the cup placed, failure counts and
    the mean and SD of each metric over the
    successful episodes (None when there are none)."""
    n = len(episodes)
    ok = [e for e in episodes if e.success]
    failures: dict[str, int] = {}
    for e in episodes:
        if not e.success:
            failures[e.failure] = failures.get(e.failure, 0) + 1
    out: dict[str, Any] = {
        "episodes": n,
        "successes": len(ok),
        "success_rate": len(ok) / n if n else math.nan,
        "placed_rate": sum(e.placed for e in episodes) / n if n else math.nan,
        "failures": failures,
    }
    for key in ("tct", "csa", "cst", "sal"):
        values = [e.metrics[key] for e in ok if e.metrics and e.metrics[key] is not None]
        sd = float(np.std(values, ddof=1)) if len(values) > 1 else 0.0
        out[key] = {"mean": float(np.mean(values)), "sd": sd} if values else None
    return out
