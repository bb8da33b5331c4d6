"""`itcm demo`: its default scenario is the repository's pick-and-place."""

from __future__ import annotations

import argparse

from sim.commands.demo import add_demo_command
from tests.paths import SCENARIOS


def test_default_scenario_is_the_repositorys_pick_and_place():
    parser = argparse.ArgumentParser()
    add_demo_command(parser.add_subparsers())
    args = parser.parse_args(["demo"])
    assert args.scenario == str(SCENARIOS / "pick_and_place.toml")
    assert (SCENARIOS / "pick_and_place.toml").is_file()
