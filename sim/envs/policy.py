"""The simulated participant of `itcm trial` as a policy of the environment.

`OperatorPolicy` runs a `sim.operator.HumanOperator` at its own rate (it looks at
the head camera's segmentation and decides every 1 / `update_hz` s) and turns the
pen samples it gives into the environment's actions: per control period the pen
increment from where the pen is (the observation's `pen`) to the operator's pen
sample at the start of the period, normalised by the environment's steps, and its
gripper and coupling buttons. The master maps that sample as it maps the participant's in
`itcm trial`, so the goals are the trial's.

A policy here is anything called once per step with the observation and returning
the action; `make_policy`-style factories `f(env, seed)` build one per episode.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from itcm.errors import InvalidSetting
from sim.envs.pick_place import PickPlaceEnv
from sim.master import PenSamples
from sim.operator.human import HumanOperator
from sim.operator.participant import draw_participant
from sim.operator.trial import scene_knowledge


class OperatorPolicy:
    """The simulated participant `participant` of the experiment seeded `seed`, as a policy.

    Args:
        env: the environment (wrapped or not), pen control, after `reset`.
        seed: seeds the participant's draw and its noise (as `itcm trial --seed`).
        participant: k of the drawn participant; repetition: n ≥ 1 (practice).

    Attributes:
        operator: the `HumanOperator` (its `outcome` tells how it saw the trial).
        clipped: steps whose wanted increment exceeded the action's range.
    """

    def __init__(
        self, env: object, seed: int = 0, participant: int = 0, repetition: int = 1
    ) -> None:
        self.env: PickPlaceEnv = env.unwrapped  # type: ignore[attr-defined]
        if not isinstance(self.env, PickPlaceEnv) or self.env.control != "pen":
            raise InvalidSetting("OperatorPolicy drives a PickPlaceEnv with pen control")
        if self.env.loop is None:
            raise InvalidSetting("reset the environment before building its OperatorPolicy")
        sc = self.env.scenario
        who = draw_participant(sc.operator.participants, participant, seed)
        self.operator = HumanOperator(
            sc.operator,
            who,
            repetition,
            sc.master,
            scene_knowledge(self.env.physics.model),
            (seed, participant, repetition),
        )
        loop = self.env.loop
        self.periods_per_update = round(1.0 / (sc.operator.update_hz * loop.dt))
        self.samples = loop.samples_per_period
        self.clipped = 0
        self._window: PenSamples | None = None
        self._k = 0

    def __call__(self, observation: dict[str, np.ndarray]) -> np.ndarray:
        """The action (8,) of this step."""
        env, loop = self.env, self.env.loop
        if self._k % self.periods_per_update == 0:
            n, per = self.periods_per_update, self.samples
            t = loop.time + np.arange(n * per) / per * loop.dt
            self._window = self.operator.act(env.percept(), t)
        j = (self._k % self.periods_per_update) * self.samples
        self._k += 1
        w = self._window
        pen = observation["pen"]
        move = (w.position[j] - pen[:3]) / env.step_size
        R_now = Rotation.from_euler("ZYX", pen[5:2:-1])
        R_want = Rotation.from_euler("ZYX", w.rpy[j, ::-1])
        turn = (R_want * R_now.inv()).as_rotvec() / env.settings.rot_step
        buttons = np.where([w.gripper[j], w.coupled[j]], 1.0, -1.0)
        action = np.concatenate([move, turn, buttons])
        if np.abs(action[:6]).max() > 1.0 + 1e-9:
            self.clipped += 1
        return np.clip(action, -1.0, 1.0).astype(np.float32)

    @property
    def finished(self) -> bool:
        """The operator has uncoupled (done) or given up."""
        return self.operator.finished

    @property
    def gave_up(self) -> str | None:
        """Why the operator gave up, if it did."""
        return self.operator.outcome.gave_up


def operator_policy(env: object, seed: int) -> OperatorPolicy:
    """`itcm evaluate`'s factory form of `OperatorPolicy` (participant 0, repetition 1)."""
    return OperatorPolicy(env, seed)
