"""Partial recordings: what a killed recording left is read as far as it was committed,
and the partial folder itself is only read."""

from __future__ import annotations

import threading

import numpy as np
import pytest

import itcm.partial as partial_module
from itcm.bags import BagWriter
from itcm.errors import InvalidRecording
from itcm.partial import is_partial, readable_bags
from itcm.recording import load_recording

NAMES = ["torso_lift_joint", *(f"arm_{i}_joint" for i in range(1, 8))]
DT_NS = 20_000_000  # 50 Hz


def _snapshot(folder):
    return {p: p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_a_sharded_partial_reads_closed_and_cut_shards(tmp_path):
    partial = tmp_path / "rec.partial"
    partial.mkdir()
    q = np.linspace(0.0, 0.3, 250)[:, None] * np.ones(len(NAMES))
    with BagWriter(partial / "shard_000", NAMES) as bag:  # closed: 100 samples
        for k in range(100):
            bag.write_joint_state((k + 1) * DT_NS, q[k])
    cut = BagWriter(partial / "shard_001", NAMES, chunk_s=1.0)  # still open, as if killed
    for k in range(100, 250):  # 3 s: two chunks of 50 committed, the third not
        cut.write_joint_state((k + 1) * DT_NS, q[k])
    before = _snapshot(partial)
    bags = readable_bags(partial, tmp_path / "scratch")
    assert [orig.relative_to(partial).as_posix() for _, orig in bags] == [
        "shard_000",
        "shard_001.partial/shard_001",
    ]
    assert bags[0][0] == bags[0][1]  # a closed shard is read where it is
    rec = load_recording([copy for copy, _ in bags])
    assert len(rec) == 100 + 100
    np.testing.assert_array_equal(rec.positions, q[:200])
    assert _snapshot(partial) == before
    cut.close()
    assert is_partial(partial / "shard_001") and not is_partial(tmp_path / "rec")


def test_a_partial_without_bags_is_an_error(tmp_path):
    (tmp_path / "x.partial").mkdir()
    with pytest.raises(InvalidRecording, match=r"x\.partial: a partial recording without"):
        readable_bags(tmp_path / "x.partial", tmp_path / "scratch")


@pytest.mark.parametrize("file_copies", [5, 0])
def test_a_bag_still_being_written_is_read_as_far_as_it_was_committed(
    tmp_path, monkeypatch, file_copies
):
    """A recording that commits every 0.04 s of samples while the partial is read (the
    journal appears and vanishes mid-copy): every read succeeds, with whole chunks, by
    file copies or (none allowed) by SQLite's online backup."""
    monkeypatch.setattr(partial_module, "_SNAPSHOT_TRIES", file_copies)

    partial = tmp_path / "rec.partial"
    partial.mkdir()
    begun, done = threading.Event(), threading.Event()

    def write() -> None:  # SQLite's connection stays in the thread that made it
        with BagWriter(partial / "shard_000", NAMES, chunk_s=0.04) as live:
            k = 0
            while not done.is_set():
                live.write_joint_state((k + 1) * DT_NS, np.full(len(NAMES), k * 1e-4))
                k += 1
                if k == 10:
                    begun.set()

    writer = threading.Thread(target=write)
    writer.start()
    try:
        assert begun.wait(30)
        counts = []
        for i in range(30):
            bags = readable_bags(partial, tmp_path / f"scratch{i}")
            rec = load_recording([copy for copy, _ in bags])
            np.testing.assert_allclose(rec.positions[:, 0], np.arange(len(rec)) * 1e-4)
            counts.append(len(rec))
    finally:
        done.set()
        writer.join()
    assert counts == sorted(counts) and counts[0] >= 2 and counts[-1] > counts[0]
