"""The pick-and-place as Gymnasium environments (registered when `sim` is imported).

`gymnasium.make("itcm/PickPlace-v0", base_pose=..., render_mode=...)`: the pen's
increments; `itcm/PickPlaceGoal-v0`: the TCP goal's; `itcm/PickPlacePrivileged-v0`:
the pen's, with the cup's pose observed. `OperatorPolicy`: the simulated participant.
Workers of `AsyncVectorEnv` started by spawn or forkserver have not imported `sim`:
make them with `gymnasium.make("sim.envs:itcm/PickPlace-v0", ...)`, which imports it.
"""

from sim.envs.pick_place import EnvSettings, PenOperator, PickPlaceEnv
from sim.envs.policy import OperatorPolicy, operator_policy
from sim.envs.registration import VARIANTS, register_envs

register_envs()

__all__ = [
    "VARIANTS",
    "EnvSettings",
    "OperatorPolicy",
    "PenOperator",
    "PickPlaceEnv",
    "operator_policy",
]
