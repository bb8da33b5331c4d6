"""Map files: our versioned `.npz` format and the thesis' text exchange format.

`save_map` / `load_map`: one `np.savez_compressed` archive holding the arrays
(`cells` int64 (M, 6), `score`, `manip`, `visib` float64 (M,), `T_tcp_base` float64
(M, 4, 4)) and `meta`, a JSON string:

    {"format": "itcm-map", "format_version": 1,
     "grid": {"step": .., "rot_step": .., "z_origin": ..},
     "n_cells": M, "meta": {MapMeta's fields: reference_height, lift, robot_hash,
     sources, n_samples, n_kept, kind, settings, centre_error, centre_angle}}

Python's JSON writes floats with `repr`, so every value reads back exactly.

`export_text` / `import_text`: one row per cell, `score x y z R11 R12 R13 R21 … R33`
of the cell-centre pose of the base in the TCP frame [m], numbers in `%.17g` so
they read back exactly.

Every file is written atomically (`itcm.atomic.atomic_path`).
"""

from __future__ import annotations

import dataclasses
import json
import math
import zipfile
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from itcm.atomic import atomic_path
from itcm.errors import InvalidSetting, MapFormatError
from itcm.grid import Grid
from itcm.map import ItcmMap, MapMeta
from itcm.settings import from_dict
from itcm.transforms import rigid

FORMAT_NAME = "itcm-map"
FORMAT_VERSION = 1
_ARRAYS = ("cells", "score", "manip", "visib", "T_tcp_base")
_TEXT_COLUMNS = 13
_SCORE_TOL = 1e-12  # score = (manip + visib) / 2 in float64
_ROTATION_TOL = 1e-6  # |RᵀR − I| of a stored pose


def _meta_to_json(meta: MapMeta) -> dict[str, Any]:
    d = dataclasses.asdict(meta)
    d["sources"] = list(meta.sources)
    d["centre_error"] = list(meta.centre_error)
    return d


def _meta_from_json(d: dict[str, Any], path: Path) -> MapMeta:
    names = {f.name for f in dataclasses.fields(MapMeta)}
    if not isinstance(d, dict):
        raise MapFormatError(f"{path}: metadata 'meta' is not a JSON object")
    unknown = sorted(set(d) - names)
    if unknown:
        raise MapFormatError(f"{path}: unknown metadata {unknown} for format version 1")
    if not isinstance(d.get("settings", {}), dict):
        raise MapFormatError(f"{path}: metadata settings is not a JSON object")
    try:
        return from_dict(MapMeta, d, f"{path}: metadata")
    except InvalidSetting as err:
        raise MapFormatError(str(err)) from err


