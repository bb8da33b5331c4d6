"""The experimenter's verdict on a trial (`sim.operator.trial.verdict`)."""

import pytest

from sim.operator.trial import TrialSettings, verdict

S = TrialSettings()


def test_a_placed_cup_and_a_retreat_is_a_success_timed_from_coupling():
    assert verdict(S, None, True, 0.01, 41.5, 1.25) == (None, pytest.approx(40.25))


def test_a_release_without_the_retreat_has_no_tct_and_fails():
    failure, tct = verdict(S, None, True, 0.01, None, 1.25)
    assert tct is None and failure == f"no retreat to {S.retreat_distance:.2f} m from the place"


@pytest.mark.parametrize(("upright", "distance"), [(False, 0.0), (True, S.circle_radius + 1e-3)])
def test_a_cup_fallen_or_outside_the_circle_fails(upright, distance):
    assert verdict(S, None, upright, distance, 41.5, 1.25) == (
        "cup outside the place circle",
        None,
    )


def test_an_earlier_failure_is_kept():
    assert verdict(S, "cup fell", True, 0.0, 41.5, 1.25) == ("cup fell", None)
