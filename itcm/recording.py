"""Recordings of joint states: the configurations the telemanipulation chain reached.

`load_recording` reads `sensor_msgs/JointState` messages from

- ROS 1 bags (`.bag` files),
- ROS 2 bags (folders with a `metadata.yaml`, sqlite3 or mcap storage),
- `.npz` files with the arrays `names` (J,) str, `positions` (N, J) and, optionally,
  `stamps` (N,) int64 [ns]; without stamps the samples are taken to be 50 Hz apart
  (`NPZ_RATE_HZ`), starting at 0.

and returns one `Recording`: a (N, J) table of joint positions [rad or m] with a
column per joint name and a time stamp per row. A sample's time is its message's
`header.stamp`, or the bag's log time when the header stamp is zero (publishers that
leave the header empty). Files that cannot be read, lack the topic or the arm and
lift joints, hold non-finite values or no samples raise `InvalidRecording` naming the
file. A robot that names its joints otherwise (a TIAGo++: `arm_left_1_joint` …) is
read through a `JointNames` map, a scenario's `[robot.joints]` table.

Only the messages of the joint-state topic are read, in bulk: from sqlite3 storage the
rows of that topic alone, and the messages decoded with numpy rather than one by one
(see `sqlite_messages` and `_decode`); ROS 1, mcap and compressed bags are read
through rosbags (imported only then), restricted to that topic's connections, and
decoded by the same `_decode`. The files of a sharded recording are read side by side
(`_read_all`). The thesis' sweep (159,849 messages beside 6.4 million of the 1 kHz
master stream, 8 shards) reads in 0.8 s of CPU, on 2 threads (0.9 s wall at load 4.6
on 2 cores; rosbags' reader and deserialiser: 8.7 s).
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import sqlite3
import struct
import zipfile
from collections.abc import Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor
from operator import itemgetter
from pathlib import Path, PurePath
from typing import NamedTuple

import numpy as np
from ruamel.yaml import YAML, YAMLError

from itcm.arrays import readonly_copy
from itcm.atomic import atomic_path
from itcm.errors import InvalidRecording, InvalidSetting, UnknownName
from itcm.robot import ARM_JOINTS, LIFT_JOINT

NPZ_RATE_HZ = 50.0
JOINT_STATE_TYPE = "sensor_msgs/msg/JointState"

_NS_PER_S = 1_000_000_000
# What reading a damaged file raises (sqlite3 itself, or rosbags below its own errors).
_READ_ERRORS = (sqlite3.Error, struct.error, OSError, ValueError)


class _Unreadable(Exception):
    """rosbags could not read a bag; the message names rosbags' error."""


def _when(stamps: np.ndarray, i: int) -> str:
    """Time of sample `i`, relative to the first sample and absolute."""
    return f"t = {(int(stamps[i]) - int(stamps[0])) / _NS_PER_S:.3f} s (stamp {int(stamps[i])} ns)"


def _check_finite(
    positions: np.ndarray, names: Sequence[str], stamps: np.ndarray, where: str
) -> None:
    bad = ~np.isfinite(positions)
    if bad.any():
        row, col = np.argwhere(bad)[0]
        raise InvalidRecording(
            f"{where}: {names[col]} is {positions[row, col]} at {_when(stamps, row)}, "
            f"sample {row} ({int(bad.sum())} non-finite values in all)"
        )


@dataclasses.dataclass(frozen=True)
class JointNames:
    """The name a recording gives each joint of the model (a scenario's `[robot.joints]`).

    A robot whose driver names its joints otherwise still builds: a TIAGo++ records
    its left arm as `arm_left_1_joint` … `arm_left_7_joint`, so its scenario maps
    `arm_1_joint = "arm_left_1_joint"` and so on. The defaults are the TIAGo's names.
    """

    arm_1_joint: str = "arm_1_joint"
    arm_2_joint: str = "arm_2_joint"
    arm_3_joint: str = "arm_3_joint"
    arm_4_joint: str = "arm_4_joint"
    arm_5_joint: str = "arm_5_joint"
    arm_6_joint: str = "arm_6_joint"
    arm_7_joint: str = "arm_7_joint"
    torso_lift_joint: str = "torso_lift_joint"

    def __post_init__(self) -> None:
        recorded = list(self.recorded().values())
        if not all(recorded):
            raise InvalidSetting(f"joint names must not be empty: {self}")
        twice = sorted({n for n in recorded if recorded.count(n) > 1})
        if twice:
            raise InvalidSetting(f"joint names {twice} are given for more than one joint")

    def recorded(self) -> dict[str, str]:
        """Model joint name → the recording's name, for the arm and the lift."""
        return {name: getattr(self, name) for name in (*ARM_JOINTS, LIFT_JOINT)}

    def rename(self, names: Sequence[str]) -> tuple[str | None, ...]:
        """A recording's joint names in the model's names; None for a column that
        carries a model name the map gives to another column (it is not used)."""
        to_model = {rec: model for model, rec in self.recorded().items() if rec != model}
        taken = set(to_model.values())
        return tuple(to_model.get(n, None if n in taken else n) for n in names)


