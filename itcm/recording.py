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
leave the header empty). Files that cannot be read, lack the topic or the arm joints,
hold non-finite values or no samples raise `InvalidRecording` naming the file.
"""

from __future__ import annotations

import struct
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.rosbag1 import ReaderError as Ros1ReaderError
from rosbags.rosbag2 import ReaderError as Ros2ReaderError
from rosbags.serde import SerdeError
from rosbags.typesys import Stores, TypesysError, get_typestore

from itcm.arrays import readonly_copy
from itcm.atomic import atomic_path
from itcm.errors import InvalidRecording, InvalidSetting, UnknownName
from itcm.robot import ARM_JOINTS, LIFT_JOINT

try:  # rosbags 0.11 reads sqlite3 storage through apsw, older releases through sqlite3
    from apsw import Error as _SqliteError
except ImportError:  # pragma: no cover
    from sqlite3 import Error as _SqliteError

NPZ_RATE_HZ = 50.0
JOINT_STATE_TYPE = "sensor_msgs/msg/JointState"

_NS_PER_S = 1_000_000_000
# What rosbags (and the sqlite library under it) raise on a damaged file; the
# highlevel reader wraps most of them in AnyReaderError, not all.
_BAG_ERRORS = (
    AnyReaderError,
    Ros1ReaderError,
    Ros2ReaderError,
    SerdeError,
    TypesysError,
    _SqliteError,
    struct.error,
    OSError,
    ValueError,
)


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


@dataclass(frozen=True, eq=False)
class Recording:
    """Joint positions over time, from one or several files read one after another.

    Attributes:
        names: (J,) joint names, the columns of `positions`.
        positions: (N, J) float64 joint positions [rad for revolute, m for prismatic
            joints], read-only, all finite, N > 0.
        stamps: (N,) int64 sample times [ns since the epoch], read-only; in file
            order, so they may jump back where one file ends and the next begins.
        sources: the files read, in order.
    """

    names: tuple[str, ...]
    positions: np.ndarray
    stamps: np.ndarray
    sources: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        names = tuple(self.names)
        sources = tuple(str(s) for s in self.sources)
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "sources", sources)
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
        stamps = readonly_copy(stamps, np.int64)
        _check_finite(positions, names, stamps, where)
        object.__setattr__(self, "positions", readonly_copy(positions))
        object.__setattr__(self, "stamps", stamps)

    def _where(self) -> str:
        return ", ".join(self.sources) or "recording"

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


@dataclass(frozen=True)
class _Messages:
    """One file's joint states before the columns are chosen.

    Message k has the names `layouts[keys[k]]` and its positions at
    `flat[offsets[k]:offsets[k] + len(layouts[keys[k]])]`.
    """

    source: str
    stamps: np.ndarray
    layouts: list[tuple[str, ...]]
    keys: np.ndarray
    flat: np.ndarray
    offsets: np.ndarray

    @property
    def joints(self) -> tuple[str, ...]:
        """The joints of the file: those of its first message."""
        return self.layouts[int(self.keys[0])]

    def columns(self, joints: Sequence[str]) -> np.ndarray:
        """(n, len(joints)) positions of `joints`, gathered by name from every message."""
        out = np.empty((self.keys.shape[0], len(joints)))
        for key, layout in enumerate(self.layouts):
            rows = np.flatnonzero(self.keys == key)
            index = {name: i for i, name in enumerate(layout)}
            missing = [j for j in joints if j not in index]
            if missing:
                raise InvalidRecording(
                    f"{self.source}: the message at {_when(self.stamps, rows[0])} "
                    f"lacks the joints {missing}; it has {list(layout)}"
                )
            cols = np.array([index[j] for j in joints], dtype=np.int64)
            out[rows] = self.flat[self.offsets[rows, None] + cols]
        return out


def _read_bag(path: Path, topic: str, ros1: bool) -> _Messages:
    """All `topic` messages of a ROS 1 bag file or a ROS 2 bag folder, deserialised."""
    kind = "ROS 1" if ros1 else "ROS 2"
    typestore = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    layout_ids: dict[tuple[str, ...], int] = {}
    keys: list[int] = []
    positions: list[np.ndarray] = []
    secs: list[int] = []
    nanosecs: list[int] = []
    log_times: list[int] = []
    try:
        with AnyReader([path], default_typestore=typestore) as reader:
            conns = [c for c in reader.connections if c.topic == topic]
            if not conns:
                have = [f"{name} ({info.msgtype})" for name, info in sorted(reader.topics.items())]
                raise InvalidRecording(f"{path}: no topic {topic!r}; the bag has {have}")
            wrong = sorted({c.msgtype for c in conns} - {JOINT_STATE_TYPE})
            if wrong:
                raise InvalidRecording(f"{path}: {topic} holds {wrong}, not {JOINT_STATE_TYPE}")
            for conn, log_ns, raw in reader.messages(connections=conns):
                msg = reader.deserialize(raw, conn.msgtype)
                names = tuple(msg.name)
                key = layout_ids.get(names)
                if key is None:
                    key = layout_ids[names] = len(layout_ids)
                keys.append(key)
                positions.append(msg.position)
                secs.append(msg.header.stamp.sec)
                nanosecs.append(msg.header.stamp.nanosec)
                log_times.append(log_ns)
    except InvalidRecording:
        raise
    except _BAG_ERRORS as err:
        damaged_index = ros1 and "index" in str(err)
        hint = " (an interrupted ROS 1 recording needs `rosbag reindex`)" if damaged_index else ""
        raise InvalidRecording(
            f"{path}: not a readable {kind} bag: {type(err).__name__}: {err}{hint}"
        ) from err
    if not keys:
        raise InvalidRecording(f"{path}: the recording is empty (no messages on {topic})")
    header = np.array(secs, dtype=np.int64) * _NS_PER_S + np.array(nanosecs, dtype=np.int64)
    stamps = np.where(header != 0, header, np.array(log_times, dtype=np.int64))
    key_array = np.array(keys, dtype=np.int64)
    lengths = np.fromiter(map(len, positions), dtype=np.int64, count=len(positions))
    layouts = list(layout_ids)
    expected = np.array([len(layout) for layout in layouts], dtype=np.int64)[key_array]
    bad = np.flatnonzero(lengths != expected)
    if bad.size:
        i = int(bad[0])
        raise InvalidRecording(
            f"{path}: the message at {_when(stamps, i)} has {expected[i]} joint names "
            f"but {lengths[i]} positions"
        )
    return _Messages(
        source=str(path),
        stamps=stamps,
        layouts=layouts,
        keys=key_array,
        flat=np.concatenate(positions).astype(np.float64, copy=False),
        offsets=np.cumsum(lengths) - lengths,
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


def load_recording(paths: Sequence[str | Path], topic: str = "/joint_states") -> Recording:
    """Read one or several recordings into one, concatenated in the order given.

    Args:
        paths: ROS 1 `.bag` files, ROS 2 bag folders and `.npz` files (see the module
            docstring), or folders of them (shards, see `expand_paths`); a single path
            is accepted too.
        topic: the `sensor_msgs/JointState` topic of the bags (`.npz` files have none).

    Returns:
        The samples of every file, one row per message. Columns: the joints of every
        file (a file's joints are those of its first message), in the first file's
        order; messages that list the joints in another order are re-indexed by name.

    Raises:
        InvalidRecording: a path is missing or unreadable, a bag lacks `topic`, a file
            lacks an arm joint or has no samples, a message lacks a joint that the
            other files have, or a position is not finite.
    """
    if isinstance(paths, str | Path):
        paths = [paths]
    if not paths:
        raise InvalidRecording("no recording given")
    parts = []
    for p in expand_paths(paths):
        part = _read(p, topic)
        missing = [j for j in ARM_JOINTS if j not in part.joints]
        if missing:
            raise InvalidRecording(
                f"{part.source}: the recording lacks the arm joints {missing}; "
                f"it has {list(part.joints)}"
            )
        parts.append(part)
    joints = tuple(j for j in parts[0].joints if all(j in p.joints for p in parts[1:]))
    blocks = []
    for part in parts:
        block = part.columns(joints)
        _check_finite(block, joints, part.stamps, part.source)
        blocks.append(block)
    return Recording(
        names=joints,
        positions=np.concatenate(blocks),
        stamps=np.concatenate([p.stamps for p in parts]),
        sources=tuple(p.source for p in parts),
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
