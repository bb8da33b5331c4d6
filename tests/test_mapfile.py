"""Map files: round trips, refusals of other versions, robots and damaged files, text format."""

from __future__ import annotations

import io
import json
import math

import numpy as np
import pytest

from itcm.builder import build_map
from itcm.cli import main
from itcm.errors import MapFormatError
from itcm.grid import Grid
from itcm.map import ItcmMap
from itcm.mapfile import export_text, import_text, load_map, save_map
from itcm.robot import TCP_FRAME
from tests.paths import SCENARIOS


@pytest.fixture(scope="module")
def itcm_map(kin):
    rng = np.random.default_rng(3)
    q = rng.uniform(kin.arm_lower, kin.arm_upper, (4000, 7))
    lift = 0.41 - kin.fk(TCP_FRAME, q, 0.0)[:, 2, 3] + rng.uniform(-0.02, 0.02, 4000)
    ok = (lift >= 0.0) & (lift <= 0.35)
    return build_map(q[ok], lift[ok], kin, sources=("run1.bag", "run2/"))


def _subset(m: ItcmMap, keep: np.ndarray) -> ItcmMap:
    return ItcmMap(
        grid=m.grid,
        cells=m.cells[keep],
        score=m.score[keep],
        manip=m.manip[keep],
        visib=m.visib[keep],
        T_tcp_base=m.T_tcp_base[keep],
        meta=m.meta,
    )


def _rewrite(path, out, **changes):
    """Copy the map file at `path` to `out` with header fields replaced."""
    with np.load(path) as npz:
        arrays = {k: npz[k] for k in npz.files}
    header = json.loads(str(arrays.pop("meta")[()]))
    header.update(changes)
    np.savez_compressed(out, meta=np.array(json.dumps(header)), **arrays)


def test_round_trip_keeps_arrays_and_metadata(itcm_map, tmp_path):
    path = tmp_path / "map.npz"
    save_map(itcm_map, path)
    assert [p.name for p in tmp_path.iterdir()] == ["map.npz"]  # no temporary left
    loaded = load_map(path, robot_hash=itcm_map.meta.robot_hash)
    assert loaded.grid == itcm_map.grid
    assert loaded.meta == itcm_map.meta
    assert loaded.meta.sources == ("run1.bag", "run2/")
    assert loaded.meta.centre_error == itcm_map.meta.centre_error
    for name in ("cells", "score", "manip", "visib", "T_tcp_base"):
        a, b = getattr(loaded, name), getattr(itcm_map, name)
        assert a.dtype == b.dtype
        np.testing.assert_array_equal(a, b)
    assert not loaded.score.flags.writeable


def test_a_name_without_npz_suffix_is_kept(itcm_map, tmp_path):
    path = tmp_path / "marco.itcm"
    save_map(itcm_map, path)
    assert [p.name for p in tmp_path.iterdir()] == ["marco.itcm"]
    assert len(load_map(path)) == len(itcm_map)


def test_load_refuses_another_format_version_or_name(itcm_map, tmp_path):
    path = tmp_path / "map.npz"
    save_map(itcm_map, path)
    newer = tmp_path / "newer.npz"
    _rewrite(path, newer, format_version=2)
    with pytest.raises(MapFormatError, match=r"newer\.npz: format version 2, .* reads version 1"):
        load_map(newer)
    other = tmp_path / "other.npz"
    _rewrite(path, other, format="icm-table")
    with pytest.raises(
        MapFormatError, match=r"other\.npz: format 'icm-table', expected 'itcm-map'"
    ):
        load_map(other)


def test_load_refuses_another_robot(itcm_map, tmp_path):
    path = tmp_path / "map.npz"
    save_map(itcm_map, path)
    with pytest.raises(
        MapFormatError, match=r"map\.npz: map of robot '[0-9a-f]{64}', expected robot 'abc'"
    ):
        load_map(path, robot_hash="abc")


