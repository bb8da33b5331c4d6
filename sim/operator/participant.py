"""People differ, and practice helps: a simulated participant's parameters.

Model: participant k draws, from its own seeded generator, a speed factor and a
noise factor (log-normal around 1), a rotation compensation (normal, clipped to
[0, 1]), a caution (log-normal: a cautious participant aims finer and drives
slower) and a learning exponent α (uniform). At repetition n (1, 2, …) its
movement and thinking times shrink by the power law n^(−α) (Newell & Rosenbloom
1981).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from itcm.errors import InvalidSetting
from sim.operator.frames import FrameSettings
from sim.operator.movement import MovementSettings


@dataclass(frozen=True)
class ParticipantSettings:
    """Distributions participants are drawn from (a scenario's `[operator.participants]`).

    Attributes:
        speed_sd: log-normal σ of the speed factor (0.2: our guess).
        noise_sd: log-normal σ of the endpoint-noise factor (0.2: our guess).
        compensation_mean, compensation_sd: rotation compensation c (0.8 ± 0.1: our
            guess; under-rotation is the common error of mental rotation).
        caution_sd: log-normal σ of the caution factor (0.15: our guess).
        alpha_range: learning exponent α range (0.2–0.4 for motor tasks, Newell &
            Rosenbloom 1981).
    """

    speed_sd: float = 0.2
    noise_sd: float = 0.2
    compensation_mean: float = 0.8
    compensation_sd: float = 0.1
    caution_sd: float = 0.15
    alpha_range: tuple[float, float] = (0.2, 0.4)

    def __post_init__(self) -> None:
        if min(self.speed_sd, self.noise_sd, self.compensation_sd, self.caution_sd) < 0:
            raise InvalidSetting(f"participant spreads must be ≥ 0: {self}")
        if not 0 <= self.alpha_range[0] <= self.alpha_range[1]:
            raise InvalidSetting(f"alpha_range must be increasing and ≥ 0: {self.alpha_range}")


@dataclass(frozen=True)
class Participant:
    """One simulated participant (factors are 1 for the average person).

    Attributes:
        index: participant number k.
        speed: time factor on Fitts' a and b (> 1: slower).
        noise: factor on the endpoint spread.
        compensation: rotation compensation c ∈ [0, 1].
        caution: factor dividing tolerance and top speed (> 1: more careful).
        alpha: learning exponent.
    """

    index: int
    speed: float = 1.0
    noise: float = 1.0
    compensation: float = 0.8
    caution: float = 1.0
    alpha: float = 0.3

    def practice(self, repetition: int) -> float:
        """Time factor n^(−α) at repetition n ≥ 1."""
        if repetition < 1:
            raise InvalidSetting(f"repetition must be ≥ 1, got {repetition}")
        return float(repetition ** (-self.alpha))

    def movement(self, base: MovementSettings, repetition: int) -> MovementSettings:
        """The movement model of this participant at repetition n."""
        f = self.speed * self.practice(repetition)
        return dataclasses.replace(
            base,
            fitts_a=base.fitts_a * f,
            fitts_b=base.fitts_b * f,
            endpoint_cv=base.endpoint_cv * self.noise,
            tolerance=base.tolerance / self.caution,
            max_speed=base.max_speed / self.caution,
        )

    def frames(self, base: FrameSettings, repetition: int) -> FrameSettings:
        """The mental-rotation model of this participant at repetition n."""
        return dataclasses.replace(
            base,
            seconds_per_rad=base.seconds_per_rad * self.practice(repetition),
            compensation=self.compensation,
        )


def draw_participant(settings: ParticipantSettings, index: int, seed: int) -> Participant:
    """Participant `index` of an experiment seeded `seed` (the same pair, the same person)."""
    rng = np.random.default_rng([seed, index])
    s = settings
    return Participant(
        index=index,
        speed=float(np.exp(s.speed_sd * rng.standard_normal())),
        noise=float(np.exp(s.noise_sd * rng.standard_normal())),
        compensation=float(
            np.clip(s.compensation_mean + s.compensation_sd * rng.standard_normal(), 0, 1)
        ),
        caution=float(np.exp(s.caution_sd * rng.standard_normal())),
        alpha=float(rng.uniform(*s.alpha_range)),
    )
