"""Paths of the repository that tests read (the source tree, the built-in scenarios)."""

from itcm.resources import SCENARIOS, SOURCE_TREE

ROOT = SOURCE_TREE
__all__ = ["ROOT", "SCENARIOS"]