@dataclasses.dataclass(frozen=True, eq=False)
class Recording:
    """Joint positions over time, from one or several files read one after another.

    Attributes:
        names: (J,) joint names, the columns of `positions`.
        positions: (N, J) float64 joint positions [rad for revolute, m for prismatic
            joints], read-only, all finite, N > 0.
        stamps: (N,) int64 sample times [ns since the epoch], read-only; in file
            order, so they may jump back where one file ends and the next begins.
        sources: the files read, in order.
        counts: the number of samples of each source, in order (empty: not known).
    """

    names: tuple[str, ...]
    positions: np.ndarray
    stamps: np.ndarray
    sources: tuple[str, ...] = ()
    counts: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        names = tuple(self.names)
        sources = tuple(str(s) for s in self.sources)
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "sources", sources)
        object.__setattr__(self, "counts", tuple(int(c) for c in self.counts))
        where = self._where()
        if not names or not all(isinstance(n, str) and n for n in names):
            raise InvalidRecording(f"{where}: joint names must be non-empty strings: {names!r}")
        if len(set(names)) != len(names):
            raise InvalidRecording(f"{where}: joint names are not unique: {names!r}")
        positions = np.asarray(self.positions, dtype=np.float64)
        stamps = np.asarray(self.stamps)
        if positions.ndim != 2 or positions.shape[1] != len(names):
            raise InvalidRecording(
                f"{where}: positions must be (N, {len(names)}), got {positions.shape}"
            )
        if stamps.shape != positions.shape[:1] or stamps.dtype.kind not in "iu":
            raise InvalidRecording(
                f"{where}: stamps must be ({positions.shape[0]},) integers [ns], "
                f"got {stamps.shape} {stamps.dtype}"
            )
        if positions.shape[0] == 0:
            raise InvalidRecording(f"{where}: the recording is empty (no samples)")
        if self.counts and (len(self.counts) != len(sources) or sum(self.counts) != len(stamps)):
            raise InvalidRecording(
                f"{where}: counts {self.counts} do not give the {len(stamps)} samples "
                f"to the {len(sources)} sources"
            )
        stamps = readonly_copy(stamps, np.int64)
        _check_finite(positions, names, stamps, where)
        object.__setattr__(self, "positions", readonly_copy(positions))
        object.__setattr__(self, "stamps", stamps)

    def _where(self) -> str:
        return ", ".join(self.sources) or "recording"

    def parts(self) -> list[tuple[str, slice]]:
        """(source, rows) of each file read, in order; one part for the whole recording
        when the counts are not known."""
        if not self.counts:
            return [(self._where(), slice(0, len(self)))]
        ends = np.cumsum(self.counts).tolist()
        return [
            (src, slice(end - n, end))
            for src, n, end in zip(self.sources, self.counts, ends, strict=True)
        ]

    def __len__(self) -> int:
        return int(self.positions.shape[0])

    @property
    def duration_s(self) -> float:
        """Time from the earliest to the latest sample [s] (gaps between files included)."""
        return (int(self.stamps.max()) - int(self.stamps.min())) / _NS_PER_S

    def joint(self, name: str) -> np.ndarray:
        """(N,) positions of one joint [rad or m], read-only; `UnknownName` lists the joints."""
        if name not in self.names:
            raise UnknownName(f"{self._where()}: no joint {name!r}; joints: {list(self.names)}")
        return self.positions[:, self.names.index(name)]

    def _required(self, joints: Sequence[str], what: str) -> np.ndarray:
        missing = [j for j in joints if j not in self.names]
        if missing:
            raise InvalidRecording(
                f"{self._where()}: the recording lacks the {what} {missing}; "
                f"it has {list(self.names)}"
            )
        return np.array([self.names.index(j) for j in joints])

    def arm(self) -> np.ndarray:
        """(N, 7) arm joint positions [rad] in the order `ARM_JOINTS` (a new array)."""
        return self.positions[:, self._required(ARM_JOINTS, "arm joints")]

    def lift(self) -> np.ndarray:
        """(N,) `torso_lift_joint` positions [m], read-only."""
        return self.positions[:, self._required((LIFT_JOINT,), "lift joint")[0]]


