"""Writing recordings as ROS 2 bags: joint states of the slave, pose and buttons of the master.

Topics (ROS 2 Humble message types, CDR-serialised; the bag's log time of every
message equals its header stamp):

- `/joint_states` (`sensor_msgs/msg/JointState`): `header.frame_id` "", `name` the
  joint names given to the writer, `position` [rad or m], `velocity` [rad/s or m/s]
  and `effort` [N·m or N], the last two empty when not given (ROS's convention).
- `/master/pose` (`geometry_msgs/msg/PoseStamped`): pose of the master's pen in the
  frame `master_base` [m], orientation as a unit quaternion (x, y, z, w).
- `/master/buttons` (`sensor_msgs/msg/Joy`): no axes, `buttons` [coupled, gripper]
  as int32 0/1.

The master topics exist only once something was written to them. A bag for `path`
is written in the visible partial folder `path.partial/` (created exclusively, so two
writers never share a path) and moved onto `path` as the last step of `close()`, so a
reader never finds a half-written bag at `path`. Leaving the `with` block by an
interrupt (KeyboardInterrupt, `itcm.interrupts.Terminated` for SIGTERM) closes the
bag and moves it all the same: an interrupted recording keeps everything written
before it. Any other error leaves the closed bag in `path.partial/`. With
sqlite3 storage the database is committed every `chunk_s` seconds of sample time, so
a process killed outright (SIGKILL) leaves in `path.partial/` every sample up to the
last commit; `itcm.partial` reads it. (mcap storage is readable only once closed.)
An existing `path` is replaced only under the output rule (`itcm.outputs`).
The bags are rosbag2 format version 9, written with `rosbags`.
"""

from __future__ import annotations

import functools
import operator
import os
import shutil
import struct
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from types import TracebackType
from typing import Any, NamedTuple, Self

import numpy as np
from rosbags.interfaces import Connection
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore
from scipy.spatial.transform import Rotation

from itcm.atomic import replace_path
from itcm.errors import InvalidSetting, ItcmError
from itcm.interrupts import uninterrupted
from itcm.outputs import check_replace, create_partial
from itcm.transforms import rigid

JOINT_STATES_TOPIC = "/joint_states"
MASTER_POSE_TOPIC = "/master/pose"
MASTER_BUTTONS_TOPIC = "/master/buttons"
_OWN_TOPICS = (JOINT_STATES_TOPIC, MASTER_POSE_TOPIC, MASTER_BUTTONS_TOPIC)  # own methods
MASTER_FRAME = "master_base"
JOINT_STATE_TYPE = "sensor_msgs/msg/JointState"
POSE_TYPE = "geometry_msgs/msg/PoseStamped"
JOY_TYPE = "sensor_msgs/msg/Joy"
STORAGES: dict[str, StoragePlugin] = {"sqlite3": StoragePlugin.SQLITE3, "mcap": StoragePlugin.MCAP}
# Sample time between commits [s]: a killed recording loses at most this much (plus
# the samples of the period being written); issue 7 asks for no more than 5 s.
CHUNK_S = 2.0

_NS_PER_S = 1_000_000_000
_MAX_STAMP_NS = (2**31) * _NS_PER_S  # builtin_interfaces/Time.sec is an int32
_ROTATION_TOL = 1e-6
_TYPESTORE = get_typestore(Stores.ROS2_HUMBLE)
# Rows per INSERT of the held messages (`BagWriter._flush`): 384 parameters of the
# 999 every sqlite3 build allows; longer statements gain nothing more.
_ROWS = 128
_T = _TYPESTORE.types


@functools.cache
def _insert_statement(rows: int) -> str:
    """rosbags' `INSERT` of a message (`Sqlite3Writer.write`) for `rows` messages at once."""
    return "INSERT INTO messages (topic_id, timestamp, data) VALUES " + ", ".join(
        ["(?, ?, ?)"] * rows
    )


