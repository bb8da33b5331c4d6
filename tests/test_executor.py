"""The executor seam's local side and its choice of backend (Ray's side: test_cluster.py)."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from itcm.errors import InvalidSetting
from itcm.executor import execute, map_tasks, parse_cluster, resolve_cluster
from tests.processes import alive

_state: dict[str, int] = {}


def _init(offset: int) -> None:
    _state["offset"] = offset


def _late_first(job: tuple[str, int]) -> tuple[int, int]:
    """(x + the initializer's offset, this process); job 0 finishes only after job 1
    (it waits for job 1's marker file, then half a second more)."""
    folder, x = Path(job[0]), job[1]
    if x == 0:
        while not (folder / "1").exists():
            time.sleep(0.01)
        time.sleep(0.5)
    (folder / str(x)).touch()
    return x + _state["offset"], os.getpid()


def _fails_on_two(x: int) -> int:
    if x == 2:
        raise ValueError("job 2 is bad")
    return x


def test_map_tasks_yields_in_job_order_from_a_process_pool(tmp_path):
    jobs = [(str(tmp_path), 0), (str(tmp_path), 1)]
    results = list(map_tasks(_late_first, jobs, workers=2, initializer=_init, initargs=(10,)))
    assert [r for r, _ in results] == [10, 11]
    assert os.getpid() not in {pid for _, pid in results}


def test_execute_yields_as_the_jobs_finish(tmp_path):
    jobs = [(str(tmp_path), 0), (str(tmp_path), 1)]
    done = list(execute(_late_first, jobs, 2, initializer=_init, initargs=(100,)))
    assert [job[1] for job, _ in done] == [1, 0]
    assert [r for _, (r, _) in done] == [101, 100]


def test_one_worker_runs_here_after_the_initializer(tmp_path):
    jobs = [(str(tmp_path), 1), (str(tmp_path), 2)]
    results = list(map_tasks(_late_first, jobs, workers=1, initializer=_init, initargs=(5,)))
    assert results == [(6, os.getpid()), (7, os.getpid())]


def test_a_failing_job_raises_its_own_error():
    with pytest.raises(ValueError, match="job 2 is bad"):
        list(map_tasks(_fails_on_two, [1, 2, 3], workers=1))


def test_the_cluster_is_the_flag_else_ray_address_else_local(monkeypatch):
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    assert resolve_cluster(None) is None
    assert resolve_cluster("local") is None
    assert resolve_cluster("ray") == "ray"
    assert resolve_cluster("ray://head:10001") == "ray://head:10001"
    monkeypatch.setenv("RAY_ADDRESS", "head:6379")
    assert resolve_cluster(None) == "ray"
    assert resolve_cluster("local") is None
    for bad in ("spark", "ray://", "ray://head", ""):
        with pytest.raises(InvalidSetting, match="'local', 'ray' or 'ray://HOST:PORT'"):
            parse_cluster(bad)


def test_ray_missing_is_a_sentence(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` raises ImportError
    with pytest.raises(InvalidSetting, match=r"pip install 'itcm-testbed\[cluster\]'"):
        list(map_tasks(abs, [-1], workers=1, cluster="ray"))


def _sleeps(job: tuple[str, int]) -> int:
    """Marks its start with a file named by this process's pid, then sleeps 60 s
    (job 0 returns at once)."""
    folder, x = Path(job[0]), job[1]
    if x:
        (folder / f"{os.getpid()}.pid").touch()
        time.sleep(60.0)
    return x


def _workers_started(folder: Path, n: int) -> list[int]:
    end = time.monotonic() + 60.0
    while len(pids := sorted(int(p.stem) for p in folder.glob("*.pid"))) < n:
        assert time.monotonic() < end, "the workers did not start their jobs"
        time.sleep(0.05)
    return pids


def _gone(pids: list[int], within: float) -> bool:
    end = time.monotonic() + within
    while any(alive(p) for p in pids):
        if time.monotonic() > end:
            return False
        time.sleep(0.05)
    return True


def test_stopping_early_ends_the_running_jobs(tmp_path):
    """The caller stops reading after the first result: the two 60-s jobs end at once."""
    jobs = [(str(tmp_path), 0), (str(tmp_path), 1), (str(tmp_path), 2)]
    start = time.monotonic()
    results = execute(_sleeps, jobs, 3)
    assert next(results)[1] == 0
    pids = _workers_started(tmp_path, 2)
    results.close()
    assert _gone(pids, 5.0) and time.monotonic() - start < 40.0


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG")
def test_workers_die_with_a_parent_killed_outright(tmp_path):
    """SIGKILL to the process that runs the pool (an experiment killed by the OOM killer
    or `kill -9`): its workers do not go on with their jobs."""
    script = (
        "import sys; from itcm.executor import execute; from tests.test_executor import _sleeps;"
        f"list(execute(_sleeps, [({str(tmp_path)!r}, 1), ({str(tmp_path)!r}, 2)], 2))"
    )
    root = Path(__file__).resolve().parents[1]
    env = {**os.environ, "PYTHONPATH": f"{root}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    parent = subprocess.Popen([sys.executable, "-c", script], env=env, cwd=root)
    try:
        pids = _workers_started(tmp_path, 2)
        parent.kill()
        parent.wait(10)
        assert _gone(pids, 3.0)
    finally:
        parent.kill()
