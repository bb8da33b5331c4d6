"""`itcm record` under signals: SIGTERM, SIGINT and SIGKILL, single and sharded.

Each recording runs as a real `itcm record` process; its progress bar (tqdm, every
simulated second with TQDM_MININTERVAL=0) says how far the sweep has got. What is
run afterwards (build, a second record) runs in this process, to save start-ups.
"""

from __future__ import annotations

import os
import random
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

from itcm.cli import main
from itcm.errors import InvalidRecording
from itcm.partial import readable_bags
from itcm.recording import load_recording
from tests.paths import ROOT
from tests.processes import alive

_PROGRESS = re.compile(r"(\d+)/\d+ sim s")


class Recording:
    """An `itcm record` subprocess whose simulated seconds are read as they advance."""

    def __init__(self, *args: str) -> None:
        env = {**os.environ, "TQDM_MININTERVAL": "0", "PYTHONPATH": str(ROOT)}
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "itcm.cli", "record", *args],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            env=env,
        )
        self.stderr = b""
        self._lock = threading.Lock()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self.proc.stderr is not None
        while chunk := self.proc.stderr.read1(4096):
            with self._lock:
                self.stderr += chunk

    @property
    def seconds(self) -> int:
        """The last simulated second reported, rounded to the nearest (the bar prints
        `{n:.0f}`): the samples up to 0.5 s before it are written."""
        with self._lock:
            found = _PROGRESS.findall(self.stderr.decode(errors="replace"))
        return int(found[-1]) if found else 0

    def wait_for(self, seconds: float, timeout: float = 120.0) -> None:
        end = time.monotonic() + timeout
        while self.seconds < seconds:
            assert self.proc.poll() is None, self.text
            assert time.monotonic() < end, f"no {seconds} s simulated in {timeout} s"
            time.sleep(0.02)

    def finish(self, timeout: float = 60.0) -> int:
        rc = self.proc.wait(timeout)
        self._reader.join(5)
        return rc

    @property
    def text(self) -> str:
        with self._lock:
            return self.stderr.decode(errors="replace")


def _children(pid: int) -> list[int]:
    """Shard workers of `pid` (spawned multiprocessing children)."""
    found = []
    for tid in os.listdir(f"/proc/{pid}/task"):
        for child in Path(f"/proc/{pid}/task/{tid}/children").read_text().split():
            cmd = Path(f"/proc/{child}/cmdline").read_bytes()
            if b"multiprocessing.spawn" in cmd:
                found.append(int(child))
    return found


def _wait_for_shards(partial: Path, scratch: Path, timeout: float = 90.0) -> None:
    """Until both shards have committed samples in `partial` (a shard stopped before its
    bag is open keeps nothing, rightly)."""
    end = time.monotonic() + timeout
    for i in (0, 1):
        while True:
            assert time.monotonic() < end, f"shard {i} committed nothing in {timeout} s"
            try:
                bags = readable_bags(partial / f"shard_00{i}.partial", scratch / f"{time.time()}")
                if len(load_recording([copy for copy, _ in bags])):
                    break
            except (InvalidRecording, FileNotFoundError):
                pass
            time.sleep(0.1)


def test_sigterm_closes_the_bag_complete_up_to_the_signal(tmp_path, capsys):
    out = tmp_path / "cut"
    rec = Recording("--minutes", "1", "--out", str(out))
    rec.wait_for(3)
    assert main(["record", "--minutes", "0.05", "--out", str(out)]) == 2  # the same --out
    err = capsys.readouterr().err
    assert f"{out}.partial" in err and "another `itcm record`" in err
    reached = rec.seconds
    rec.proc.send_signal(signal.SIGTERM)
    assert rec.finish() == 128 + signal.SIGTERM
    kept = int(re.search(r"keeps (\d+) joint states", rec.text).group(1))
    assert "SIGTERM" in rec.text and f"recording at {out} is closed" in rec.text
    samples = load_recording([out])
    assert len(samples) == kept >= 50 * (reached - 0.5)  # every sample up to the signal
    np.testing.assert_array_equal(np.diff(samples.stamps), 20_000_000)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cut"]


