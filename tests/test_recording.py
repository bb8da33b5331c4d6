"""load_recording: ROS 1, ROS 2 and npz inputs, concatenation, re-indexing, clear errors."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.rosbag1 import Writer as Ros1Writer
from rosbags.rosbag2 import Writer as Ros2Writer
from rosbags.typesys import Stores, get_typestore
from rosbags.typesys.store import Typestore

from itcm.bags import BagWriter
from itcm.errors import InvalidRecording, InvalidSetting, UnknownName
from itcm.recording import NPZ_RATE_HZ, JointNames, Recording, load_recording, save_npz
from itcm.robot import ARM_JOINTS, HEAD_JOINTS, LIFT_JOINT

NAMES = (LIFT_JOINT, *ARM_JOINTS, *HEAD_JOINTS)
T0_NS = 1_700_000_000_000_000_000
DT_NS = 20_000_000  # 50 Hz
JS = "sensor_msgs/msg/JointState"


def _random(seed: int, n: int, j: int = len(NAMES)) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return T0_NS + DT_NS * np.arange(n, dtype=np.int64), rng.uniform(-2.0, 2.0, (n, j))


def _bag(path: Path, stamps: np.ndarray, q: np.ndarray, names: Sequence[str] = NAMES) -> Path:
    with BagWriter(path, names) as bag:
        for t, qk in zip(stamps, q, strict=True):
            bag.write_joint_state(int(t), qk)
    return path


def _joint_state(
    ts: Typestore, header_ns: int, names: Sequence[str], q: np.ndarray, ros1: bool = False
) -> object:
    sec, nanosec = divmod(header_ns, 1_000_000_000)
    stamp = ts.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)
    header = {"seq": 0} if ros1 else {}
    return ts.types[JS](
        header=ts.types["std_msgs/msg/Header"](stamp=stamp, frame_id="", **header),
        name=list(names),
        position=np.asarray(q, dtype=np.float64),
        velocity=np.zeros(0),
        effort=np.zeros(0),
    )


def _raw_ros2(
    path: Path,
    msgs: Sequence[tuple[int, int, Sequence[str], np.ndarray]],
    topic: str = "/joint_states",
) -> Path:
    """A ROS 2 bag of (log time, header stamp, names, positions) messages, any layout."""
    ts = get_typestore(Stores.ROS2_HUMBLE)
    with Ros2Writer(path, version=9) as writer:
        conn = writer.add_connection(topic, JS, typestore=ts)
        for log_ns, header_ns, names, q in msgs:
            writer.write(conn, log_ns, ts.serialize_cdr(_joint_state(ts, header_ns, names, q), JS))
    return path


def test_ros1_bag_reads_the_same(tmp_path: Path) -> None:
    stamps, q = _random(1, 300)
    ts = get_typestore(Stores.ROS1_NOETIC)
    path = tmp_path / "run.bag"
    with Ros1Writer(path) as writer:
        conn = writer.add_connection("/joint_states", JS, typestore=ts)
        other = writer.add_connection("/chatter", "std_msgs/msg/String", typestore=ts)
        for t, qk in zip(stamps, q, strict=True):
            writer.write(
                conn, int(t), ts.serialize_ros1(_joint_state(ts, int(t), NAMES, qk, ros1=True), JS)
            )
        chat = ts.types["std_msgs/msg/String"](data="not a joint state")
        writer.write(other, int(stamps[0]), ts.serialize_ros1(chat, "std_msgs/msg/String"))
    rec = load_recording([path])
    assert rec.names == NAMES
    assert rec.sources == (str(path),)
    np.testing.assert_array_equal(rec.positions, q)
    np.testing.assert_array_equal(rec.stamps, stamps)
    ros2 = load_recording([_bag(tmp_path / "run2", stamps, q)])
    np.testing.assert_array_equal(ros2.positions, rec.positions)
    np.testing.assert_array_equal(ros2.stamps, rec.stamps)


def test_npz_round_trip(tmp_path: Path) -> None:
    stamps, q = _random(2, 250)
    rec = load_recording([_bag(tmp_path / "run", stamps, q)])
    save_npz(rec, tmp_path / "run.npz")
    back = load_recording([tmp_path / "run.npz"])
    assert back.names == rec.names
    np.testing.assert_array_equal(back.positions, rec.positions)
    np.testing.assert_array_equal(back.stamps, rec.stamps)
    assert back.stamps.dtype == np.int64
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run", "run.npz"]
    with pytest.raises(InvalidSetting, match=r"\.npz"):
        save_npz(rec, tmp_path / "run.txt")


def test_npz_without_stamps_is_50_hz(tmp_path: Path) -> None:
    _, q = _random(3, 100)
    np.savez(tmp_path / "q.npz", names=np.array(NAMES), positions=q)
    rec = load_recording([tmp_path / "q.npz"])
    assert NPZ_RATE_HZ == 50.0
    np.testing.assert_array_equal(rec.stamps, np.arange(100) * 20_000_000)
    assert rec.duration_s == pytest.approx(99 / 50)
    np.testing.assert_array_equal(rec.positions, q)


def test_two_bags_read_as_one(tmp_path: Path) -> None:
    s1, q1 = _random(4, 120)
    s2, q2 = _random(5, 80)
    s2 = s2 + 3_600 * 1_000_000_000
    a = _bag(tmp_path / "a", s1, q1)
    # the second bag lists its joints in another order, and has no head joints
    order = [7, 0, 3, 1, 2, 4, 5, 6]
    names_b = [NAMES[i] for i in order]
    b = _bag(tmp_path / "b", s2, q2[:, order], names_b)
    rec = load_recording([a, b])
    assert len(rec) == 120 + 80
    assert rec.sources == (str(a), str(b))
    assert rec.names == NAMES[:8]  # joints common to both, in the first file's order
    np.testing.assert_array_equal(rec.positions, np.concatenate([q1[:, :8], q2[:, :8]]))
    np.testing.assert_array_equal(rec.stamps, np.concatenate([s1, s2]))
    np.testing.assert_array_equal(rec.arm(), np.concatenate([q1[:, 1:8], q2[:, 1:8]]))
    backwards = load_recording([b, a])
    assert backwards.names == tuple(names_b)
    np.testing.assert_array_equal(backwards.stamps, np.concatenate([s2, s1]))


def test_messages_are_reindexed_by_name(tmp_path: Path) -> None:
    """Random name orders per message, against a plain per-message loop."""
    rng = np.random.default_rng(6)
    n = 60
    msgs, expected = [], np.empty((n, len(NAMES)))
    for k in range(n):
        perm = rng.permutation(len(NAMES)) if k else np.arange(len(NAMES))
        names = [NAMES[i] for i in perm] + (["extra_joint"] if k % 3 else [])
        q = rng.normal(size=len(names))
        msgs.append((T0_NS + k * DT_NS, T0_NS + k * DT_NS, names, q))
        for name, value in zip(names, q, strict=True):
            if name in NAMES:
                expected[k, NAMES.index(name)] = value
    rec = load_recording([_raw_ros2(tmp_path / "run", msgs)])
    assert rec.names == NAMES
    np.testing.assert_array_equal(rec.positions, expected)


def test_zero_header_stamp_falls_back_to_log_time(tmp_path: Path) -> None:
    q = np.zeros(len(NAMES))
    msgs = [(T0_NS, T0_NS + 5, NAMES, q), (T0_NS + DT_NS, 0, NAMES, q)]
    rec = load_recording([_raw_ros2(tmp_path / "run", msgs)])
    np.testing.assert_array_equal(rec.stamps, [T0_NS + 5, T0_NS + DT_NS])


def test_recording_accessors(tmp_path: Path) -> None:
    stamps, q = _random(7, 50)
    path = _bag(tmp_path / "run", stamps, q)
    rec = load_recording(path)  # a single path is accepted too
    np.testing.assert_array_equal(rec.arm(), q[:, 1:8])
    np.testing.assert_array_equal(rec.lift(), q[:, 0])
    np.testing.assert_array_equal(rec.joint("head_2_joint"), q[:, 9])
    assert len(rec) == 50
    assert rec.duration_s == pytest.approx(49 * 0.02)
    for a in (rec.positions, rec.stamps, rec.joint("arm_3_joint")):
        assert not a.flags.writeable
    with pytest.raises(UnknownName, match=r"no joint 'arm_8_joint'.*'arm_7_joint'"):
        rec.joint("arm_8_joint")
    no_arm = Recording(
        names=("a", "arm_2_joint"), positions=q[:, :2], stamps=stamps, sources=("x.npz",)
    )
    with pytest.raises(InvalidRecording, match=r"x\.npz.*arm_1_joint.*arm_3_joint"):
        no_arm.arm()
    with pytest.raises(InvalidRecording, match=r"x\.npz.*torso_lift_joint"):
        no_arm.lift()


def test_recording_does_not_share_memory(tmp_path: Path) -> None:
    stamps, q = _random(8, 10)
    rec = Recording(names=NAMES, positions=q, stamps=stamps)
    q[0, 0] = 99.0
    stamps[0] = 0
    assert rec.positions[0, 0] != 99.0
    assert rec.stamps[0] == T0_NS
    assert not np.shares_memory(rec.arm(), rec.positions)


# Bad inputs: each raises InvalidRecording naming the file and what is wrong.


def test_missing_path(tmp_path: Path) -> None:
    with pytest.raises(InvalidRecording, match=r"nowhere\.bag: recording not found"):
        load_recording([tmp_path / "nowhere.bag"])
    with pytest.raises(InvalidRecording, match="no recording"):
        load_recording([])


def test_truncated_db3(tmp_path: Path) -> None:
    stamps, q = _random(9, 500)
    path = _bag(tmp_path / "run", stamps, q)
    db = path / "run.db3"
    db.write_bytes(db.read_bytes()[: db.stat().st_size // 2])
    with pytest.raises(InvalidRecording, match=r"run: not a readable ROS 2 bag.*malformed"):
        load_recording([path])


def test_truncated_ros1_bag(tmp_path: Path) -> None:
    stamps, q = _random(10, 500)
    ts = get_typestore(Stores.ROS1_NOETIC)
    path = tmp_path / "run.bag"
    with Ros1Writer(path) as writer:
        conn = writer.add_connection("/joint_states", JS, typestore=ts)
        for t, qk in zip(stamps, q, strict=True):
            writer.write(
                conn, int(t), ts.serialize_ros1(_joint_state(ts, int(t), NAMES, qk, ros1=True), JS)
            )
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    with pytest.raises(InvalidRecording, match=r"run\.bag: not a readable ROS 1 bag.*reindex"):
        load_recording([path])
    path.write_bytes(b"not a bag")
    with pytest.raises(InvalidRecording, match=r"run\.bag: not a readable ROS 1 bag.*magic"):
        load_recording([path])


@pytest.mark.parametrize(
    ("text", "what"),
    [(":: [garbage", "YAML"), ("other: 1\n", "rosbag2_bagfile_information"), (b"\xff\xfe", "utf")],
)
def test_garbage_metadata(tmp_path: Path, text: str | bytes, what: str) -> None:
    path = _bag(tmp_path / "run", *_random(11, 5))
    meta = path / "metadata.yaml"
    meta.write_bytes(text if isinstance(text, bytes) else text.encode())
    with pytest.raises(InvalidRecording, match=rf"run: not a readable ROS 2 bag.*{what}"):
        load_recording([path])


def test_missing_metadata_and_unknown_files(tmp_path: Path) -> None:
    path = _bag(tmp_path / "run", *_random(12, 5))
    (path / "metadata.yaml").unlink()
    with pytest.raises(InvalidRecording, match=r"run: a folder without metadata\.yaml"):
        load_recording([path])
    (tmp_path / "q.csv").write_text("1,2\n")
    with pytest.raises(InvalidRecording, match=r"q\.csv: not a recording"):
        load_recording([tmp_path / "q.csv"])
    (tmp_path / "bad.npz").write_bytes(b"PK garbage")
    with pytest.raises(InvalidRecording, match=r"bad\.npz: not a readable \.npz"):
        load_recording([tmp_path / "bad.npz"])


def test_bag_without_the_topic_lists_its_topics(tmp_path: Path) -> None:
    q = np.zeros(len(NAMES))
    path = _raw_ros2(tmp_path / "run", [(T0_NS, T0_NS, NAMES, q)], topic="/robot/joint_states")
    with pytest.raises(
        InvalidRecording,
        match=r"run: no topic '/joint_states'; the bag has \['/robot/joint_states \(sensor_msgs",
    ):
        load_recording([path])
    assert len(load_recording([path], topic="/robot/joint_states")) == 1


def test_recording_without_arm_joints(tmp_path: Path) -> None:
    names = [n for n in NAMES if n not in ("arm_2_joint", "arm_5_joint")]
    good = _bag(tmp_path / "good", *_random(13, 5))
    bad = _bag(tmp_path / "bad", *_random(13, 5, len(names)), names=names)
    with pytest.raises(
        InvalidRecording, match=r"bad: .*lacks the arm joints \['arm_2_joint', 'arm_5_joint'\]"
    ):
        load_recording([good, bad])
    np.savez(tmp_path / "bad.npz", names=np.array(names), positions=np.zeros((3, len(names))))
    with pytest.raises(InvalidRecording, match=r"bad\.npz: .*lacks the arm joints"):
        load_recording([tmp_path / "bad.npz"])


def test_message_lacking_a_joint(tmp_path: Path) -> None:
    q = np.zeros(len(NAMES))
    msgs = [(T0_NS + k * DT_NS, T0_NS + k * DT_NS, NAMES, q) for k in range(10)]
    msgs[7] = (msgs[7][0], msgs[7][1], NAMES[:-1], q[:-1])
    path = _raw_ros2(tmp_path / "run", msgs)
    with pytest.raises(
        InvalidRecording,
        match=r"run: the message at t = 0\.140 s .* lacks the joints \['head_2_joint'\]",
    ):
        load_recording([path])


def test_non_finite_values(tmp_path: Path) -> None:
    stamps, q = _random(14, 30)
    q[17, 4] = np.inf
    q[20, 2] = np.nan
    msgs = [(int(t), int(t), NAMES, qk) for t, qk in zip(stamps, q, strict=True)]
    path = _raw_ros2(tmp_path / "run", msgs)
    with pytest.raises(
        InvalidRecording,
        match=rf"run: arm_4_joint is inf at t = 0\.340 s \(stamp {stamps[17]} ns\), sample 17 \(2 ",
    ):
        load_recording([path])
    q[17, 4] = 0.0
    np.savez(tmp_path / "q.npz", names=np.array(NAMES), positions=q)
    with pytest.raises(InvalidRecording, match=r"q\.npz: arm_2_joint is nan at t = 0\.400 s"):
        load_recording([tmp_path / "q.npz"])


def test_empty_recordings(tmp_path: Path) -> None:
    path = _raw_ros2(tmp_path / "run", [])
    with pytest.raises(
        InvalidRecording, match=r"run: the recording is empty \(no messages on /joint_states\)"
    ):
        load_recording([path])
    np.savez(tmp_path / "e.npz", names=np.array(NAMES), positions=np.zeros((0, len(NAMES))))
    with pytest.raises(InvalidRecording, match=r"e\.npz: the recording is empty"):
        load_recording([tmp_path / "e.npz"])
    with pytest.raises(InvalidRecording, match="empty"):
        Recording(names=NAMES, positions=np.zeros((0, len(NAMES))), stamps=np.zeros(0, np.int64))


def _deserialised(path: Path, topic: str = "/joint_states") -> tuple[list, np.ndarray, list]:
    """Names, header stamps [ns] and positions of every message, by rosbags' deserialiser."""
    names, stamps, positions = [], [], []
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
        conns = [c for c in reader.connections if c.topic == topic]
        for conn, _, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            names.append(tuple(msg.name))
            stamps.append(msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec)
            positions.append(msg.position)
    return names, np.array(stamps), positions


