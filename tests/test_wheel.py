"""The built wheel works on its own: installed into a fresh venv, run from another folder.

The wheel is built from a copy of the source tree (`pip wheel --no-deps`; a
build writes into the tree it builds) and installed
without its dependencies into a venv made for the test. Its dependencies
(MuJoCo, Pinocchio, ...) are those of the environment running the test: a `.pth`
file of the fresh venv lists that environment's site-packages, and copies its
other `.pth` files (Pinocchio's cmeel prefix) except the editable install's, so
the project itself can only come from the wheel. The test checks it does.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import imageio.v3 as iio
import pytest

from tests.paths import ROOT, SCENARIOS

ENV = {k: v for k, v in os.environ.items() if k not in {"PYTHONPATH", "MUJOCO_GL"}}
"""Neither the source tree on the path nor a rendering backend chosen for the wheel."""


def _run(*args: str | Path, cwd: Path) -> str:
    done = subprocess.run(
        [str(a) for a in args], capture_output=True, text=True, cwd=cwd, env=ENV, timeout=300
    )
    assert done.returncode == 0, done.stdout + done.stderr
    return done.stdout


def _share_dependencies(site_packages: Path) -> None:
    """Make this environment's installed packages, but not the project, visible in the venv."""
    shared = sorted({sysconfig.get_paths()[k] for k in ("purelib", "platlib")})
    (site_packages / "00-test-dependencies.pth").write_text("\n".join(shared) + "\n")
    for folder in map(Path, shared):
        for pth in folder.glob("*.pth"):
            if not pth.name.startswith("__editable__"):
                (site_packages / pth.name).write_text(pth.read_text())


@pytest.mark.slow
def test_wheel_in_a_fresh_venv_renders_the_scene_from_another_folder(tmp_path):
    wheels, venv, elsewhere = tmp_path / "wheels", tmp_path / "venv", tmp_path / "elsewhere"
    elsewhere.mkdir()
    source = tmp_path / "source"
    shutil.copytree(
        ROOT,
        source,
        ignore=shutil.ignore_patterns(".*", "out", "build", "*.egg-info", "__pycache__"),
    )
    _run(
        sys.executable, "-m", "pip", "wheel", source, "--no-deps", "-q", "-w", wheels, cwd=tmp_path
    )
    (wheel,) = wheels.glob("itcm_testbed-*.whl")
    with zipfile.ZipFile(wheel) as archive:
        names = set(archive.namelist())
        (metadata,) = (n for n in names if n.endswith(".dist-info/METADATA"))
        assert "License-Expression: Apache-2.0" in archive.read(metadata).decode()
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names)
    assert {"sim/assets/gripper.xml", "itcm/scenarios/pick_and_place.toml"} <= names
    _run(sys.executable, "-m", "venv", "--without-pip", venv, cwd=tmp_path)
    python = venv / "bin" / "python"
    pip = (sys.executable, "-m", "pip", "--python", python)
    _run(*pip, "install", "--no-deps", "-q", wheel, cwd=tmp_path)
    purelib = "import sysconfig; print(sysconfig.get_path('purelib'))"
    site_packages = Path(_run(python, "-c", purelib, cwd=elsewhere).strip())
    _share_dependencies(site_packages)
    where = json.loads(
        _run(
            python,
            "-c",
            "import json, itcm, sim.scene, sim.gl\n"
            "from itcm.resources import SCENARIOS\n"
            "print(json.dumps({'itcm': itcm.__file__, 'assets': str(sim.scene.ASSETS),"
            " 'scenarios': sorted(p.name for p in SCENARIOS.glob('*.toml')),"
            " 'scenario_folder': str(SCENARIOS), 'gl': sim.gl.os.environ.get('MUJOCO_GL')}))",
            cwd=elsewhere,
        )
    )
    for key in ("itcm", "assets", "scenario_folder"):
        assert Path(where[key]).is_relative_to(site_packages), (key, where[key])
    assert where["scenarios"] == sorted(p.name for p in SCENARIOS.glob("*.toml"))
    assert where["gl"] in {"egl", "osmesa"}  # chosen by sim.gl: MUJOCO_GL was unset

    out = _run(venv / "bin" / "itcm", "scene", "--out", "scene", cwd=elsewhere)
    files = json.loads(out)
    assert sorted(files) == ["head_camera", "mjcf", "overview"]
    head = iio.imread(elsewhere / "scene" / "head_camera.png")
    assert head.shape == (480, 640, 3) and head.std() > 10  # a picture, not a blank frame
    assert iio.imread(elsewhere / "scene" / "overview.png").shape == (720, 960, 3)
    assert "room_pick_marker" in (elsewhere / "scene" / "scene.xml").read_text()
    assert sorted(p.name for p in elsewhere.iterdir()) == ["scene"]  # no MUJOCO_LOG.TXT
