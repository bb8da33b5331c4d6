"""`itcm` runs with no simulator: it never imports MuJoCo or `sim`."""

from __future__ import annotations

import ast
import subprocess
import sys

from tests.paths import ROOT, SCENARIOS


def test_no_itcm_module_imports_mujoco_or_sim():
    for path in sorted((ROOT / "itcm").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            for name in names:
                top = name.split(".")[0]
                assert top not in {"mujoco", "mink", "sim"}, f"{path.name} imports {name}"


def test_build_and_plan_run_with_mujoco_unimportable(tmp_path, sweep_bags):
    """Bags → map → plan in a Python where `import mujoco` and `import sim` fail."""
    script = f"""
import sys
sys.modules["mujoco"] = None
sys.modules["sim"] = None
import itcm
from itcm.cli import main
assert main(["build", {str(sweep_bags)!r}, "--out", {str(tmp_path / "m.npz")!r}]) == 0
scenario = {str(SCENARIOS / "pick_and_place.toml")!r}
print("plan exit", main(["plan", scenario, "--map", {str(tmp_path / "m.npz")!r}]))
print("no simulator needed", "mujoco" in sys.modules and sys.modules["mujoco"] is None)
"""
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, cwd=ROOT, timeout=120
    )
    assert done.returncode == 0, done.stderr
    assert "no simulator needed True" in done.stdout
    assert "plan exit 0" in done.stdout, done.stdout + done.stderr
    assert (tmp_path / "m.npz").is_file()