@dataclasses.dataclass(frozen=True)
class _Messages:
    """One file's joint states before the columns are chosen.

    Message k has the names `layouts[keys[k]]` and its positions at
    `flat[offsets[k]:offsets[k] + len(layouts[keys[k]])]`.
    """

    source: str
    stamps: np.ndarray
    layouts: list[tuple[str | None, ...]]
    keys: np.ndarray
    flat: np.ndarray
    offsets: np.ndarray

    @property
    def joints(self) -> tuple[str, ...]:
        """The joints of the file: those of its first message."""
        return tuple(n for n in self.layouts[int(self.keys[0])] if n is not None)

    def columns(self, joints: Sequence[str]) -> np.ndarray:
        """(n, len(joints)) positions of `joints`, gathered by name from every message."""
        out = np.empty((self.keys.shape[0], len(joints)))
        for key, layout in enumerate(self.layouts):
            rows = np.flatnonzero(self.keys == key)
            index = {name: i for i, name in enumerate(layout) if name is not None}
            missing = [j for j in joints if j not in index]
            if missing:
                raise InvalidRecording(
                    f"{self.source}: the message at {_when(self.stamps, rows[0])} "
                    f"lacks the joints {missing}; it has {[n for n in layout if n]}"
                )
            cols = np.array([index[j] for j in joints], dtype=np.int64)
            out[rows] = self.flat[self.offsets[rows, None] + cols]
        return out


def cdr_order(raw: bytes) -> str | None:
    """The numpy byte order ("<" or ">") of a ROS 2 CDR message, from its 4-byte
    encapsulation header (byte 1: 1 little-, 0 big-endian); None if it has none."""
    if raw[:1] == b"\x00" and raw[1:2] in (b"\x00", b"\x01"):
        return "<" if raw[1] == 1 else ">"
    return None


def header_stamps(data: np.ndarray, order: str, sec: str = "i4") -> np.ndarray:
    """Header stamps (N,) [ns] of N serialised messages, the rows of `data` (N, length)
    uint8: the stamp's sec (`sec`: "i4" in ROS 2, "u4" in ROS 1) and nanosec (uint32) at
    bytes 4 and 8 (after CDR's encapsulation header, or ROS 1's seq), in byte `order`."""
    head = data[:, 4:12].copy()
    seconds = head[:, :4].view(order + sec)[:, 0].astype(np.int64)
    return seconds * _NS_PER_S + head[:, 4:].view(order + "u4")[:, 0].astype(np.int64)


class _Layout(NamedTuple):
    """Where a serialised JointState keeps its fields (byte offsets into the message)."""

    names: tuple[str, ...]
    fixed: tuple[slice, ...]  # the bytes every message of this layout shares
    positions: int  # offset of the first position
    count: int  # number of positions
    order: str  # numpy byte order of the message: "<" or ">"


def _layout(raw: bytes, ros1: bool) -> _Layout:
    """Parse one `sensor_msgs/JointState` as serialised in a bag, up to its positions.

    ROS 2 (CDR): a 4-byte encapsulation header (byte 1: 1 little-, 0 big-endian), then
    the fields aligned to their size from the end of that header, strings with a
    trailing NUL counted in their length. ROS 1: little-endian, no alignment, no NUL,
    a `seq` before the stamp. In both the stamp's sec and nanosec lie at bytes 4 and 8.
    """
    order, start = "<" if ros1 else cdr_order(raw), 4
    if order is None:
        raise InvalidRecording(f"not a CDR message (encapsulation {bytes(raw[:4])!r})")
    u32 = struct.Struct(order + "I")

    def aligned(pos: int, size: int) -> int:
        return pos if ros1 else pos + (-(pos - start)) % size

    def count(pos: int) -> tuple[int, int]:
        pos = aligned(pos, 4)
        return u32.unpack_from(raw, pos)[0], pos + 4

    n, pos = count(12)
    pos += n  # frame_id
    n_names, pos = count(pos)
    names = []
    for _ in range(n_names):
        n, pos = count(pos)
        text = raw[pos : pos + (n if ros1 else n - 1)]
        names.append(bytes(text).decode())
        pos += n
    n_positions, pos = count(pos)
    first = aligned(pos, 8)
    if first + 8 * n_positions > len(raw):
        raise InvalidRecording(f"a message of {len(raw)} bytes ends inside its positions")
    shared = (slice(12, pos),) if ros1 else (slice(0, 4), slice(12, pos))  # not seq, stamp
    return _Layout(tuple(names), shared, first, n_positions, order)


