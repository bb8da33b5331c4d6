"""MuJoCo's warnings: on stderr once `sim` is imported, never in a MUJOCO_LOG.TXT of the cwd."""

from __future__ import annotations

import subprocess
import sys

from tests.paths import ROOT

UNSTABLE = """
import mujoco, numpy as np
m = mujoco.MjModel.from_xml_string(
    '<mujoco><worldbody><body><freejoint/><geom size="0.1"/></body></worldbody></mujoco>')
d = mujoco.MjData(m)
d.qvel[0] = np.nan
mujoco.mj_step(m, d)
"""


def _run(tmp_path, script: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", script],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env={"PYTHONPATH": str(ROOT), "MUJOCO_GL": "egl"},
        timeout=60,
    )


def test_warnings_go_to_stderr_not_to_a_log_in_the_cwd(tmp_path):
    done = _run(tmp_path, "import sim\n" + UNSTABLE)
    assert done.returncode == 0, done.stderr
    assert "MuJoCo warning: Nan, Inf or huge value in QVEL at DOF 0" in done.stderr
    assert list(tmp_path.iterdir()) == []


def test_without_sim_mujoco_writes_its_log_into_the_cwd(tmp_path):
    """The control: the same warning without `sim` lands in MUJOCO_LOG.TXT."""
    done = _run(tmp_path, UNSTABLE)
    assert done.returncode == 0, done.stderr
    assert "QVEL" in (tmp_path / "MUJOCO_LOG.TXT").read_text()