@pytest.mark.parametrize("little_endian", [True, False])
def test_bulk_decoding_equals_rosbags_deserialiser(tmp_path: Path, little_endian: bool) -> None:
    """Frame ids, velocities and efforts of several lengths, names in two orders, in
    both CDR byte orders: the bulk decoder gives what rosbags' deserialiser gives."""
    ts = get_typestore(Stores.ROS2_HUMBLE)
    rng = np.random.default_rng(21)
    path = tmp_path / "run"
    with Ros2Writer(path, version=9) as writer:
        conn = writer.add_connection("/joint_states", JS, typestore=ts)
        other = writer.add_connection("/chatter", "std_msgs/msg/String", typestore=ts)
        for k in range(90):
            names = list(NAMES if k % 4 else reversed(NAMES))
            sec, nanosec = divmod(T0_NS + k * DT_NS, 1_000_000_000)
            msg = ts.types[JS](
                header=ts.types["std_msgs/msg/Header"](
                    stamp=ts.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec),
                    frame_id="odom" * (k % 3),
                ),
                name=names,
                position=rng.normal(size=len(names)),
                velocity=rng.normal(size=len(names) * (k % 2)),
                effort=np.zeros(0),
            )
            raw = ts.serialize_cdr(msg, JS, little_endian=little_endian)
            writer.write(conn, T0_NS + k * DT_NS, raw)
            text = ts.types["std_msgs/msg/String"](data="x" * k)
            writer.write(other, T0_NS + k * DT_NS, ts.serialize_cdr(text, "std_msgs/msg/String"))
    names, stamps, positions = _deserialised(path)
    rec = load_recording([path])
    np.testing.assert_array_equal(rec.stamps, stamps)
    for k in range(90):
        expected = dict(zip(names[k], positions[k], strict=True))
        np.testing.assert_array_equal(rec.positions[k], [expected[n] for n in rec.names])