def _check_consistent(path: Path, grid: Grid, meta: MapMeta, arrays: dict[str, np.ndarray]) -> None:
    """Refuse a map whose numbers disagree with each other (an edited or damaged file).

    Checked: scores in [0, 1] with `score` the mean of `manip` and `visib` (an ICM's
    `score` is its `manip`, its `visib` 0); every
    `T_tcp_base` a finite rigid pose lying in its own cell; the grid's layer 0 at the
    reference height (z_origin = −reference_height) and the stored build settings
    agreeing with the header; the sample counts (cells ≤ kept ≤ read, when counted);
    a lift and centre offsets that are ≥ 0.
    """
    cells = np.asarray(arrays["cells"])
    if cells.ndim != 2 or cells.shape[1] != 6 or cells.dtype.kind not in "iu":
        raise MapFormatError(f"{path}: cells must be (M, 6) integers, got {cells.shape}")
    m = cells.shape[0]
    scores = {name: np.asarray(arrays[name], float) for name in ("score", "manip", "visib")}
    for name, a in scores.items():
        if a.shape != (m,):
            raise MapFormatError(f"{path}: map {name} must have shape ({m},), got {a.shape}")
        outside = np.flatnonzero(~((a >= 0.0) & (a <= 1.0)))
        if outside.size:
            raise MapFormatError(
                f"{path}: {name} of cell {int(outside[0])} is {float(a[outside[0]])!r}, "
                f"outside [0, 1] ({outside.size} cells)"
            )
    # an ICM has no visibility term: its score is the manipulability (visib 0)
    icm = meta.kind == "icm"
    expected = scores["manip"] if icm else 0.5 * (scores["manip"] + scores["visib"])
    off = np.abs(scores["score"] - expected)
    if icm and scores["visib"].any():
        raise MapFormatError(f"{path}: an ICM has no visibility, but visib is not 0")
    if off.size and off.max() > _SCORE_TOL:
        what = "manip" if icm else "the mean of manip and visib"
        raise MapFormatError(f"{path}: score of cell {int(off.argmax())} is not {what}")
    T = np.asarray(arrays["T_tcp_base"], float)
    if T.shape != (m, 4, 4):
        raise MapFormatError(f"{path}: T_tcp_base must be ({m}, 4, 4), got {T.shape}")
    ok = rigid(T, _ROTATION_TOL)
    if not ok.all():
        k = int(np.flatnonzero(~ok)[0])
        raise MapFormatError(f"{path}: T_tcp_base of cell {k} is not a finite rigid pose: {T[k]!r}")
    if grid.z_origin != -meta.reference_height:
        raise MapFormatError(
            f"{path}: reference height {meta.reference_height} m does not match the grid's "
            f"layer 0 at z_origin {grid.z_origin} m (expected −reference_height)"
        )
    stored = meta.settings
    if "reference_height" in stored and stored["reference_height"] != meta.reference_height:
        raise MapFormatError(
            f"{path}: reference height {meta.reference_height} m, but the map was built with "
            f"{stored['reference_height']} m"
        )
    built = stored.get("grid", {})
    for key in ("step", "rot_step"):
        if key in built and built[key] != getattr(grid, key):
            raise MapFormatError(
                f"{path}: grid {key} {getattr(grid, key)}, but the map was built with {built[key]}"
            )
    moved = np.flatnonzero((grid.cells(T) != cells).any(axis=1)) if len(T) else []
    if len(moved):
        k = int(moved[0])
        raise MapFormatError(
            f"{path}: the pose of cell {k} {cells[k].tolist()} lies in another cell "
            f"({len(moved)} cells)"
        )
    if meta.n_samples and not len(cells) <= meta.n_kept <= meta.n_samples:
        raise MapFormatError(
            f"{path}: {len(cells)} cells from {meta.n_kept} kept of {meta.n_samples} samples "
            "do not add up (cells ≤ kept ≤ read)"
        )
    for name in ("lift", "centre_angle"):
        if getattr(meta, name) < 0:
            raise MapFormatError(f"{path}: metadata {name} {getattr(meta, name)} is negative")
    if min(meta.centre_error) < 0 or meta.n_kept < 0 or meta.n_samples < 0:
        raise MapFormatError(f"{path}: negative offsets or sample counts in the metadata")


def save_map(itcm_map: ItcmMap, path: str | Path) -> None:
    """Write `itcm_map` to `path` (any name; `.npz` by convention), atomically."""
    header = {
        "format": FORMAT_NAME,
        "format_version": FORMAT_VERSION,
        "grid": dataclasses.asdict(itcm_map.grid),
        "n_cells": len(itcm_map),
        "meta": _meta_to_json(itcm_map.meta),
    }
    arrays = {name: getattr(itcm_map, name) for name in _ARRAYS}
    with atomic_path(path) as tmp, tmp.open("wb") as f:
        # A file object, not a name: numpy would append ".npz" to the temporary's.
        np.savez_compressed(f, meta=np.array(json.dumps(header)), **arrays)


def _read_npz(path: Path) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    try:
        with np.load(path, allow_pickle=False) as npz:
            names = set(npz.files)
            missing = sorted({"meta", *_ARRAYS} - names)
            if missing:
                raise MapFormatError(f"{path}: not an ITCM map file (no {missing})")
            header = json.loads(str(npz["meta"][()]))
            arrays = {name: npz[name] for name in _ARRAYS}
    except FileNotFoundError as err:
        raise MapFormatError(f"map file not found: {path}") from err
    except (OSError, EOFError, ValueError, KeyError, zipfile.BadZipFile, zlib.error) as err:
        raise MapFormatError(f"{path}: damaged or not a map file ({err})") from err
    if not isinstance(header, dict):
        raise MapFormatError(f"{path}: metadata is not a JSON object")
    return header, arrays


