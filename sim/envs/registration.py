"""The registered variants of the pick-and-place environment (string entry points:
`gymnasium.make` imports the environment's module, and a subprocess of
`AsyncVectorEnv` re-registers by importing `sim`)."""

from __future__ import annotations

from gymnasium.envs.registration import register

from sim.controller import ControllerSettings
from sim.operator.trial import TrialSettings

ENTRY_POINT = "sim.envs.pick_place:PickPlaceEnv"
MAX_EPISODE_STEPS = round(TrialSettings().max_seconds * ControllerSettings().rate_hz)
"""The trial's time limit in control periods (150 s at 50 Hz); a scenario with other
limits passes `max_episode_steps=` to `gymnasium.make`."""

VARIANTS: dict[str, dict[str, object]] = {
    "itcm/PickPlace-v0": {},
    "itcm/PickPlaceGoal-v0": {"control": "goal"},
    "itcm/PickPlacePrivileged-v0": {"privileged": True},
}
"""Environment id → its keyword arguments: the pen's increments; the TCP goal's
increments; the pen's with the cup's pose observed."""


def register_envs() -> None:
    """Register every variant (once per process)."""
    for env_id, kwargs in VARIANTS.items():
        register(
            id=env_id,
            entry_point=ENTRY_POINT,
            max_episode_steps=MAX_EPISODE_STEPS,
            kwargs=kwargs,
        )