def test_load_refuses_damaged_files(itcm_map, tmp_path):
    path = tmp_path / "map.npz"
    save_map(itcm_map, path)
    data = path.read_bytes()
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(data[: len(data) // 2])
    with pytest.raises(MapFormatError, match=r"truncated\.npz: damaged"):
        load_map(truncated)
    flipped = bytearray(data)
    for i in range(200, len(data) // 2, 97):  # inside the compressed members
        flipped[i] ^= 0xFF
    damaged = tmp_path / "damaged.npz"
    damaged.write_bytes(bytes(flipped))
    with pytest.raises(MapFormatError, match=r"damaged\.npz"):
        load_map(damaged)
    not_a_map = tmp_path / "arrays.npz"
    np.savez(not_a_map, x=np.zeros(3))
    with pytest.raises(MapFormatError, match="not an ITCM map file"):
        load_map(not_a_map)
    with pytest.raises(MapFormatError, match="not found"):
        load_map(tmp_path / "missing.npz")
    short = tmp_path / "short.npz"
    with np.load(path) as npz:
        arrays = {k: npz[k] for k in npz.files}
    arrays["score"] = arrays["score"][:-1]
    np.savez(short, **arrays)
    with pytest.raises(MapFormatError, match=r"short\.npz: map score must have shape"):
        load_map(short)


def test_text_round_trip_keeps_every_cell_and_score(itcm_map, tmp_path):
    # Cells at pitch ±90° are left out: there several cells share one centre pose
    # (roll and yaw turn about the same axis), which a pose cannot tell apart.
    regular = _subset(itcm_map, np.abs(itcm_map.cells[:, 4]) * itcm_map.grid.rot_step < math.pi / 2)
    assert len(regular) > 0.9 * len(itcm_map)
    path = tmp_path / "map.txt"
    export_text(regular, path)
    lines = path.read_text().splitlines()
    assert len(lines) == len(regular)
    assert all(len(line.split()) == 13 for line in lines)
    back = import_text(path, regular.grid, regular.meta)
    np.testing.assert_array_equal(back.cells, regular.cells)
    np.testing.assert_array_equal(back.score, regular.score)
    np.testing.assert_array_equal(back.T_tcp_base, regular.centres())
    np.testing.assert_array_equal(back.manip, back.score)
    assert back.meta == regular.meta


def test_text_rows_are_score_then_the_centre_pose(tmp_path):
    grid = Grid(z_origin=-0.41)
    cells = np.array([[2, -3, 0, 0, 0, 4]])
    m = ItcmMap(
        grid, cells, np.array([0.25]), np.array([0.5]), np.array([0.0]), grid.centres(cells)
    )
    path = tmp_path / "one.txt"
    export_text(m, path)
    row = np.loadtxt(path)
    c, s = math.cos(math.pi / 2), math.sin(math.pi / 2)
    expected = [0.25, 0.1, -0.15, -0.41, c, -s, 0, s, c, 0, 0, 0, 1]
    np.testing.assert_allclose(row, expected, atol=1e-15)


def test_text_import_names_the_bad_line(itcm_map, tmp_path):
    path = tmp_path / "map.txt"
    export_text(_subset(itcm_map, np.arange(5)), path)
    lines = path.read_text().splitlines()
    for bad in (" ".join(lines[2].split()[:12]), lines[2].replace(lines[2].split()[0], "nan", 1)):
        broken = tmp_path / "broken.txt"
        broken.write_text("\n".join([*lines[:2], "", bad, *lines[3:]]) + "\n")
        with pytest.raises(MapFormatError, match=r"broken\.txt:4: expected 13 finite numbers"):
            import_text(broken, itcm_map.grid)
    not_rotation = tmp_path / "scaled.txt"
    row = np.array(lines[0].split(), float)
    row[4:] *= 2.0
    buf = io.StringIO()
    np.savetxt(buf, row[None], fmt="%.17g")
    not_rotation.write_text(buf.getvalue())
    with pytest.raises(MapFormatError, match=r"scaled\.txt:1: .* not a rotation"):
        import_text(not_rotation, itcm_map.grid)
    high = tmp_path / "high.txt"
    high.write_text("\n".join([*lines[:3], "7.0 " + lines[3].split(maxsplit=1)[1]]) + "\n")
    with pytest.raises(MapFormatError, match=r"high\.txt:4: score 7\.0 is outside \[0, 1\]"):
        import_text(high, itcm_map.grid)


@pytest.mark.filterwarnings("ignore:Gimbal lock")
def test_text_import_refuses_two_rows_in_one_cell(tmp_path):
    grid = Grid(z_origin=-0.41)
    # Two distinct cells at pitch +90° with the same centre pose.
    cells = np.array([[0, 0, 0, 0, 4, 0], [0, 0, 0, 1, 4, 1]])
    centres = grid.centres(cells)
    np.testing.assert_allclose(centres[0], centres[1], atol=1e-12)
    m = ItcmMap(grid, cells, np.array([0.2, 0.4]), np.zeros(2), np.zeros(2), centres)
    path = tmp_path / "pole.txt"
    export_text(m, path)
    with pytest.raises(MapFormatError, match=r"lines 1 and 2 fall in the same cell"):
        import_text(path, grid)


def _edit(path, out, arrays=None, meta=None, grid=None):
    """Copy the map file at `path` to `out`, with some arrays and metadata replaced."""
    with np.load(path) as npz:
        data = {k: npz[k].copy() for k in npz.files}
    header = json.loads(str(data.pop("meta")[()]))
    header["meta"].update(meta or {})
    header["grid"].update(grid or {})
    data.update(arrays or {})
    np.savez_compressed(out, meta=np.array(json.dumps(header)), **data)
    return out


def _damaged_copies(itcm_map):
    """(name, arrays, meta, grid, message) of each edit that must be refused."""
    T = itcm_map.T_tcp_base.copy()
    T[7, 0, 3] = np.inf
    moved = itcm_map.T_tcp_base.copy()
    moved[3, :3, 3] += 0.2  # four steps away from its cell
    tilted = itcm_map.T_tcp_base.copy()
    tilted[5, :3, :3] *= 1.01
    score = itcm_map.score.copy()
    score[2] = 7.0
    visib = itcm_map.visib.copy()
    visib[9] = 1.0 - visib[9] if visib[9] != 0.5 else 0.0
    n = itcm_map.meta.n_samples
    return [
        ("inf pose", {"T_tcp_base": T}, None, None, r"T_tcp_base of cell 7 is not a finite rigid"),
        ("scaled rotation", {"T_tcp_base": tilted}, None, None, "cell 5 is not a finite rigid"),
        ("moved pose", {"T_tcp_base": moved}, None, None, r"pose of cell 3 .* another cell"),
        ("score 7", {"score": score}, None, None, r"score of cell 2 is 7\.0, outside \[0, 1\]"),
        ("score not the mean", {"visib": visib}, None, None, "not the mean of manip and visib"),
        ("reference height", None, {"reference_height": 0.5}, None, r"reference height 0\.5 m"),
        ("z_origin", None, None, {"z_origin": -0.5}, r"grid's layer 0 at z_origin -0\.5"),
        ("nan lift", None, {"lift": math.nan}, None, r"metadata\.lift: must be a number"),
        ("inf centre", None, {"centre_angle": math.inf}, None, r"centre_angle: must be finite"),
        ("negative lift", None, {"lift": -0.1}, None, "metadata lift -0.1 is negative"),
        ("kept > read", None, {"n_kept": n + 1}, None, r"do not add up \(cells ≤ kept ≤ read\)"),
        ("step", None, None, {"step": 0.1}, r"grid step 0\.1, but the map was built with 0\.05"),
        ("inf step", None, None, {"step": math.inf}, r"grid\.step: must be finite"),
        ("string lift", None, {"lift": "high"}, None, r"metadata\.lift: expected a number"),
    ]


EDITS = ["inf pose", "scaled rotation", "moved pose", "score 7", "score not the mean"]
EDITS += ["reference height", "z_origin", "nan lift", "inf centre", "negative lift"]
EDITS += ["kept > read", "step", "inf step", "string lift"]


@pytest.mark.parametrize("edit", EDITS)
def test_inconsistent_or_out_of_range_maps_are_refused(itcm_map, tmp_path, edit):
    path = tmp_path / "map.npz"
    save_map(itcm_map, path)
    assert len(load_map(path)) == len(itcm_map)
    cases = {case[0]: case[1:] for case in _damaged_copies(itcm_map)}
    assert sorted(cases) == sorted(EDITS)
    arrays, meta, grid, message = cases[edit]
    out = _edit(path, tmp_path / "edited.npz", arrays, meta, grid)
    with pytest.raises(MapFormatError, match=rf"edited\.npz: .*{message}"):
        load_map(out)


def test_plan_refuses_an_edited_map_with_exit_2(itcm_map, tmp_path, capsys):
    path = tmp_path / "map.npz"
    save_map(itcm_map, path)
    score = itcm_map.score.copy()
    score[0] = 7.0
    bad = _edit(path, tmp_path / "bad.npz", {"score": score})
    before = {p: p.read_bytes() for p in tmp_path.iterdir()}
    assert main(["plan", str(SCENARIOS / "pick_and_place.toml"), "--map", str(bad)]) == 2
    assert "bad.npz: score of cell 0 is 7.0, outside [0, 1]" in capsys.readouterr().err
    assert {p: p.read_bytes() for p in tmp_path.iterdir()} == before
