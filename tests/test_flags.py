"""Command-line number types: good values pass, bad ones are refused with a sentence."""

from __future__ import annotations

import argparse

import pytest

from itcm.commands.flags import finite_float, natural_int, positive_float, positive_int


@pytest.mark.parametrize(
    ("kind", "text", "value"),
    [
        (finite_float, "-0.5", -0.5),
        (finite_float, "1e9", 1e9),
        (positive_float, "0.1", 0.1),
        (positive_int, "3", 3),
        (natural_int, "0", 0),
    ],
)
def test_good_values_pass(kind, text, value):
    assert kind(text) == value


@pytest.mark.parametrize(
    ("kind", "text", "message"),
    [
        (finite_float, "inf", "must be a finite number"),
        (finite_float, "-inf", "must be a finite number"),
        (finite_float, "nan", "must be a finite number"),
        (finite_float, "1e308", "must be a finite number of at most 1e+09"),
        (finite_float, "x", "expected a number, got 'x'"),
        (positive_float, "0", "must be > 0, got '0'"),
        (positive_float, "-1", "must be > 0"),
        (positive_int, "0", "must be ≥ 1, got '0'"),
        (positive_int, "2.0", "expected a whole number"),
        (natural_int, "-5", "must be ≥ 0, got '-5'"),
    ],
)
def test_bad_values_are_refused_with_a_sentence(kind, text, message):
    with pytest.raises(argparse.ArgumentTypeError, match=message.replace("+", r"\+")):
        kind(text)
