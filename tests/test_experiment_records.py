"""Strict JSON of the experiment's records: null for a missing number, read back as NaN."""

from __future__ import annotations

import dataclasses
import json
import math

import pytest

from itcm.report import TrialRow
from sim.experiment.records import nan_if_none, strict, to_json, trial_row


def _refuse(word: str) -> float:
    raise ValueError(f"not strict JSON: {word}")


def strict_loads(text: str):
    """`json.loads` that rejects NaN, Infinity and -Infinity, as strict readers do."""
    return json.loads(text, parse_constant=_refuse)


ROW = TrialRow(
    participant=1,
    condition="Expert",
    order=2,
    repetition=0,
    practice=False,
    success=False,
    failure="bag: never coupled",
    tct=None,
    csa=math.nan,
    cst=math.nan,
    sal=math.nan,
    ldlj=math.nan,
    approach_s=None,
    transfer_s=None,
    retreat_s=None,
    gripper_actions=0,
    pose_error_m=0.012,
    pose_error_rad=-0.003,
)


def test_non_finite_numbers_are_written_as_null_and_strict_readers_accept_it():
    value = {"a": [1.5, math.nan, {"b": math.inf, "c": -math.inf}], "d": (2, "NaN"), "e": None}
    with pytest.raises(ValueError, match="NaN"):
        strict_loads(json.dumps(value))  # what the writers gave before
    assert strict_loads(to_json(value)) == {
        "a": [1.5, None, {"b": None, "c": None}],
        "d": [2, "NaN"],
        "e": None,
    }


def test_a_row_reads_back_the_same_from_null_and_from_nan():
    record = {"row": dataclasses.asdict(ROW)}
    new = trial_row(strict_loads(to_json(record)))
    old = trial_row(json.loads(json.dumps(record)))  # a file of before: NaN
    assert repr(new) == repr(old) == repr(ROW)  # repr: NaN equals NaN as text
    assert new.tct is None and math.isnan(new.csa) and new.pose_error_m == 0.012
    assert math.isnan(nan_if_none(None)) and nan_if_none(0.25) == 0.25
    assert strict(ROW.pose_error_rad) == -0.003