def load_map(path: str | Path, robot_hash: str | None = None) -> ItcmMap:
    """Read a map written by `save_map`.

    Args:
        path: the map file.
        robot_hash: if given, the `TiagoKinematics.model_hash` the map must be of.

    Raises:
        MapFormatError: a missing, damaged or truncated file; another format name
            or version; a map of another robot than `robot_hash`; numbers that are not
            finite, out of range or disagree with each other (see `_check_consistent`).
    """
    path = Path(path)
    header, arrays = _read_npz(path)
    name, version = header.get("format"), header.get("format_version")
    if name != FORMAT_NAME:
        raise MapFormatError(f"{path}: format {name!r}, expected {FORMAT_NAME!r}")
    if version != FORMAT_VERSION:
        raise MapFormatError(
            f"{path}: format version {version!r}, this program reads version {FORMAT_VERSION}"
        )
    try:
        grid = from_dict(Grid, header["grid"], f"{path}: grid")
        meta = _meta_from_json(header["meta"], path)
        n_cells = int(header["n_cells"])
    except (KeyError, TypeError, ValueError) as err:
        raise MapFormatError(f"{path}: damaged metadata ({err})") from err
    if robot_hash is not None and meta.robot_hash != robot_hash:
        raise MapFormatError(
            f"{path}: map of robot {meta.robot_hash!r}, expected robot {robot_hash!r}"
        )
    if arrays["cells"].shape[0] != n_cells:
        raise MapFormatError(f"{path}: {arrays['cells'].shape[0]} cells, the header says {n_cells}")
    _check_consistent(path, grid, meta, arrays)
    try:
        return ItcmMap(grid=grid, meta=meta, **arrays)
    except InvalidSetting as err:
        raise MapFormatError(f"{path}: {err}") from err


def export_text(itcm_map: ItcmMap, path: str | Path) -> None:
    """Write the thesis' text map: per cell `score x y z R11 … R33`, atomically.

    The pose is the cell centre, the base in the TCP frame [m]; rows in key order.
    """
    centres = itcm_map.centres()
    rows = np.concatenate(
        [itcm_map.score[:, None], centres[:, :3, 3], centres[:, :3, :3].reshape(-1, 9)], axis=1
    )
    with atomic_path(path) as tmp:
        np.savetxt(tmp, rows, fmt="%.17g")


def _parse_rows(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Rows (K, 13) of a text map, and their line numbers (K,) (blank lines skipped)."""
    try:
        lines = path.read_text().splitlines()
    except FileNotFoundError as err:
        raise MapFormatError(f"text map not found: {path}") from err
    except (OSError, UnicodeDecodeError) as err:
        raise MapFormatError(f"{path}: unreadable text map ({err})") from err
    rows, numbers = [], []
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        fields = line.split()
        try:
            values = [float(v) for v in fields]
        except ValueError:
            values = []
        if len(values) != _TEXT_COLUMNS or not all(math.isfinite(v) for v in values):
            raise MapFormatError(
                f"{path}:{number}: expected {_TEXT_COLUMNS} finite numbers "
                f"(score x y z R11 … R33), got {line.strip()!r}"
            )
        rows.append(values)
        numbers.append(number)
    return np.array(rows, float).reshape(-1, _TEXT_COLUMNS), np.array(numbers, np.int64)


def import_text(path: str | Path, grid: Grid, meta: MapMeta | None = None) -> ItcmMap:
    """Read a text map onto `grid`: each row's pose is re-discretised to its cell.

    The text holds only the combined score, so `manip` and `visib` are both set
    to it (their mean stays the score), and `T_tcp_base` to the row's pose.

    Raises:
        MapFormatError: a row that is not 13 finite numbers (naming the line), a
            rotation that is not orthonormal, a score outside [0, 1], or two rows in
            the same cell.
    """
    path = Path(path)
    rows, lines = _parse_rows(path)
    T = np.tile(np.eye(4), (rows.shape[0], 1, 1))
    T[:, :3, 3] = rows[:, 1:4]
    T[:, :3, :3] = rows[:, 4:].reshape(-1, 3, 3)
    R = T[:, :3, :3]
    err = np.abs(np.einsum("nji,njk->nik", R, R) - np.eye(3)).max(axis=(1, 2), initial=0.0)
    not_rotation = (err > 1e-6) | (np.linalg.det(R) < 0)
    if not_rotation.any():
        line = lines[np.flatnonzero(not_rotation)[0]]
        raise MapFormatError(f"{path}:{line}: R11 … R33 is not a rotation matrix")
    outside = np.flatnonzero(~((rows[:, 0] >= 0.0) & (rows[:, 0] <= 1.0)))
    if outside.size:
        line, score = lines[outside[0]], float(rows[outside[0], 0])
        raise MapFormatError(f"{path}:{line}: score {score!r} is outside [0, 1]")
    cells = grid.cells(T)
    keys = Grid.keys(cells)
    order = np.argsort(keys, kind="stable")
    same = np.flatnonzero(np.diff(keys[order]) == 0)
    if same.size:
        i, j = sorted(order[same[0] : same[0] + 2])
        raise MapFormatError(
            f"{path}: lines {lines[i]} and {lines[j]} fall in the same cell {cells[i].tolist()}"
            " (at pitch ±90° several cells of the grid share one centre pose)"
        )
    score = rows[:, 0]
    return ItcmMap(
        grid=grid,
        cells=cells,
        score=score,
        manip=score,
        visib=score,
        T_tcp_base=T,
        meta=meta or MapMeta(),
    )