def _stamp(stamp_ns: Any) -> int:
    """`stamp_ns` as a Python int, checked to fit a ROS time [ns since the epoch]."""
    try:
        stamp = operator.index(stamp_ns)
    except TypeError as err:
        raise InvalidSetting(f"stamp_ns must be an integer [ns], got {stamp_ns!r}") from err
    if not 0 <= stamp < _MAX_STAMP_NS:
        raise InvalidSetting(f"stamp_ns must be in [0, 2³¹ s) [ns], got {stamp}")
    return stamp


def _stamps(stamps_ns: Sequence[int] | np.ndarray) -> list[int]:
    """`stamps_ns` (M,) as Python ints, each checked as `_stamp` does (an integer array
    at once, by its range)."""
    stamps = np.asarray(stamps_ns).reshape(-1)
    if stamps.dtype.kind not in "iu" or stamps.size == 0:
        return [_stamp(s) for s in stamps.tolist()]
    if not (stamps.min() >= 0 and stamps.max() < _MAX_STAMP_NS):
        bad = stamps[(stamps < 0) | (stamps >= _MAX_STAMP_NS)][0]
        raise InvalidSetting(f"stamp_ns must be in [0, 2³¹ s) [ns], got {bad}")
    return stamps.tolist()


def _header(stamp_ns: int, frame_id: str) -> Any:
    sec, nanosec = divmod(stamp_ns, _NS_PER_S)
    time = _T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)
    return _T["std_msgs/msg/Header"](stamp=time, frame_id=frame_id)


def _check_rigid(what: str, stamps: list[int], T: np.ndarray) -> None:
    """Raise `InvalidSetting` at the first of the (M, 4, 4) poses `T` that is not a finite
    rigid transform (rotation orthonormal to 1e-6, determinant +1)."""
    ok = rigid(T, _ROTATION_TOL)
    if not ok.all():
        k = int(np.flatnonzero(~ok)[0])
        raise InvalidSetting(f"{what} at stamp {stamps[k]} ns is not a finite rigid pose: {T[k]!r}")


def _pose_values(T: np.ndarray) -> np.ndarray:
    """(M, 7) `geometry_msgs/msg/Pose` of each of the (M, 4, 4) poses: position x, y, z
    [m], then the orientation's unit quaternion x, y, z, w (the message's field order)."""
    return np.hstack([T[:, :3, 3], Rotation.from_matrix(T[:, :3, :3]).as_quat()])


def _pose_msg(values: np.ndarray) -> Any:
    x, y, z, qx, qy, qz, qw = values.tolist()
    return _T["geometry_msgs/msg/Pose"](
        position=_T["geometry_msgs/msg/Point"](x=x, y=y, z=z),
        orientation=_T["geometry_msgs/msg/Quaternion"](x=qx, y=qy, z=qz, w=qw),
    )


_PROBE_STAMP_NS = 0x12345678 * _NS_PER_S + 0x0ABCDEF0  # a stamp whose bytes are unique
_STAMP = struct.Struct("<iI")  # builtin_interfaces/Time: sec int32, nanosec uint32
_STAMP_DTYPE = np.dtype([("sec", "<i4"), ("nanosec", "<u4")])  # the same, per message


