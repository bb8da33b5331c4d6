"""`itcm` runs with no simulator: it never imports MuJoCo or `sim`, and names the extra."""

from __future__ import annotations

import ast
import json
import subprocess
import sys

import numpy as np

from itcm.cli import main
from itcm.mapfile import load_map
from tests.paths import ROOT, SCENARIOS

NO_SIMULATOR = """
import sys
sys.modules["mujoco"] = None  # `import mujoco` raises ImportError
sys.modules["mink"] = None
from itcm.cli import build_parser, main
"""


def _python(script: str, tmp_path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", NO_SIMULATOR + script],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env={"PYTHONPATH": str(ROOT)},
        timeout=120,
    )


def test_no_itcm_module_imports_mujoco_or_sim():
    paths = sorted((ROOT / "itcm").rglob("*.py"))
    assert ROOT / "itcm" / "commands" / "build.py" in paths
    for path in paths:
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            for name in names:
                top = name.split(".")[0]
                assert top not in {"mujoco", "mink", "sim"}, f"{path} imports {name}"


def test_build_and_plan_run_with_mujoco_unimportable(tmp_path, sweep_bags):
    """Bags → map → plan where `import mujoco` fails give the map and plan of this process."""
    scenario = SCENARIOS / "pick_and_place.toml"
    nosim, ref = tmp_path / "nosim", tmp_path / "ref"
    nosim.mkdir()
    ref.mkdir()
    script = f"""
assert main(["build", {str(sweep_bags)!r}, "--out", "m.npz"]) == 0
assert main(["plan", {str(scenario)!r}, "--map", "m.npz", "--json", "plan.json"]) == 0
print(build_parser().epilog)
"""
    done = _python(script, nosim)
    assert done.returncode == 0, done.stderr
    # The simulator's subcommands were unavailable: mujoco really could not be imported.
    assert "unavailable: scene (mujoco missing), record (mujoco missing)" in done.stdout
    assert main(["build", str(sweep_bags), "--out", str(ref / "m.npz")]) == 0
    argv = ["plan", str(scenario), "--map", str(ref / "m.npz"), "--json", str(ref / "plan.json")]
    assert main(argv) == 0
    got, want = load_map(nosim / "m.npz"), load_map(ref / "m.npz")
    assert len(got) > 500  # the level-holding 4-minute sweep fills ≈ 850 cells
    for name in ("cells", "score", "manip", "visib", "T_tcp_base"):
        np.testing.assert_array_equal(getattr(got, name), getattr(want, name), err_msg=name)
    got_plan, want_plan = (json.loads((d / "plan.json").read_text()) for d in (nosim, ref))
    assert got_plan["ts_itcm"] == want_plan["ts_itcm"]
    assert got_plan["ts_itcm"]["cells"] > 0


def test_a_simulator_command_without_the_extra_names_it(tmp_path):
    done = _python("sys.exit(main(['record', '--minutes', '0.1', '--out', 'bags']))", tmp_path)
    assert done.returncode == 2, done.stderr
    assert done.stderr.strip() == (
        "itcm record: error: `itcm record` needs the [sim] extra (mujoco is not installed): "
        "pip install 'itcm-testbed[sim]'"
    )
    assert list(tmp_path.iterdir()) == []