def test_a_damaged_message_names_the_bag(tmp_path: Path) -> None:
    ts = get_typestore(Stores.ROS2_HUMBLE)
    good = bytes(ts.serialize_cdr(_joint_state(ts, T0_NS, NAMES, np.zeros(len(NAMES))), JS))
    path = tmp_path / "run"
    with Ros2Writer(path, version=9) as writer:
        conn = writer.add_connection("/joint_states", JS, typestore=ts)
        writer.write(conn, T0_NS, good)
        writer.write(conn, T0_NS + DT_NS, good[:-40])  # cut inside the positions
    with pytest.raises(InvalidRecording, match=r"run: /joint_states: message 1 is damaged"):
        load_recording([path])


TIAGO_PLUS_PLUS = (
    LIFT_JOINT,
    *(f"arm_left_{i}_joint" for i in range(1, 8)),
    *(f"arm_right_{i}_joint" for i in range(1, 8)),
    *HEAD_JOINTS,
)


def test_a_joint_name_map_reads_a_tiago_plus_plus_bag(tmp_path: Path) -> None:
    stamps, q = _random(22, 40, len(TIAGO_PLUS_PLUS))
    path = _bag(tmp_path / "tiago++", stamps, q, names=TIAGO_PLUS_PLUS)
    with pytest.raises(InvalidRecording) as err:
        load_recording([path])
    message = str(err.value)
    assert "tiago++: the recording lacks the arm joints" in message
    assert all(f"'arm_{i}_joint'" in message for i in range(1, 8))
    assert "[robot.joints]" in message and "arm_left_1_joint" in message
    left = JointNames(**{f"arm_{i}_joint": f"arm_left_{i}_joint" for i in range(1, 8)})
    rec = load_recording([path], joints=left)
    np.testing.assert_array_equal(rec.arm(), q[:, 1:8])
    np.testing.assert_array_equal(rec.lift(), q[:, 0])
    right = JointNames(**{f"arm_{i}_joint": f"arm_right_{i}_joint" for i in range(1, 8)})
    np.testing.assert_array_equal(load_recording([path], joints=right).arm(), q[:, 8:15])
    assert "arm_right_1_joint" not in load_recording([path], joints=right).names