class _CdrLayout:
    """A message type's CDR bytes with the stamp and fixed-size value fields patched in.

    Why not rosbags' `serialize_cdr` for every message: it rebuilds the whole message
    each time (a `/joint_states` message repeats its 17 joint names): 24 µs of the
    40 µs a `/joint_states` message took, and two such per master sample. The bytes
    here are still rosbags': `build(stamp_ns, *values)` makes the message, rosbags
    serialises it once with probe values, and the stamp's and each field's offsets are
    where the probe's bytes are found; a second probe must then give rosbags' bytes
    exactly, else `ItcmError` (a layout that cannot be patched is refused, not written
    wrong). Values are patched little-endian, as rosbags writes on this machine.

    Args:
        msgtype: the message type.
        build: `build(stamp_ns, *values)` → the message, each value an array of the
            dtype and size given.
        fields: (dtype, size ≥ 1) of each patched value; the other fields never change.
    """

    def __init__(
        self, msgtype: str, build: Callable[..., Any], fields: Sequence[tuple[str, int]]
    ) -> None:
        self.msgtype = msgtype
        self.dtypes = [np.dtype(dtype).newbyteorder("<") for dtype, _ in fields]
        probes = [self._probe(k, dtype, n) for k, (dtype, n) in enumerate(fields)]
        data = bytes(_TYPESTORE.serialize_cdr(build(_PROBE_STAMP_NS, *probes), msgtype))
        self.template = data
        self.stamp_at = self._find(data, _STAMP.pack(*divmod(_PROBE_STAMP_NS, _NS_PER_S)))
        self.spans = []
        for probe, dtype in zip(probes, self.dtypes, strict=True):
            raw = probe.astype(dtype).tobytes()
            at = self._find(data, raw)
            self.spans.append(slice(at, at + len(raw)))
        values = [-p - 3 for p in probes]
        check = _TYPESTORE.serialize_cdr(build(_PROBE_STAMP_NS + 1, *values), msgtype)
        if self.pack([_PROBE_STAMP_NS + 1], *(v[None] for v in values)) != [bytes(check)]:
            raise ItcmError(f"{msgtype}: its CDR layout cannot be patched in place")

    @staticmethod
    def _probe(k: int, dtype: str, n: int) -> np.ndarray:
        """Values of field `k` whose bytes appear nowhere else in the message."""
        base = 0x5A5A0000 if np.dtype(dtype).kind in "iu" else 0.25
        return (base + 1000 * (k + 1) + np.arange(n)).astype(dtype)

    def _find(self, data: bytes, raw: bytes) -> int:
        at = data.find(raw)
        if at < 0 or data.find(raw, at + 1) >= 0:
            raise ItcmError(f"{self.msgtype}: a field's place in its CDR bytes is not unique")
        return at

    def pack(self, stamps_ns: list[int], *values: np.ndarray) -> list[bytes]:
        """The CDR bytes of M messages at `stamps_ns` [ns] with `values` (M, size) each
        (the fields' order), patched into M copies of the template at once."""
        m = len(stamps_ns)
        rows = np.tile(np.frombuffer(self.template, np.uint8), (m, 1))
        stamps = np.empty(m, _STAMP_DTYPE)
        stamps["sec"], stamps["nanosec"] = np.divmod(np.asarray(stamps_ns, np.int64), _NS_PER_S)
        width = _STAMP_DTYPE.itemsize
        rows[:, self.stamp_at : self.stamp_at + width] = stamps.view(np.uint8).reshape(m, width)
        for span, value, dtype in zip(self.spans, values, self.dtypes, strict=True):
            raw = np.ascontiguousarray(value, dtype).view(np.uint8)
            rows[:, span] = raw.reshape(m, span.stop - span.start)
        data, n = rows.tobytes(), rows.shape[1]
        return [data[k * n : (k + 1) * n] for k in range(m)]


class _Messages(NamedTuple):
    """One connection's messages of M samples, as held until they are packed.

    Attributes:
        conn: the connection.
        layout: their CDR layout.
        values: the layout's field values, (M, size) each; with `poses`, the one
            (M, 4, 4) poses [m] whose `_pose_values` are its field.
        poses: `values` holds poses.
    """

    conn: Connection
    layout: _CdrLayout
    values: tuple[np.ndarray, ...]
    poses: bool = False