def test_sigkill_leaves_all_but_the_last_seconds_readable(tmp_path, capsys):
    out = tmp_path / "killed"
    rec = Recording("--minutes", "1", "--out", str(out))
    rec.wait_for(10 + random.uniform(0.0, 4.0))
    rec.proc.send_signal(signal.SIGSTOP)  # frozen: what it reported is where it is
    time.sleep(0.3)
    reached = rec.seconds + 1.5  # rounded, and at most one more second was written
    rec.proc.send_signal(signal.SIGKILL)
    assert rec.finish() == -signal.SIGKILL
    partial = tmp_path / "killed.partial"
    assert not out.exists() and partial.is_dir()
    before = {p: p.read_bytes() for p in partial.rglob("*") if p.is_file()}
    capsys.readouterr()
    assert main(["build", str(out), "--out", str(tmp_path / "map.npz")]) == 2
    assert f"itcm build {partial}" in capsys.readouterr().err
    assert main(["build", str(partial), "--out", str(tmp_path / "map.npz")]) == 0
    built = capsys.readouterr()
    assert "warning" in built.err and "partial recording" in built.err
    n = int(re.search(r"samples read (\d+)", built.out).group(1))
    with capsys.disabled():
        print(f"killed after {reached} s simulated; {n / 50:.2f} s of samples readable")
    assert 50 * (reached - 5.5) <= n <= 50 * reached
    assert {p: p.read_bytes() for p in partial.rglob("*") if p.is_file()} == before
    assert main(["record", "--minutes", "0.05", "--out", str(out)]) == 2  # names the leftover
    err = capsys.readouterr().err
    assert str(partial) in err and "killed" in err and f"itcm build {partial}" in err


def test_workers_die_with_their_parent(tmp_path, capsys):
    out = tmp_path / "sharded"
    rec = Recording("--minutes", "1", "--shards", "2", "--workers", "2", "--out", str(out))
    _wait_for_shards(tmp_path / "sharded.partial", tmp_path / "scratch")
    rec.wait_for(2)
    workers = _children(rec.proc.pid)
    assert len(workers) == 2
    rec.proc.send_signal(signal.SIGKILL)
    killed = time.monotonic()
    while any(alive(w) for w in workers) and time.monotonic() - killed < 10:
        time.sleep(0.01)
    died = time.monotonic() - killed
    rec.finish()
    with capsys.disabled():
        print(f"shard workers gone {died:.2f} s after their parent was killed")
    assert died < 3.0  # 0.02–0.3 s measured; the margin is for a loaded CI machine
    shards = sorted((tmp_path / "sharded.partial").iterdir())
    assert [s.name for s in shards] == ["shard_000", "shard_001"]  # each closed its bag
    assert all((s / "metadata.yaml").is_file() for s in shards)
    assert main(["build", str(tmp_path / "sharded.partial"), "--out", str(tmp_path / "m.npz")]) == 0
    assert "2 bag(s)" in capsys.readouterr().err


def test_parent_sigint_stops_the_workers_within_seconds(tmp_path):
    """Ctrl-C (or SIGTERM, the same path in the parent) to the parent alone."""
    signum = signal.SIGINT
    out = tmp_path / "sharded"
    rec = Recording("--minutes", "1", "--shards", "2", "--workers", "2", "--out", str(out))
    _wait_for_shards(tmp_path / "sharded.partial", tmp_path / "scratch")
    rec.wait_for(2)
    workers = _children(rec.proc.pid)
    assert len(workers) == 2
    rec.proc.send_signal(signum)
    sent = time.monotonic()
    while any(alive(w) for w in workers) and time.monotonic() - sent < 10:
        time.sleep(0.01)
    stopped = time.monotonic() - sent
    assert rec.finish() == 128 + signum
    print(f"{signal.Signals(signum).name}: workers gone after {stopped:.2f} s")
    assert stopped < 3.0  # 0.1–0.3 s measured (before: only after the whole sweep)
    assert signal.Signals(signum).name in rec.text and "closed and keeps" in rec.text
    assert sorted(p.name for p in out.iterdir()) == ["itcm-output.json", "shard_000", "shard_001"]
    kept = int(re.search(r"keeps (\d+) joint states", rec.text).group(1))
    assert len(load_recording([out])) == kept >= 50 * 2