def test_a_mapped_name_replaces_the_column_of_that_name(tmp_path: Path) -> None:
    stamps, q = _random(23, 10, len(NAMES) + 1)
    names = (*NAMES, "arm_1_joint_sensor")
    path = _bag(tmp_path / "run", stamps, q, names=names)
    rec = load_recording([path], joints=JointNames(arm_1_joint="arm_1_joint_sensor"))
    np.testing.assert_array_equal(rec.joint("arm_1_joint"), q[:, -1])
    assert rec.names.count("arm_1_joint") == 1 and "arm_1_joint_sensor" not in rec.names


def test_every_missing_joint_is_named_at_once(tmp_path: Path) -> None:
    names = [n for n in NAMES if n not in ("arm_3_joint", "arm_6_joint", LIFT_JOINT)]
    path = _bag(tmp_path / "run", *_random(24, 5, len(names)), names=names)
    with pytest.raises(
        InvalidRecording,
        match=r"run: the recording lacks the arm and lift joints "
        r"\['arm_3_joint', 'arm_6_joint', 'torso_lift_joint'\]",
    ):
        load_recording([path])
    mapped = JointNames(arm_3_joint="left_3")
    with pytest.raises(InvalidRecording, match=r"arm_3_joint \(recorded as 'left_3'\)"):
        load_recording([path], joints=mapped)


