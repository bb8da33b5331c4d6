"""The output rule through the commands (issue 7, cases 1, 4 and 8): what exists is an
error unless --overwrite is given and it is an earlier output of the same kind; what
was refused is byte-identical afterwards."""

from __future__ import annotations

import os
import shutil
import stat

import pytest

from itcm.cli import main
from itcm.mapfile import load_map
from itcm.outputs import MAP, PNG, RECORDING, OutputExists, check_output, output_folder
from itcm.recording import load_recording
from sim.recorder import RecordSettings, record
from sim.scene import SceneSettings
from tests.paths import SCENARIOS


def _snapshot(folder):
    """Every file (its bytes) and folder under `folder`."""
    return {
        str(p.relative_to(folder)): None if p.is_dir() else p.read_bytes()
        for p in sorted(folder.rglob("*"))
    }


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    """A 6-second recording (300 joint states), single bag."""
    out = tmp_path_factory.mktemp("rec") / "bag"
    record(SceneSettings(), RecordSettings(minutes=0.1, master_log=False), out, False)
    return out


@pytest.fixture
def mydocs(tmp_path):
    """A folder of someone's files."""
    docs = tmp_path / "mydocs"
    (docs / "sub").mkdir(parents=True)
    (docs / "thesis.tex").write_text("\\chapter{Results}\n")
    (docs / "sub" / "data.csv").write_text("1,2\n")
    return docs


def _refused(capsys, args, *words):
    """Run `itcm ARGS`: exit 2 and an error naming the path with `words`."""
    assert main(list(map(str, args))) == 2
    err = capsys.readouterr().err
    for w in words:
        assert str(w) in err, (w, err)
    return err


def test_build_never_replaces_a_folder_or_its_input(tmp_path, capsys, bag, mydocs):
    before, bag_before = _snapshot(tmp_path), _snapshot(bag)
    _refused(capsys, ["build", bag, "--out", mydocs], mydocs, "ending in .npz")
    folder = tmp_path / "maps.npz"
    folder.mkdir()
    (folder / "keep.txt").write_text("mine")
    before = _snapshot(tmp_path)
    _refused(capsys, ["build", bag, "--out", folder], folder, "exists", "--overwrite")
    _refused(capsys, ["build", bag, "--out", folder, "--overwrite"], "not an earlier map file")
    _refused(capsys, ["build", bag, "--out", bag / "map.npz"], "is in an input", bag)
    _refused(capsys, ["build", bag, "--out", tmp_path / "m.npz", "--png", bag], "ending in .png")
    assert _snapshot(tmp_path) == before and _snapshot(bag) == bag_before
    assert not (tmp_path / "m.npz").exists()


def test_build_replaces_an_earlier_map_only_with_overwrite(tmp_path, capsys, bag):
    out, png = tmp_path / "map.npz", tmp_path / "map.png"
    assert main(["build", str(bag), "--out", str(out), "--png", str(png)]) == 0
    before = _snapshot(tmp_path)
    _refused(capsys, ["build", bag, "--out", out], out, "exists", "--overwrite")
    assert _snapshot(tmp_path) == before
    os.utime(out, (0, 0))
    assert main(["build", str(bag), "--out", str(out), "--png", str(png), "--overwrite"]) == 0
    assert out.stat().st_mtime > 0 and len(load_map(out)) > 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["map.npz", "map.png"]


def test_export_checks_kind_and_extension(tmp_path, capsys, bag, mydocs):
    out = tmp_path / "map.npz"
    assert main(["build", str(bag), "--out", str(out)]) == 0
    before = _snapshot(tmp_path)
    _refused(capsys, ["export", out, "--png", tmp_path / "x.pdf"], "x.pdf", "ending in .png")
    _refused(capsys, ["export", out, "--png", mydocs, "--overwrite"], "ending in .png")
    _refused(capsys, ["export", out, "--text", out], "ending in .txt")
    fake = tmp_path / "fake.png"
    fake.write_text("not a picture")
    before = _snapshot(tmp_path)
    _refused(capsys, ["export", out, "--png", fake, "--overwrite"], "not an earlier PNG")
    assert _snapshot(tmp_path) == before
    assert not (tmp_path / "x.pdf").exists()


def test_record_never_replaces_other_files(tmp_path, capsys, mydocs):
    existing = tmp_path / "existing.txt"
    existing.write_text("notes")
    before = _snapshot(tmp_path)
    args = ["record", "--minutes", "0.05"]
    _refused(capsys, [*args, "--out", mydocs], mydocs, "exists", "--overwrite")
    _refused(capsys, [*args, "--out", mydocs, "--overwrite"], "neither a ROS 2 bag")
    _refused(capsys, [*args, "--out", existing, "--overwrite"], existing, "it is a file")
    _refused(capsys, [*args, "--out", existing], existing, "exists")
    assert _snapshot(tmp_path) == before


