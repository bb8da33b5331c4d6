"""Recordings at several lifts: each file's lift, held; files a whole number of steps apart."""

from __future__ import annotations

import numpy as np
import pytest

from itcm.errors import InvalidRecording
from itcm.lifts import file_lifts


def test_lifts_a_step_apart_get_their_own_layers(rng):
    lifts = [0.13 + rng.uniform(-0.002, 0.002, 500), 0.03 + rng.uniform(-0.002, 0.002, 300)]
    ref, files = file_lifts(lifts, ["high.bag", "low.bag"], step=0.05, tolerance=0.005)
    assert ref == pytest.approx(np.median(lifts[1]))
    assert [f.layer for f in files] == [2, 0]
    assert [f.samples for f in files] == [500, 300]
    assert files[0].median == pytest.approx(np.median(lifts[0]))
    assert "high.bag: 500 samples at lift 0.13" in files[0].line()


def test_lifts_that_would_share_a_layer_are_refused_naming_both_files():
    both = r"b\.bag at lift 0\.1000 m and a\.bag at lift 0\.0300 m"
    with pytest.raises(InvalidRecording, match=both):
        file_lifts([np.full(10, 0.03), np.full(10, 0.10)], ["a.bag", "b.bag"], 0.05, 0.005)


def test_a_lift_that_was_not_held_is_refused():
    moving = np.linspace(0.0, 0.2, 100)
    with pytest.raises(InvalidRecording, match=r"moving\.bag: the lift was not held"):
        file_lifts([moving], ["moving.bag"], 0.05, 0.005)