def _decode(
    raws: list[bytes], ros1: bool
) -> tuple[list[tuple[str, ...]], np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Stamps, layouts and positions of serialised JointStates, decoded in bulk.

    rosbags deserialises one message at a time in Python (about 40 µs each, most of the
    time of a build of a long recording); here the messages of one byte length are one
    (n, length) byte array, the first message's layout is parsed, and every message
    whose layout bytes (frame id, names, counts) equal it is sliced with numpy. The
    others go round again with their own first message as the layout.

    Returns:
        layouts, keys (N,) index of each message's layout, header stamps (N,) [ns],
        flat positions and offsets (N,) of each message's first position in them.
    """
    n = len(raws)
    lengths = np.fromiter(map(len, raws), dtype=np.int64, count=n)
    keys = np.empty(n, dtype=np.int64)
    stamps = np.empty(n, dtype=np.int64)
    offsets = np.empty(n, dtype=np.int64)
    layout_ids: dict[tuple[str, ...], int] = {}
    blocks: list[np.ndarray] = []
    used = 0
    for length in np.unique(lengths):
        rows = np.flatnonzero(lengths == length)
        chosen = raws if rows.size == n else [raws[i] for i in rows]  # usually one length
        data = np.frombuffer(b"".join(chosen), np.uint8).reshape(-1, length)
        while rows.size:  # data: the messages of `rows` not decoded yet
            try:
                layout = _layout(bytes(data[0]), ros1)
            except (struct.error, UnicodeDecodeError, InvalidRecording) as err:
                raise InvalidRecording(f"message {int(rows[0])} is damaged: {err}") from err
            same = np.ones(len(rows), dtype=bool)
            for part in layout.fixed:
                same &= (data[:, part] == data[0, part]).all(axis=1)
            group = data if same.all() else data[same]
            key = layout_ids.setdefault(layout.names, len(layout_ids))
            if len(layout.names) != layout.count:
                raise InvalidRecording(
                    f"message {int(rows[0])} has {len(layout.names)} joint names "
                    f"but {layout.count} positions"
                )
            group_stamps = header_stamps(group, layout.order, "u4" if ros1 else "i4")
            end = layout.positions + 8 * layout.count
            block = group[:, layout.positions : end].copy().view(layout.order + "f8")
            out, rows, data = rows[same], rows[~same], data[~same]
            keys[out] = key
            stamps[out] = group_stamps
            offsets[out] = used + np.arange(len(out)) * layout.count
            used += block.size
            blocks.append(block.ravel())
    flat = np.concatenate(blocks).astype(np.float64) if blocks else np.zeros(0)
    return list(layout_ids), keys, stamps, flat, offsets


def sqlite_files(path: Path) -> list[Path] | None:
    """The database files of a ROS 2 bag folder in uncompressed sqlite3 storage, else None."""
    try:
        info = YAML(typ="safe").load((path / "metadata.yaml").read_text())
        info = info["rosbag2_bagfile_information"]
        if info["storage_identifier"] != "sqlite3" or info.get("compression_mode") not in (
            None,
            "",
            "NONE",
            "none",
        ):
            return None
        return [path / PurePath(name).name for name in info["relative_file_paths"]]
    except (OSError, YAMLError, KeyError, TypeError, UnicodeDecodeError) as err:
        raise InvalidRecording(
            f"not a readable ROS 2 bag: metadata.yaml is not rosbag2 YAML: "
            f"{type(err).__name__} {err}"
        ) from err


def sqlite_messages(
    files: list[Path], topic: str, msgtype: str = JOINT_STATE_TYPE
) -> tuple[list[bytes], np.ndarray, list[str]]:
    """Raw messages of `topic` (of type `msgtype`, else `InvalidRecording`) and their
    log times [ns] from sqlite3 bag files.

    Hand-written rather than rosbags' reader because that reader counts the messages
    of every topic when it opens a database, a scan of the whole file and the 1 kHz
    master stream in it (1.6 s of 2.3 s for a 7-minute shard); here the rows of
    `topic` are selected directly, in time order (ties in insertion order).

    Returns:
        The messages, their log times (N,), and the bag's topics as "name (type)"
        when `topic` is missing (the messages are then empty).
    """
    raws: list[bytes] = []
    times: list[int] = []
    topics: set[str] = set()
    types: set[str] = set()
    missing = [str(db) for db in files if not db.is_file()]
    if missing:
        raise InvalidRecording(f"not a readable ROS 2 bag: database files {missing} are missing")
    for db in files:
        uri = f"{db.resolve().as_uri()}?mode=ro&immutable=1"  # never creates or locks it
        with contextlib.closing(sqlite3.connect(uri, uri=True)) as con:
            con.execute("PRAGMA mmap_size = 1073741824")  # read the pages mapped [bytes]
            rows = con.execute("SELECT id, name, type FROM topics").fetchall()
            topics |= {f"{name} ({kind})" for _, name, kind in rows}
            ids = [i for i, name, _ in rows if name == topic]
            types |= {kind for _, name, kind in rows if name == topic}
            if not ids:
                continue
            marks = ",".join("?" * len(ids))
            query = f"SELECT timestamp, data FROM messages WHERE topic_id IN ({marks}) ORDER BY id"
            messages = con.execute(query, ids).fetchall()  # (log time [ns], CDR bytes) each
            times += map(itemgetter(0), messages)
            raws += map(itemgetter(1), messages)
    wrong = sorted(types - {msgtype})
    if wrong:
        raise InvalidRecording(f"{topic} holds {wrong}, not {msgtype}")
    log_times = np.array(times, dtype=np.int64)
    order = np.argsort(log_times, kind="stable")
    return [raws[i] for i in order], log_times[order], sorted(topics) if not types else []


def _rosbags_messages(
    path: Path, topic: str, ros1: bool
) -> tuple[list[bytes], np.ndarray, list[str]]:
    """`sqlite_messages` for other bags (ROS 1, mcap, compressed), read with rosbags.

    rosbags is imported here, not with the module: a build from sqlite3 bags does
    without it (its type stores take a good part of a second to import).
    """
    from rosbags.highlevel import AnyReader, AnyReaderError
    from rosbags.rosbag1 import ReaderError as Ros1ReaderError
    from rosbags.rosbag2 import ReaderError as Ros2ReaderError
    from rosbags.typesys import Stores, TypesysError, get_typestore

    try:  # rosbags 0.11 reads sqlite3 storage through apsw, older releases through sqlite3
        from apsw import Error as apsw_error
    except ImportError:  # pragma: no cover
        apsw_error = sqlite3.Error
    # the highlevel reader wraps most errors of a damaged file in AnyReaderError, not all
    errors = (AnyReaderError, Ros1ReaderError, Ros2ReaderError, TypesysError, apsw_error)
    typestore = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    log_times, raws = [], []
    try:
        with AnyReader([path], default_typestore=typestore) as reader:
            conns = [c for c in reader.connections if c.topic == topic]
            if not conns:
                have = [f"{n} ({i.msgtype})" for n, i in sorted(reader.topics.items())]
                return [], np.zeros(0, np.int64), have
            wrong = sorted({c.msgtype for c in conns} - {JOINT_STATE_TYPE})
            if wrong:
                raise InvalidRecording(f"{topic} holds {wrong}, not {JOINT_STATE_TYPE}")
            for _, log_ns, raw in reader.messages(connections=conns):
                log_times.append(log_ns)
                raws.append(raw)
    except errors as err:
        raise _Unreadable(f"{type(err).__name__}: {err}") from err
    return raws, np.array(log_times, dtype=np.int64), []


def _read_bag(path: Path, topic: str, ros1: bool) -> _Messages:
    """All `topic` messages of a ROS 1 bag file or a ROS 2 bag folder, decoded in bulk.

    Only the messages of `topic` are read from the storage (no other topic, such as
    the 1 kHz master stream, is deserialised).
    """
    kind = "ROS 1" if ros1 else "ROS 2"
    try:
        files = None if ros1 else sqlite_files(path)
        if files is None:
            raws, log_times, have = _rosbags_messages(path, topic, ros1)
        else:
            raws, log_times, have = sqlite_messages(files, topic)
        if have:
            raise InvalidRecording(
                f"{path}: no topic {topic!r}; the bag has {have} (choose one with --topic)"
            )
    except InvalidRecording as err:
        if str(err).startswith(str(path)):
            raise
        raise InvalidRecording(f"{path}: {err}") from err
    except (_Unreadable, *_READ_ERRORS) as err:
        detail = str(err) if isinstance(err, _Unreadable) else f"{type(err).__name__}: {err}"
        damaged_index = ros1 and "index" in detail
        hint = " (an interrupted ROS 1 recording needs `rosbag reindex`)" if damaged_index else ""
        raise InvalidRecording(f"{path}: not a readable {kind} bag: {detail}{hint}") from err
    if not raws:
        raise InvalidRecording(f"{path}: the recording is empty (no messages on {topic})")
    try:
        layouts, keys, header, flat, offsets = _decode(raws, ros1)
    except InvalidRecording as err:
        raise InvalidRecording(f"{path}: {topic}: {err}") from err
    stamps = np.where(header != 0, header, log_times)
    return _Messages(
        source=str(path), stamps=stamps, layouts=layouts, keys=keys, flat=flat, offsets=offsets
    )


def _read_npz(path: Path) -> _Messages:
    """The arrays of an `.npz` recording, checked, as one message layout."""
    try:
        with np.load(path, allow_pickle=False) as data:
            missing = [k for k in ("names", "positions") if k not in data.files]
            if missing:
                raise InvalidRecording(f"{path}: lacks the arrays {missing}; it has {data.files}")
            names = data["names"]
            positions = data["positions"]
            stamps = data["stamps"] if "stamps" in data.files else None
    except InvalidRecording:
        raise
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as err:
        raise InvalidRecording(f"{path}: not a readable .npz file: {err}") from err
    if names.ndim != 1 or names.dtype.kind != "U":
        raise InvalidRecording(f"{path}: names must be a (J,) str array, got {names.dtype}")
    j = names.shape[0]
    if positions.ndim != 2 or positions.shape[1] != j or positions.dtype.kind not in "fiu":
        raise InvalidRecording(
            f"{path}: positions must be a (N, {j}) float array, got {positions.shape} "
            f"{positions.dtype}"
        )
    n = positions.shape[0]
    if n == 0:
        raise InvalidRecording(f"{path}: the recording is empty (no samples)")
    if stamps is None:
        stamps = np.arange(n, dtype=np.int64) * round(_NS_PER_S / NPZ_RATE_HZ)
    elif stamps.shape != (n,) or stamps.dtype.kind not in "iu":
        raise InvalidRecording(
            f"{path}: stamps must be ({n},) integers [ns], got {stamps.shape} {stamps.dtype}"
        )
    return _Messages(
        source=str(path),
        stamps=stamps.astype(np.int64),
        layouts=[tuple(str(s) for s in names)],
        keys=np.zeros(n, dtype=np.int64),
        flat=positions.astype(np.float64).ravel(),
        offsets=np.arange(n, dtype=np.int64) * j,
    )


def expand_paths(paths: Sequence[str | Path]) -> list[Path]:
    """Paths with each folder of bags (a sharded recording) replaced by its bags, sorted.

    A folder is a ROS 2 bag if it holds metadata.yaml; otherwise its sub-folders that
    are bags, and its `.bag` and `.npz` files, stand for it.
    """
    out: list[Path] = []
    for p in map(Path, paths):
        if p.is_dir() and not (p / "metadata.yaml").is_file():
            inner = sorted(
                c
                for c in p.iterdir()
                if not c.name.startswith(".")
                and ((c / "metadata.yaml").is_file() or c.suffix in (".bag", ".npz"))
            )
            if not inner:
                raise InvalidRecording(
                    f"{p}: a folder without metadata.yaml is not a ROS 2 bag, and it holds no bags"
                )
            out.extend(inner)
        else:
            out.append(p)
    return out


def _read(path: Path, topic: str) -> _Messages:
    if not path.exists():
        raise InvalidRecording(f"{path}: recording not found")
    if path.is_dir():
        return _read_bag(path, topic, ros1=False)
    if path.suffix == ".bag":
        return _read_bag(path, topic, ros1=True)
    if path.suffix == ".npz":
        return _read_npz(path)
    raise InvalidRecording(
        f"{path}: not a recording; expected a ROS 1 .bag file, a ROS 2 bag folder "
        "(with metadata.yaml) or an .npz file"
    )


def _read_all(paths: list[Path], topic: str) -> Iterator[_Messages]:
    """`_read` of each path, in order; the files are read by one thread per core.

    sqlite releases the GIL while it scans a database for the rows of `topic`
    (most of the time of a read), so shards are read side by side. The first
    file that cannot be read, in the order given, raises; the reads not started
    by then are cancelled.
    """
    if len(paths) == 1:
        yield _read(paths[0], topic)
        return
    pool = ThreadPoolExecutor(max_workers=min(len(paths), os.cpu_count() or 1))
    try:
        yield from pool.map(lambda p: _read(p, topic), paths)
    finally:
        pool.shutdown(cancel_futures=True)


def _missing(part: _Messages, joints: JointNames) -> str | None:
    """What a file lacks of the arm and the lift, in one sentence (None: nothing)."""
    recorded = joints.recorded()
    missing = [m for m in recorded if m not in part.joints]
    if not missing:
        return None
    named = [m if recorded[m] == m else f"{m} (recorded as {recorded[m]!r})" for m in missing]
    kinds = " and ".join(
        k for k, js in (("arm", ARM_JOINTS), ("lift", (LIFT_JOINT,))) if set(js) & set(missing)
    )
    hint = (
        "; a robot that names them otherwise needs a [robot.joints] table in the "
        'scenario (e.g. arm_1_joint = "arm_left_1_joint") and --scenario'
        if named == missing
        else ""
    )
    have = [n for n in part.layouts[int(part.keys[0])] if n is not None]
    return f"{part.source}: the recording lacks the {kinds} joints {named}; it has {have}{hint}"


def load_recording(
    paths: Sequence[str | Path],
    topic: str = "/joint_states",
    joints: JointNames | None = None,
) -> Recording:
    """Read one or several recordings into one, concatenated in the order given.

    Args:
        paths: ROS 1 `.bag` files, ROS 2 bag folders and `.npz` files (see the module
            docstring), or folders of them (shards, see `expand_paths`); a single path
            is accepted too.
        topic: the `sensor_msgs/JointState` topic of the bags (`.npz` files have none).
        joints: the recording's names of the arm and lift joints (default: the TIAGo's);
            the columns are returned under the model's names.

    Returns:
        The samples of every file, one row per message. Columns: the joints of every
        file (a file's joints are those of its first message), in the first file's
        order; messages that list the joints in another order are re-indexed by name.

    Raises:
        InvalidRecording: a path is missing or unreadable, a bag lacks `topic`, a file
            lacks arm or lift joints (all of them named in one error) or has no
            samples, a message lacks a joint that the
            other files have, or a position is not finite.
    """
    if isinstance(paths, str | Path):
        paths = [paths]
    if not paths:
        raise InvalidRecording("no recording given")
    joints = JointNames() if joints is None else joints
    parts = []
    for part in _read_all(expand_paths(paths), topic):
        part = dataclasses.replace(part, layouts=[joints.rename(lay) for lay in part.layouts])
        problem = _missing(part, joints)
        if problem:
            raise InvalidRecording(problem)
        parts.append(part)
    names = tuple(j for j in parts[0].joints if all(j in p.joints for p in parts[1:]))
    blocks = []
    for part in parts:
        block = part.columns(names)
        _check_finite(block, names, part.stamps, part.source)
        blocks.append(block)
    return Recording(
        names=names,
        positions=np.concatenate(blocks),
        stamps=np.concatenate([p.stamps for p in parts]),
        sources=tuple(p.source for p in parts),
        counts=tuple(len(p.stamps) for p in parts),
    )


def save_npz(recording: Recording, path: str | Path) -> None:
    """Write `recording` as an `.npz` file (names, positions, stamps), atomically.

    Raises:
        InvalidSetting: `path` does not end in `.npz` (`load_recording` would not
            recognise it).
    """
    path = Path(path)
    if path.suffix != ".npz":
        raise InvalidSetting(f"{path}: an npz recording must end in .npz")
    with atomic_path(path) as tmp, tmp.open("wb") as f:
        np.savez(
            f,
            names=np.array(recording.names, dtype=str),
            positions=recording.positions,
            stamps=recording.stamps,
        )