def test_recording_parts_give_each_file_its_rows(tmp_path: Path) -> None:
    a = _bag(tmp_path / "a", *_random(25, 7))
    b = _bag(tmp_path / "b", *_random(26, 5))
    rec = load_recording([a, b])
    assert rec.counts == (7, 5)
    assert rec.parts() == [(str(a), slice(0, 7)), (str(b), slice(7, 12))]
    with pytest.raises(InvalidRecording, match="counts"):
        Recording(rec.names, rec.positions, rec.stamps, rec.sources, (7, 4))


def test_a_missing_database_file_is_named_and_not_created(tmp_path: Path) -> None:
    path = _bag(tmp_path / "run", *_random(27, 5))
    (path / "run.db3").unlink()
    with pytest.raises(
        InvalidRecording, match=r"run: not a readable ROS 2 bag: .*run\.db3'\] are missing"
    ):
        load_recording([path])
    assert sorted(p.name for p in path.iterdir()) == ["metadata.yaml"]


@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
def test_bags_of_the_writer_decode_as_rosbags_deserialises_them(
    tmp_path: Path, storage: str
) -> None:
    """Every message of a BagWriter bag (TIAGo++ names, velocities and efforts, the
    master stream beside them), in both storages: the bulk decoder's positions and
    stamps are rosbags' own, and the 1 kHz master topics are not mistaken for joints."""
    rng = np.random.default_rng(31)
    n = 120
    stamps = T0_NS + DT_NS * np.arange(n, dtype=np.int64)
    q = rng.normal(size=(n, len(TIAGO_PLUS_PLUS)))
    path = tmp_path / "run"
    with BagWriter(path, TIAGO_PLUS_PLUS, storage=storage) as bag:
        for k in range(n):
            bag.write_joint_state(int(stamps[k]), q[k], velocity=-q[k], effort=q[k] ** 2)
            master = np.tile(np.eye(4), (20, 1, 1))
            master[:, :3, 3] = rng.normal(size=(20, 3))
            master_ns = stamps[k] + np.arange(20) * 1_000_000
            bag.write_master_many(master_ns, master, np.ones(20, bool), np.zeros(20, bool))
    names, header, positions = _deserialised(path)
    assert len(names) == n and set(names) == {TIAGO_PLUS_PLUS}
    left = JointNames(**{f"arm_{i}_joint": f"arm_left_{i}_joint" for i in range(1, 8)})
    rec = load_recording([path], joints=left)
    np.testing.assert_array_equal(rec.stamps, header)
    columns = [left.recorded().get(c, c) for c in rec.names]
    index = [TIAGO_PLUS_PLUS.index(c) for c in columns]
    np.testing.assert_array_equal(rec.positions, np.array(positions)[:, index])


