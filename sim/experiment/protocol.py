"""The protocol: who does which condition when, how often, and with which seeds.

N participants; participant k takes the conditions in the k-th of the 3! = 6 orders
(`itertools.permutations` of `CONDITIONS`, cycling when N > 6). Per condition a
block: `practice` practice repetitions (kept whatever their outcome), then
recorded repetitions until `repetitions` succeeded; a failed recorded trial is
counted and retried, up to `max_failures` failures per block.

Familiarisation and learning: a participant has done `familiarisation` free trials
before its first block (not simulated: they only move its practice count on), and
its practice count carries over from block to block. The operator's repetition
number n (its learning, `sim.operator.participant.Participant.practice`) of trial j
(0, 1, …) of the block in position o (1 … 3) is

    n = familiarisation + (o − 1) · (practice + repetitions) + j + 1,

nominal counts, so every block can run on its own (in parallel) and a retried
failure still moves n on.

Seeds: one experiment seed S. Participant k is drawn from (S, k)
(`draw_participant`), its operator's noise in a trial from (S, k, n) (`HumanOperator`),
the laser's range noise from (S, k, n, `LASER_STREAM`).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from itcm.errors import InvalidSetting
from itcm.stats import CONDITIONS

LASER_STREAM = 1
"""Stream number of the laser's generator next to the operator's (S, k, n)."""

ORDERS: tuple[tuple[str, ...], ...] = tuple(itertools.permutations(CONDITIONS))
"""The 6 orders of the 3 conditions; participant k takes ORDERS[k % 6]."""


@dataclass(frozen=True)
class ProtocolSettings:
    """A scenario's `[experiment]` table.

    Attributes:
        participants: N (6: each order once, as the thesis).
        practice: practice repetitions per condition (7, SPEC.md §6).
        repetitions: successful recorded repetitions per condition (7, SPEC.md §6).
        familiarisation: free trials before the first condition (3: our guess of a
            short familiarisation phase).
        max_failures: failed recorded trials allowed per condition before the block
            stops short (7: our choice, as many as the repetitions).
        seed: the experiment seed S.
    """

    participants: int = 6
    practice: int = 7
    repetitions: int = 7
    familiarisation: int = 3
    max_failures: int = 7
    seed: int = 0

    def __post_init__(self) -> None:
        if self.participants < 1 or self.repetitions < 1:
            raise InvalidSetting(f"participants and repetitions must be ≥ 1: {self}")
        if min(self.practice, self.familiarisation, self.max_failures, self.seed) < 0:
            raise InvalidSetting(
                f"practice, familiarisation, max_failures, seed must be ≥ 0: {self}"
            )


@dataclass(frozen=True)
class Block:
    """One participant's trials of one condition.

    Attributes:
        participant: k; condition: its name; order: its position 1 … 3.
    """

    participant: int
    condition: str
    order: int

    def repetition(self, settings: ProtocolSettings, j: int) -> int:
        """The operator's repetition number n ≥ 1 of the block's trial j ≥ 0."""
        per_block = settings.practice + settings.repetitions
        return settings.familiarisation + (self.order - 1) * per_block + j + 1

    def trial_id(self, j: int) -> str:
        """Folder name of trial j: participant, condition and j, e.g. "p03-itcm-low-08"."""
        return f"p{self.participant:02d}-{self.condition.lower()}-{j:02d}"


def blocks(settings: ProtocolSettings) -> list[Block]:
    """Every block, participant by participant, in each participant's order."""
    return [
        Block(k, condition, o + 1)
        for k in range(settings.participants)
        for o, condition in enumerate(ORDERS[k % len(ORDERS)])
    ]


def laser_rng(seed: int, participant: int, repetition: int) -> np.random.Generator:
    """The laser's generator of trial (S, k, n)."""
    return np.random.default_rng([seed, participant, repetition, LASER_STREAM])
