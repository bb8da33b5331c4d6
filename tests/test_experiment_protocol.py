"""The protocol: orders, repetition numbers, trial names, seeds."""

from __future__ import annotations

import pytest

from itcm.errors import InvalidSetting
from itcm.stats import CONDITIONS
from sim.experiment.protocol import Block, ProtocolSettings, blocks, laser_rng


def test_six_participants_take_each_order_once():
    b = blocks(ProtocolSettings())
    assert len(b) == 18
    orders = {tuple(x.condition for x in b if x.participant == k) for k in range(6)}
    assert len(orders) == 6 and all(sorted(o) == sorted(CONDITIONS) for o in orders)
    assert [x.order for x in b[:3]] == [1, 2, 3]
    # the 7th participant starts the orders again
    seven = blocks(ProtocolSettings(participants=7))
    assert [x.condition for x in seven[18:]] == [x.condition for x in seven[:3]]


def test_repetition_numbers_carry_over_between_blocks():
    s = ProtocolSettings(practice=7, repetitions=7, familiarisation=3)
    assert Block(0, "Expert", 1).repetition(s, 0) == 4  # after 3 familiarisation trials
    assert Block(0, "ITCM-low", 2).repetition(s, 0) == 3 + 14 + 1
    assert Block(0, "ITCM-low", 3).repetition(s, 15) == 3 + 28 + 16  # a retried failure
    assert Block(4, "ITCM-high", 2).trial_id(8) == "p04-itcm-high-08"


def test_seeds_are_the_experiments_and_differ_per_trial():
    a, b = laser_rng(3, 1, 5).random(4), laser_rng(3, 1, 5).random(4)
    assert (a == b).all()
    assert (laser_rng(3, 1, 6).random(4) != a).all() and (laser_rng(4, 1, 5).random(4) != a).all()


def test_bad_protocols_are_refused():
    with pytest.raises(InvalidSetting):
        ProtocolSettings(participants=0)
    with pytest.raises(InvalidSetting):
        ProtocolSettings(max_failures=-1)
