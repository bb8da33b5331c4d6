"""Benchmarks exit non-zero when a target is missed (`make bench` fails then)."""

from __future__ import annotations

import subprocess
import sys

import pytest

from tests.paths import ROOT

sys.path.insert(0, str(ROOT / "benchmarks"))
import targets


@pytest.fixture(autouse=True)
def no_misses():
    targets.missed.clear()
    yield
    targets.missed.clear()


def test_check_compares_against_the_target_in_its_direction(capsys):
    assert targets.check("merge", 4.8, 10.0, "ms", at_most=True)
    assert not targets.check("merge", 12.0, 10.0, "ms", at_most=True)
    assert targets.check("rtf", 35.0, 30.0, "x", at_most=False)
    assert not targets.check("rtf", 21.0, 30.0, "x", at_most=False)
    out = capsys.readouterr().out.splitlines()
    assert out[1] == "MISSED: merge 12 ms (target ≤ 10)"
    assert out[3] == "MISSED: rtf 21 x (target ≥ 30)"
    assert targets.missed == ["merge", "rtf"]


def test_finish_exits_1_after_a_miss_only(capsys):
    targets.check("rtf", 35.0, 30.0, "x", at_most=False)
    targets.finish()  # all met: returns
    targets.check("merge", 12.0, 10.0, "ms", at_most=True)
    with pytest.raises(SystemExit) as exit_:
        targets.finish()
    assert exit_.value.code == 1
    assert "targets missed: merge" in capsys.readouterr().err


@pytest.mark.parametrize(("target", "status"), [(0.0, 0), (1e12, 1)])
def test_a_benchmark_script_exits_by_its_target(target, status):
    """bench_scene.py with its target patched below and far above any machine's figure."""
    script = (
        "import sys\nsys.path.insert(0, 'benchmarks')\nimport bench_scene\n"
        f"bench_scene.TARGET_RTF = {target!r}\nbench_scene.main(seconds=0.2)\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, cwd=ROOT, timeout=120
    )
    assert done.returncode == status, done.stdout + done.stderr
    assert "real-time factor of the physics alone" in done.stdout