class BagWriter:
    """A ROS 2 bag being recorded; use as a context manager.

    Args:
        path: folder of the bag to write.
        joint_names: (J,) names of the joints, the order of every `position`.
        storage: "sqlite3" (`<name>.db3`) or "mcap" (`<name>.mcap`).
        chunk_s: sample time between commits of the sqlite3 database [s].

    Raises:
        itcm.outputs.OutputExists: `path` exists and was not claimed under the output
            rule, or `path.partial` exists (another writer, or a killed one's leftover).
    """

    def __init__(
        self,
        path: str | Path,
        joint_names: Sequence[str],
        *,
        storage: str = "sqlite3",
        chunk_s: float = CHUNK_S,
    ) -> None:
        self.path = Path(path)
        if storage not in STORAGES:
            raise InvalidSetting(f"unknown bag storage {storage!r}; valid: {sorted(STORAGES)}")
        names = tuple(joint_names)
        if not names or not all(isinstance(n, str) and n for n in names):
            raise InvalidSetting(f"joint_names must be non-empty strings, got {names!r}")
        if len(set(names)) != len(names):
            raise InvalidSetting(f"joint_names must be unique, got {names!r}")
        if not chunk_s > 0:
            raise InvalidSetting(f"chunk_s must be > 0 [s], got {chunk_s}")
        self.joint_names = names
        self.storage = storage
        if os.path.lexists(self.path):
            check_replace(self.path)  # refused now, not after the whole recording
        self._chunk_ns = round(chunk_s * _NS_PER_S)
        self._chunk_end: int | None = None
        self._master: tuple[Connection, Connection] | None = None
        self._poses: dict[str, Connection] = {}
        self._no_values = np.zeros(0)
        self._no_axes = np.zeros(0, dtype=np.float32)
        self._layouts: dict[Any, _CdrLayout] = {}
        # the blocks of messages held until the next commit: (M stamps, their messages)
        self._pending: list[tuple[list[int], tuple[_Messages, ...]]] = []
        self._writer: Writer | None = None
        try:
            # a signal while the bag is being created waits until it is open, and then
            # closes it like any interrupted recording (an empty bag, not a lost folder)
            with uninterrupted():
                self._open()
        except KeyboardInterrupt:
            self.close()
            raise

    def _open(self) -> None:
        self.partial = create_partial(self.path)
        try:
            self._writer = Writer(
                self.partial / self.path.name,
                version=Writer.VERSION_LATEST,
                storage_plugin=STORAGES[self.storage],
            )
            self._writer.open()
            # rosbags commits only on close; its sqlite3 connection is committed here
            # every chunk. No fsync per chunk (a killed process loses nothing the
            # kernel holds); the final commit in close() is synced.
            self._db = self._writer.storage.conn if self.storage == "sqlite3" else None
            self._cursor = self._writer.storage.cursor if self._db is not None else None
            if self._db is not None:
                self._db.execute("PRAGMA synchronous=OFF")
            self._joint_states = self._writer.add_connection(
                JOINT_STATES_TOPIC, JOINT_STATE_TYPE, typestore=_TYPESTORE
            )
        except BaseException:
            self._writer = None
            shutil.rmtree(self.partial, ignore_errors=True)
            raise

    def _commit_due(self, stamp: int) -> bool:
        """Will `_commit_before(stamp)` commit (`stamp` [ns] starts a new chunk)?"""
        return self._db is not None and self._chunk_end is not None and stamp >= self._chunk_end

    def _add(self, writer: Writer, stamps: list[int], messages: Sequence[_Messages]) -> None:
        """Write M samples: at each of the M `stamps` [ns], in order, the sample's message
        on each of the `messages`' connections (the messages of `Writer.write` of each).

        With sqlite3 storage they are held (`_pending`) until the next commit, and
        packed and inserted then (`_flush`): a killed process loses what was not
        committed either way, and the database's bytes depend only on the rows inserted,
        in order, and the commits between them. With mcap storage (or without the
        cursor) they are written at once.
        """
        if stamps:
            self._pending.append((stamps, tuple(messages)))
        if self._cursor is None:
            self._flush(writer)

    def _flush(self, writer: Writer) -> None:
        """Pack the held messages (`_pack`) and write them in order: with sqlite3 storage
        into rosbags' table, `_ROWS` rows per statement of multi-row VALUES (the rows,
        in order, of one `INSERT` each: the database bytes of rosbags' `write`, at half
        the CPU time of one `executemany` row), the writer's message counts and time
        range updated as its `write` updates them; else through `Writer.write`."""
        blocks, self._pending = self._pending, []
        packed = self._pack(blocks)
        if self._cursor is None:
            for (stamps, messages), data in zip(blocks, packed, strict=True):
                for k, stamp in enumerate(stamps):
                    for msg, raws in zip(messages, data, strict=True):
                        writer.write(msg.conn, stamp, raws[k])
            return
        values: list[Any] = []  # (topic id, stamp, bytes) of each row
        for (stamps, messages), data in zip(blocks, packed, strict=True):
            m, width = len(stamps), 3 * len(messages)
            rows: list[Any] = [None] * (m * width)
            for r, (msg, raws) in enumerate(zip(messages, data, strict=True)):
                rows[3 * r :: width] = [msg.conn.id] * m
                rows[3 * r + 1 :: width] = stamps
                rows[3 * r + 2 :: width] = raws
                writer.counts[msg.conn.id] += m
            values += rows
            writer.min_timestamp = min(writer.min_timestamp, min(stamps))
            writer.max_timestamp = max(writer.max_timestamp, max(stamps))
        n = len(values) // 3
        whole = n - n % _ROWS
        statement = _insert_statement(_ROWS)
        for k in range(0, 3 * whole, 3 * _ROWS):
            self._cursor.execute(statement, values[k : k + 3 * _ROWS])
        if whole < n:
            self._cursor.execute(_insert_statement(n - whole), values[3 * whole :])

    @staticmethod
    def _pack(blocks: list[tuple[list[int], tuple[_Messages, ...]]]) -> list[list[list[bytes]]]:
        """The CDR bytes of the blocks' messages: for each block, for each of its
        `_Messages`, the bytes of each of its samples.

        Every pose of the blocks is turned into its quaternion by one `_pose_values`
        (scipy's `from_matrix` converts each matrix on its own, so a stack gives each
        matrix's bits of a call of its own, and a call costs ~90 µs beside 0.6 µs a
        matrix), and the messages of each layout are packed by one `_CdrLayout.pack`.
        """
        poses = [msg.values[0] for _, messages in blocks for msg in messages if msg.poses]
        quats = iter(())
        if poses:
            bounds = np.cumsum([len(T) for T in poses])[:-1]
            quats = iter(np.split(_pose_values(np.concatenate(poses)), bounds))
        items: dict[_CdrLayout, list[tuple[list[int], tuple[np.ndarray, ...]]]] = {}
        for stamps, messages in blocks:
            for msg in messages:
                values = (next(quats),) if msg.poses else msg.values
                items.setdefault(msg.layout, []).append((stamps, values))
        packed: dict[_CdrLayout, Iterator[list[bytes]]] = {}
        for layout, group in items.items():
            stamps = [stamp for block_stamps, _ in group for stamp in block_stamps]
            fields = [np.concatenate(field) for field in zip(*(v for _, v in group), strict=True)]
            raws = layout.pack(stamps, *fields)
            ends = np.cumsum([len(block_stamps) for block_stamps, _ in group]).tolist()
            packed[layout] = iter([raws[a:b] for a, b in zip([0, *ends], ends, strict=False)])
        return [[next(packed[msg.layout]) for msg in messages] for _, messages in blocks]

    def _commit_before(self, stamp: int) -> None:
        """Commit what was written when `stamp` [ns] starts a new chunk."""
        if self._commit_due(stamp):
            with uninterrupted():
                self._flush(self._open_writer())
                self._db.commit()
        elif self._db is None or self._chunk_end is not None:
            return  # no sqlite3 storage, or `stamp` within the chunk
        self._chunk_end = stamp + self._chunk_ns

    @property
    def closed(self) -> bool:
        """The bag was closed (and is at `path`, unless closing failed)."""
        return self._writer is None

    def _open_writer(self) -> Writer:
        if self._writer is None:
            raise ItcmError(f"{self.path}: the bag is closed, nothing more can be written")
        return self._writer

    def write_joint_state(
        self,
        stamp_ns: int,
        position: np.ndarray,
        velocity: np.ndarray | None = None,
        effort: np.ndarray | None = None,
    ) -> None:
        """Write one `/joint_states` message.

        Args:
            stamp_ns: sample time [ns since the epoch, simulated or real].
            position: (J,) joint positions [rad or m] in the order of `joint_names`;
                all finite.
            velocity: (J,) joint velocities [rad/s or m/s], or None (not recorded).
            effort: (J,) joint efforts [N·m or N], or None (not recorded).
        """
        rows = (None if v is None else np.asarray(v, np.float64)[None] for v in (velocity, effort))
        self.write_joint_states([stamp_ns], np.asarray(position, np.float64)[None], *rows)

    def write_joint_states(
        self,
        stamps_ns: Sequence[int] | np.ndarray,
        positions: np.ndarray,
        velocities: np.ndarray | None = None,
        efforts: np.ndarray | None = None,
        poses: Sequence[tuple[str, str, np.ndarray]] = (),
    ) -> None:
        """`write_joint_state` for M messages at once, in order, each followed by the
        poses of its stamp on the `poses` topics: the messages (and the bag's bytes) of
        `write_joint_state` and `write_poses` of one stamp after the other.

        Shapes, stamps and poses are checked before any message is written; the
        messages before the first with a position that is not finite are written,
        then `InvalidSetting` names it.

        Args:
            stamps_ns: (M,) sample times [ns since the epoch].
            positions: (M, J) joint positions [rad or m].
            velocities: (M, J) joint velocities [rad/s or m/s], or None (not recorded).
            efforts: (M, J) joint efforts [N·m or N], or None (not recorded).
            poses: (topic, frame_id, T (M, 4, 4)) of each pose topic, as `write_poses`.
        """
        writer = self._open_writer()
        stamps = _stamps(stamps_ns)
        given = {"position": positions, "velocity": velocities, "effort": efforts}
        values = [self._rows(k, v, stamps) for k, v in given.items() if v is not None]
        checked = self._all_poses_of(stamps, poses)
        q = values[0]
        finite = np.isfinite(q).all(axis=1)
        good = len(stamps) if finite.all() else int(np.argmin(finite))
        layout = self._joint_state_layout(velocities is not None, efforts is not None)
        with uninterrupted():  # the messages and their count in the metadata, or none
            topics = [
                (self._pose_connection(writer, topic), self._pose_layout(frame), T)
                for topic, frame, T in checked
            ]

            def block(a: int, b: int) -> list[_Messages]:
                """The messages of samples a … b-1, copied (they are packed later)."""
                return [
                    _Messages(self._joint_states, layout, tuple(v[a:b].copy() for v in values)),
                    *(_Messages(c, pl, (T[a:b].copy(),), poses=True) for c, pl, T in topics),
                ]

            start = 0
            for k, stamp in enumerate(stamps[:good]):
                if self._commit_due(stamp):
                    self._add(writer, stamps[start:k], block(start, k))
                    start = k
                self._commit_before(stamp)
            self._add(writer, stamps[start:good], block(start, good))
        if good < len(stamps):
            j = int(np.flatnonzero(~np.isfinite(q[good]))[0])
            raise InvalidSetting(
                f"position of {self.joint_names[j]} at stamp {stamps[good]} ns is {q[good, j]}"
            )

    def _rows(self, name: str, value: np.ndarray, stamps: list[int]) -> np.ndarray:
        """`value` as (M, J) float64 for the M `stamps`, else `InvalidSetting`."""
        v = np.asarray(value, dtype=np.float64)
        if v.shape != (len(stamps), len(self.joint_names)):
            raise InvalidSetting(
                f"{name} must have shape ({len(self.joint_names)},) per message, got "
                f"{v.shape} for {len(stamps)} stamps from {stamps[:1]} ns"
            )
        return v

    def _joint_state_layout(self, velocity: bool, effort: bool) -> _CdrLayout:
        """The `/joint_states` layout with position, and velocity and effort if given."""
        key = (JOINT_STATE_TYPE, velocity, effort)
        layout = self._layouts.get(key)
        if layout is None:
            n = len(self.joint_names)

            def build(stamp: int, q: np.ndarray, *rest: np.ndarray) -> Any:
                values = iter(rest)
                return _T[JOINT_STATE_TYPE](
                    header=_header(stamp, ""),
                    name=list(self.joint_names),
                    position=q,
                    velocity=next(values) if velocity else self._no_values,
                    effort=next(values) if effort else self._no_values,
                )

            fields = [("f8", n)] * (1 + velocity + effort)
            layout = self._layouts[key] = _CdrLayout(JOINT_STATE_TYPE, build, fields)
        return layout

    def _pose_layout(self, frame_id: str) -> _CdrLayout:
        """The `PoseStamped` layout in `frame_id`: its (7,) pose (`_pose_values`)."""
        key = (POSE_TYPE, frame_id)
        layout = self._layouts.get(key)
        if layout is None:

            def build(stamp: int, pose: np.ndarray) -> Any:
                return _T[POSE_TYPE](header=_header(stamp, frame_id), pose=_pose_msg(pose))

            layout = self._layouts[key] = _CdrLayout(POSE_TYPE, build, [("f8", 7)])
        return layout

    def _buttons_layout(self) -> _CdrLayout:
        """The `/master/buttons` layout: no axes, its (2,) int32 buttons."""
        layout = self._layouts.get(JOY_TYPE)
        if layout is None:

            def build(stamp: int, buttons: np.ndarray) -> Any:
                return _T[JOY_TYPE](header=_header(stamp, ""), axes=self._no_axes, buttons=buttons)

            layout = self._layouts[JOY_TYPE] = _CdrLayout(JOY_TYPE, build, [("i4", 2)])
        return layout

    def write_master(
        self, stamp_ns: int, T_base_pen: np.ndarray, coupled: bool, gripper: bool
    ) -> None:
        """Write the master's state: `/master/pose` and `/master/buttons`, both at `stamp_ns`.

        Args:
            stamp_ns: sample time [ns since the epoch].
            T_base_pen: (4, 4) pose of the pen in `master_base` [m]; its rotation
                part must be orthonormal with determinant +1 (to 1e-6).
            coupled: the coupling (clutch) button is pressed.
            gripper: the gripper button is pressed.
        """
        self.write_master_many(
            [stamp_ns], np.asarray(T_base_pen, dtype=np.float64)[None], [coupled], [gripper]
        )

    def write_master_many(
        self,
        stamps_ns: Sequence[int] | np.ndarray,
        T_base_pen: np.ndarray,
        coupled: Sequence[bool] | np.ndarray,
        gripper: Sequence[bool] | np.ndarray,
    ) -> None:
        """`write_master` for M samples at once (the master runs at ~1 kHz).

        All samples are checked before any is written.

        Args:
            stamps_ns: (M,) sample times [ns since the epoch].
            T_base_pen: (M, 4, 4) poses of the pen in `master_base` [m].
            coupled: (M,) coupling button states.
            gripper: (M,) gripper button states.
        """
        writer = self._open_writer()
        stamps = _stamps(stamps_ns)
        m = len(stamps)
        T = np.asarray(T_base_pen, dtype=np.float64)
        buttons = np.stack([np.asarray(coupled), np.asarray(gripper)], axis=-1)
        if T.shape != (m, 4, 4) or buttons.shape != (m, 2):
            raise InvalidSetting(
                f"master samples: expected ({m}, 4, 4) poses and ({m},) buttons for {m} "
                f"stamps, got {T.shape} and {buttons.shape}"
            )
        _check_rigid("T_base_pen", stamps, T)
        if not stamps:
            return
        self._commit_before(stamps[0])
        pressed = buttons.astype(bool).astype(np.int32)
        with uninterrupted():
            pose_conn, joy_conn = self._master or self._add_master(writer)
            pose = _Messages(pose_conn, self._pose_layout(MASTER_FRAME), (T.copy(),), poses=True)
            self._add(
                writer, stamps, [pose, _Messages(joy_conn, self._buttons_layout(), (pressed,))]
            )

    def _add_master(self, writer: Writer) -> tuple[Connection, Connection]:
        self._master = (
            writer.add_connection(MASTER_POSE_TOPIC, POSE_TYPE, typestore=_TYPESTORE),
            writer.add_connection(MASTER_BUTTONS_TOPIC, JOY_TYPE, typestore=_TYPESTORE),
        )
        return self._master

    def write_poses(
        self, topic: str, frame_id: str, stamps_ns: Sequence[int] | np.ndarray, T: np.ndarray
    ) -> None:
        """Write M `geometry_msgs/msg/PoseStamped` messages on `topic` (e.g. ground truth).

        Args:
            topic: topic name (not one of the joint-state or master topics).
            frame_id: the frame the poses are in (`header.frame_id`).
            stamps_ns: (M,) sample times [ns since the epoch].
            T: (M, 4, 4) poses [m], each a finite rigid transform.
        """
        writer = self._open_writer()
        stamps = _stamps(stamps_ns)
        T = self._poses_of(topic, stamps, T)
        conn = self._pose_connection(writer, topic)
        if not stamps:
            return
        self._commit_before(stamps[0])
        poses = _Messages(conn, self._pose_layout(frame_id), (T.copy(),), poses=True)
        with uninterrupted():
            self._add(writer, stamps, [poses])

    def _poses_of(self, topic: str, stamps: list[int], T: np.ndarray) -> np.ndarray:
        """`T` as (M, 4, 4) float64 finite rigid poses for `topic` at the M `stamps`, else
        `InvalidSetting` (also for the joint-state and master topics)."""
        if topic in _OWN_TOPICS:
            raise InvalidSetting(f"topic {topic} is written by its own method")
        T = np.asarray(T, dtype=np.float64)
        if T.shape != (len(stamps), 4, 4):
            raise InvalidSetting(f"{topic}: expected ({len(stamps)}, 4, 4) poses, got {T.shape}")
        _check_rigid(topic, stamps, T)
        return T

    def _all_poses_of(
        self, stamps: list[int], poses: Sequence[tuple[str, str, np.ndarray]]
    ) -> list[tuple[str, str, np.ndarray]]:
        """`_poses_of` of each (topic, frame_id, T) in order, the rigid poses of all
        topics checked at once (a check costs ~30 µs a call, most of it not per pose);
        when any fails, topic by topic, so the error is the one `_poses_of` gives."""
        given = [(topic, frame, np.asarray(T, dtype=np.float64)) for topic, frame, T in poses]
        m = len(stamps)
        if (
            given
            and all(topic not in _OWN_TOPICS and T.shape == (m, 4, 4) for topic, _, T in given)
            and rigid(np.concatenate([T for _, _, T in given]), _ROTATION_TOL).all()
        ):
            return given
        return [(topic, frame, self._poses_of(topic, stamps, T)) for topic, frame, T in given]

    def _pose_connection(self, writer: Writer, topic: str) -> Connection:
        """The connection of pose topic `topic`, added at its first use."""
        conn = self._poses.get(topic)
        if conn is None:
            conn = self._poses[topic] = writer.add_connection(
                topic, POSE_TYPE, typestore=_TYPESTORE
            )
        return conn

    def close(self) -> None:
        """Finish the bag and move it onto `path`; calling it again does nothing.

        If finishing fails, `path` is left as it was and `path.partial` keeps what
        was committed. A signal during closing waits until the bag is closed.
        """
        with uninterrupted():
            if self._finish():
                replace_path(self.partial / self.path.name, self.path)
                self.partial.rmdir()

    def _finish(self) -> bool:
        """Close the bag in the partial folder; False if it was closed already."""
        writer, self._writer = self._writer, None
        if writer is None:
            return False
        if self._db is not None:
            self._flush(writer)
            self._db.commit()
            self._db.execute("PRAGMA synchronous=FULL")
        writer.close()
        return True

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        """Close the bag; an interrupt (Ctrl-C, SIGTERM) moves it onto `path` as `close`
        does, any other error leaves it closed in `path.partial` beside the error."""
        if exc is None or isinstance(exc, KeyboardInterrupt):
            self.close()
        else:
            with uninterrupted():
                self._finish()
