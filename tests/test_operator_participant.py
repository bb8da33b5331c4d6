"""Participants: seeded draws, the power law of practice."""

from __future__ import annotations

import numpy as np
import pytest

from itcm.errors import InvalidSetting
from sim.operator.frames import FrameSettings
from sim.operator.movement import MovementSettings
from sim.operator.participant import Participant, ParticipantSettings, draw_participant


def test_same_seed_same_person_and_people_differ():
    s = ParticipantSettings()
    assert draw_participant(s, 2, 5) == draw_participant(s, 2, 5)
    people = [draw_participant(s, k, 5) for k in range(30)]
    speeds = np.array([p.speed for p in people])
    assert len(set(speeds)) == 30
    assert np.std(np.log(speeds)) == pytest.approx(0.2, rel=0.4)
    assert all(0.2 <= p.alpha <= 0.4 and 0 <= p.compensation <= 1 for p in people)


def test_power_law_of_practice():
    p = Participant(0, speed=1.2, alpha=0.3)
    assert p.practice(1) == 1.0
    assert p.practice(8) == pytest.approx(8**-0.3)
    m = p.movement(MovementSettings(), 8)
    assert m.fitts_b == pytest.approx(0.35 * 1.2 * 8**-0.3)
    f = p.frames(FrameSettings(), 4)
    assert f.seconds_per_rad == pytest.approx(1.203 * 4**-0.3)
    assert f.compensation == p.compensation
    with pytest.raises(InvalidSetting):
        p.practice(0)


def test_caution_aims_finer_and_slower():
    m = Participant(0, caution=2.0).movement(MovementSettings(), 1)
    assert m.tolerance == pytest.approx(0.005) and m.max_speed == pytest.approx(0.225)