def test_messages_of_another_layout_are_decoded_by_their_own(tmp_path: Path) -> None:
    """One bag whose messages change their names, their order and their count part way:
    each message is decoded by its own layout, as rosbags' deserialiser reads it; a
    message with more positions than names is refused, naming the message."""
    extra = (*NAMES, "gripper_left_finger_joint")
    msgs = []
    for k in range(30):
        names = extra if k % 7 == 3 else NAMES[::-1] if k % 5 == 1 else NAMES
        q = np.arange(len(names), dtype=float) + k / 10
        msgs.append((T0_NS + k * DT_NS, T0_NS + k * DT_NS, names, q))
    path = _raw_ros2(tmp_path / "mixed", msgs)
    names, _, positions = _deserialised(path)
    rec = load_recording([path])
    assert rec.names == NAMES
    for k in range(30):
        expected = dict(zip(names[k], positions[k], strict=True))
        np.testing.assert_array_equal(rec.positions[k], [expected[c] for c in NAMES])
    bad = [*msgs[:4], (msgs[4][0], msgs[4][1], NAMES[:-1], np.zeros(len(NAMES)))]
    with pytest.raises(
        InvalidRecording, match=r"bad: /joint_states: message 4 has 9 joint names but 10 positions"
    ):
        load_recording([_raw_ros2(tmp_path / "bad", bad)])


def test_shards_read_side_by_side_keep_their_order_and_the_first_error(tmp_path: Path) -> None:
    """The shards of a folder are read by several threads: the rows still come in
    the shards' order, and of two unreadable shards the first one is named."""
    shards = tmp_path / "sweep"
    parts = [_random(40 + i, 50 + 10 * i) for i in range(5)]
    for i, (stamps, q) in enumerate(parts):
        _bag(shards / f"shard_{i:03d}", stamps, q)
    rec = load_recording([shards])
    np.testing.assert_array_equal(rec.positions, np.concatenate([q for _, q in parts]))
    assert rec.counts == tuple(len(s) for s, _ in parts)
    for i in (1, 3):
        db = shards / f"shard_{i:03d}" / f"shard_{i:03d}.db3"
        db.write_bytes(db.read_bytes()[: db.stat().st_size // 2])
    with pytest.raises(InvalidRecording, match=r"shard_001: not a readable ROS 2 bag.*malformed"):
        load_recording([shards])
