"""Case 9 of issue 7: what a packaged install needs besides the wheel test (test_wheel.py).

Built-in subcommands are found without entry points, the licence pyproject declares
is in the tree, MuJoCo's log is not committed and is ignored, and CI runs the lint.
"""

from __future__ import annotations

import subprocess
import sys
import tomllib

import itcm.cli
from tests.paths import ROOT


def test_builtin_subcommands_need_no_entry_points(tmp_path):
    """With no `itcm.commands` entry point installed (an editable install made before a
    subcommand was added), every built-in subcommand is still there."""
    script = (
        "import itcm.cli\n"
        "itcm.cli.entry_points = lambda group: []\n"
        "sub = itcm.cli.build_parser()._subparsers._group_actions[0].choices\n"
        "print(' '.join(sorted(sub)))\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, cwd=tmp_path, timeout=60
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == sorted(name for name, *_ in itcm.cli.BUILTIN_COMMANDS)


def test_the_declared_licence_is_in_the_tree():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["license"] == "Apache-2.0" and project["license-files"] == ["LICENSE"]
    text = (ROOT / "LICENSE").read_text()
    assert "Apache License" in text and "Version 2.0, January 2004" in text
    assert "END OF TERMS AND CONDITIONS" in text


def test_mujoco_log_and_outputs_are_ignored_and_not_committed():
    ignored = (ROOT / ".gitignore").read_text().split()
    assert {"MUJOCO_LOG.TXT", "out/"} <= set(ignored)
    assert not (ROOT / "MUJOCO_LOG.TXT").exists()


def test_ci_runs_the_lint_before_the_tests():
    steps = [line for line in (ROOT / ".ci" / "run").read_text().splitlines() if line.strip()]
    assert steps[-2:] == ["make lint", "make test"]
