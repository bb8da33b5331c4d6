"""Atomic output: the target is either the old or the new content, never half; and
nothing that sits at a target is removed unless it was claimed under the output rule."""

from __future__ import annotations

import os

import pytest

from itcm import atomic
from itcm.atomic import atomic_path, replace_path
from itcm.outputs import JSON, RECORDING, OutputExists, claimed


def _files(folder):
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


def test_a_new_target_is_written_and_no_temporary_stays(tmp_path):
    target = tmp_path / "out.json"
    with atomic_path(target, ".json") as tmp:
        assert tmp.name.endswith(".json") and tmp.parent == tmp_path
        tmp.write_text("[1]")
        assert not target.exists()
    assert target.read_text() == "[1]"
    assert _files(tmp_path) == ["out.json"]


def test_an_existing_target_is_refused_unless_claimed(tmp_path):
    target = tmp_path / "out.json"
    target.write_text("[0]")
    with pytest.raises(OutputExists, match=r"out\.json: exists; not replaced"):  # noqa: SIM117
        with atomic_path(target, ".json") as tmp:  # refused on entering: nothing is written
            tmp.write_text("[1]")
    assert target.read_text() == "[0]"
    with claimed([(target, JSON)], overwrite=True), atomic_path(target, ".json") as tmp:
        tmp.write_text("[1]")
    assert target.read_text() == "[1]"
    assert _files(tmp_path) == ["out.json"]
    with pytest.raises(OutputExists):  # the claim ended with its block
        replace_path(tmp_path / "missing", target)


def test_failure_keeps_the_old_target(tmp_path):
    target = tmp_path / "out.json"
    target.write_text("[0]")
    with (
        claimed([(target, JSON)], overwrite=True),
        pytest.raises(RuntimeError),
        atomic_path(target) as tmp,
    ):
        tmp.write_text("half")
        raise RuntimeError("crash while writing")
    assert target.read_text() == "[0]"
    assert _files(tmp_path) == ["out.json"]


@pytest.mark.parametrize("exchange", [True, False])
def test_a_claimed_folder_is_replaced_whole(tmp_path, monkeypatch, exchange):
    if not exchange:  # the fallback of systems without renameat2: two renames
        monkeypatch.setattr(atomic, "_renameat2", lambda a, b, flags: False)
    target = tmp_path / "bag"
    target.mkdir()
    (target / "metadata.yaml").write_text("old")
    (target / "stale.db3").write_text("x")
    with claimed([(target, RECORDING)], overwrite=True), atomic_path(target) as tmp:
        tmp.mkdir()
        (tmp / "metadata.yaml").write_text("new")
    assert _files(target) == ["metadata.yaml"]
    assert (target / "metadata.yaml").read_text() == "new"
    assert _files(tmp_path) == ["bag", "bag/metadata.yaml"]


def test_the_fallback_puts_the_old_folder_back_when_the_second_rename_fails(tmp_path, monkeypatch):
    monkeypatch.setattr(atomic, "_renameat2", lambda a, b, flags: False)
    target = tmp_path / "bag"
    target.mkdir()
    (target / "metadata.yaml").write_text("old")
    new = tmp_path / "new"
    new.mkdir()
    real_rename = os.rename

    def failing(a, b):
        if str(a) == str(new):
            raise OSError("disk full")
        real_rename(a, b)

    monkeypatch.setattr(atomic.os, "rename", failing)
    with claimed([(target, RECORDING)], overwrite=True), pytest.raises(OSError, match="disk"):
        replace_path(new, target)
    assert (target / "metadata.yaml").read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bag", "new"]


def test_a_target_created_meanwhile_is_not_overwritten(tmp_path):
    new, target = tmp_path / "new.json", tmp_path / "out.json"
    new.write_text("[1]")
    target.write_text("[0]")  # appeared after replace_path looked
    with pytest.raises(FileExistsError):
        atomic._renameat2(new, target, atomic._RENAME_NOREPLACE)
    assert target.read_text() == "[0]" and new.read_text() == "[1]"