def test_special_files_and_symbolic_links_are_never_replaced(tmp_path, capsys, bag):
    kind = os.stat("/dev/null").st_mode
    _refused(
        capsys,
        ["record", "--minutes", "0.05", "--out", "/dev/null", "--overwrite"],
        "/dev/null",
        "special file",
    )
    assert os.stat("/dev/null").st_mode == kind and stat.S_ISCHR(kind)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (elsewhere / "target.npz").write_bytes(b"precious")
    link = tmp_path / "link.npz"
    link.symlink_to(elsewhere / "target.npz")
    _refused(capsys, ["build", bag, "--out", link, "--overwrite"], "symbolic link")
    assert link.is_symlink() and (elsewhere / "target.npz").read_bytes() == b"precious"


def test_a_stale_bag_and_a_sharded_recording_never_mix(tmp_path, capsys):
    out = tmp_path / "rec"
    one = ["record", "--minutes", "0.05", "--no-filter", "--out", str(out)]
    assert main(one) == 0
    before = _snapshot(tmp_path)
    _refused(capsys, [*one, "--shards", "2"], out, "exists")
    assert _snapshot(tmp_path) == before
    assert main([*one, "--shards", "2", "--workers", "2", "--seed", "3", "--overwrite"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["itcm-output.json", "shard_000", "shard_001"]
    rec = load_recording([out])
    assert len(rec) == 150 and all("shard_" in s for s in rec.sources)
    # A folder mixed by hand (a bag that also holds bags) is refused, naming both.
    mixed = tmp_path / "mixed"
    shutil.copytree(out / "shard_000", mixed)
    shutil.copytree(out / "shard_001", mixed / "shard_001")
    _refused(capsys, ["build", mixed, "--out", tmp_path / "m.npz"], mixed, "shard_001", "mixed")


def test_the_same_recording_given_twice_is_an_error(tmp_path, capsys, bag):
    out = tmp_path / "m.npz"
    _refused(capsys, ["build", bag, bag, "--out", out], bag, "given twice")
    _refused(capsys, ["build", bag, f"{bag}/", "--out", out], "given twice")
    _refused(capsys, ["build", bag, bag.parent, "--out", out], "given twice")
    assert not out.exists()


def test_plan_outputs_follow_the_rule(tmp_path, capsys, bag):
    out = tmp_path / "map.npz"
    assert main(["build", str(bag), "--out", str(out)]) == 0
    scenario = SCENARIOS / "pick_and_place.toml"
    args = ["plan", scenario, "--map", out, "--png", tmp_path / "p.png"]
    _refused(capsys, [*args, "--json", out], "ending in .json")
    _refused(capsys, [*args, "--json", scenario.with_suffix(".json"), "--png", out], ".png")
    _refused(capsys, ["plan", scenario, "--map", out, "--png", scenario], "ending in .png")


def test_scene_folder_is_replaced_only_if_scene_wrote_it(tmp_path, capsys, mydocs):
    before = _snapshot(mydocs)
    _refused(capsys, ["scene", "--out", mydocs, "--overwrite"], "did not write")
    assert _snapshot(mydocs) == before
    out = tmp_path / "scene"
    assert main(["scene", "--out", str(out)]) == 0
    _refused(capsys, ["scene", "--out", out], "exists")
    (out / "stale.png").write_bytes(b"x")
    assert main(["scene", "--out", str(out), "--overwrite"]) == 0
    names = ["head_camera.png", "itcm-output.json", "overview.png", "scene.xml"]
    assert sorted(p.name for p in out.iterdir()) == names


def test_kinds_recognise_their_earlier_outputs(tmp_path):
    png = tmp_path / "a.png"
    png.write_bytes(b"\x89PNG\r\n\x1a\n" + b"\0" * 16)
    assert check_output(png, PNG, overwrite=True) == png
    bag = tmp_path / "bag"
    bag.mkdir()
    with pytest.raises(OutputExists, match="neither a ROS 2 bag"):
        check_output(bag, RECORDING, overwrite=True)
    (bag / "metadata.yaml").write_text("x")
    assert check_output(bag, RECORDING, overwrite=True) == bag
    with pytest.raises(OutputExists, match="written by `itcm scene`"):
        (tmp_path / "s").mkdir()
        (tmp_path / "s" / "itcm-output.json").write_text('{"command": "scene"}')
        check_output(tmp_path / "s", output_folder("demo"), overwrite=True)
    broken = tmp_path / "broken.npz"
    broken.write_bytes(b"PK")
    with pytest.raises(OutputExists, match="does not load as a map"):
        check_output(broken, MAP, overwrite=True)
