"""BagWriter: round trips through rosbags, determinism, master topics, the partial folder,
chunk commits, atomic close under the output rule."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from scipy.spatial.transform import Rotation

from itcm.bags import (
    JOINT_STATES_TOPIC,
    MASTER_BUTTONS_TOPIC,
    MASTER_FRAME,
    MASTER_POSE_TOPIC,
    BagWriter,
)
from itcm.errors import InvalidSetting, ItcmError
from itcm.interrupts import Terminated
from itcm.outputs import RECORDING, OutputExists, claimed
from itcm.partial import readable_bags
from itcm.recording import load_recording
from itcm.robot import ARM_JOINTS, HEAD_JOINTS, LIFT_JOINT

NAMES = (LIFT_JOINT, *ARM_JOINTS, *HEAD_JOINTS)
T0_NS = 1_700_000_000_123_000_000
DT_NS = 20_000_000  # 50 Hz


def _stream(seed: int, seconds: float = 10.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Stamps (N,) [ns] at 50 Hz and random positions and velocities (N, J)."""
    rng = np.random.default_rng(seed)
    n = round(50 * seconds)
    stamps = T0_NS + DT_NS * np.arange(n, dtype=np.int64)
    return stamps, rng.uniform(-2.0, 2.0, (n, len(NAMES))), rng.normal(size=(n, len(NAMES)))


def _write(path: Path, seed: int = 0, storage: str = "sqlite3") -> tuple[np.ndarray, ...]:
    stamps, q, dq = _stream(seed)
    with BagWriter(path, NAMES, storage=storage) as bag:
        for t, qk, dqk in zip(stamps, q, dq, strict=True):
            bag.write_joint_state(int(t), qk, velocity=dqk)
    return stamps, q, dq


def _messages(path: Path, topic: str) -> list[tuple[int, bytes, object]]:
    """(log time [ns], raw CDR bytes, message) of every message on `topic`."""
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
        conns = [c for c in reader.connections if c.topic == topic]
        return [
            (t, bytes(raw), reader.deserialize(raw, c.msgtype))
            for c, t, raw in reader.messages(connections=conns)
        ]


def _topics(path: Path) -> list[str]:
    with AnyReader([path]) as reader:
        return sorted(reader.topics)


@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
def test_joint_states_round_trip(tmp_path: Path, storage: str) -> None:
    path = tmp_path / "run"
    stamps, q, dq = _write(path, seed=1, storage=storage)
    rec = load_recording([path])
    assert len(rec) == 50 * 10 == len(stamps)
    assert rec.names == NAMES
    np.testing.assert_array_equal(rec.positions, q)
    np.testing.assert_array_equal(rec.stamps, stamps)
    assert rec.duration_s == pytest.approx(9.98, abs=1e-12)
    msgs = _messages(path, JOINT_STATES_TOPIC)
    assert [t for t, _, _ in msgs] == stamps.tolist()
    first = msgs[0][2]
    assert first.header.frame_id == ""
    assert first.header.stamp.sec * 1_000_000_000 + first.header.stamp.nanosec == stamps[0]
    assert list(first.name) == list(NAMES)
    np.testing.assert_array_equal(np.stack([m.velocity for _, _, m in msgs]), dq)
    assert all(m.effort.size == 0 for _, _, m in msgs)
    assert _topics(path) == [JOINT_STATES_TOPIC]  # master topics only on first use
    assert (path / f"run.{'db3' if storage == 'sqlite3' else 'mcap'}").is_file()


def test_effort_is_written(tmp_path: Path) -> None:
    effort = np.linspace(-5.0, 5.0, len(NAMES))
    with BagWriter(tmp_path / "run", NAMES) as bag:
        bag.write_joint_state(T0_NS, np.zeros(len(NAMES)), effort=effort)
    ((_, _, msg),) = _messages(tmp_path / "run", JOINT_STATES_TOPIC)
    np.testing.assert_array_equal(msg.effort, effort)
    assert msg.velocity.size == 0


@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
def test_same_inputs_give_identical_bytes(tmp_path: Path, storage: str) -> None:
    a, b = tmp_path / "a" / "run", tmp_path / "b" / "run"
    _write(a, seed=7, storage=storage)
    _write(b, seed=7, storage=storage)
    raw_a = [(t, raw) for t, raw, _ in _messages(a, JOINT_STATES_TOPIC)]
    raw_b = [(t, raw) for t, raw, _ in _messages(b, JOINT_STATES_TOPIC)]
    assert len(raw_a) == 500
    assert raw_a == raw_b
    for f in sorted(a.iterdir()):  # the whole bag, not only the messages
        assert f.read_bytes() == (b / f.name).read_bytes(), f.name
    _write(tmp_path / "c" / "run", seed=8, storage=storage)
    assert [raw for _, raw, _ in _messages(tmp_path / "c" / "run", JOINT_STATES_TOPIC)] != [
        raw for _, raw in raw_a
    ]


def test_master_topics_round_trip(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    n = 40
    T = np.tile(np.eye(4), (n, 1, 1))
    T[:, :3, :3] = Rotation.random(n, random_state=4).as_matrix()
    T[:, :3, 3] = rng.uniform(-0.08, 0.08, (n, 3))
    buttons = rng.integers(0, 2, (n, 2)).astype(bool)
    stamps = T0_NS + DT_NS * np.arange(n)
    with BagWriter(tmp_path / "run", NAMES) as bag:
        for t, Tk, (coupled, gripper) in zip(stamps, T, buttons, strict=True):
            bag.write_joint_state(int(t), np.zeros(len(NAMES)))
            bag.write_master(int(t), Tk, coupled, gripper)
    path = tmp_path / "run"
    assert _topics(path) == sorted([JOINT_STATES_TOPIC, MASTER_POSE_TOPIC, MASTER_BUTTONS_TOPIC])
    poses = _messages(path, MASTER_POSE_TOPIC)
    joys = _messages(path, MASTER_BUTTONS_TOPIC)
    assert [t for t, _, _ in poses] == [t for t, _, _ in joys] == stamps.tolist()
    for (_, _, pose), Tk in zip(poses, T, strict=True):
        assert pose.header.frame_id == MASTER_FRAME
        o, p = pose.pose.orientation, pose.pose.position
        R = Rotation.from_quat([o.x, o.y, o.z, o.w]).as_matrix()
        np.testing.assert_allclose(R, Tk[:3, :3], rtol=0, atol=1e-12)
        np.testing.assert_allclose([p.x, p.y, p.z], Tk[:3, 3], rtol=0, atol=1e-12)
    got = np.stack([joy.buttons for _, _, joy in joys])
    assert got.dtype == np.int32
    np.testing.assert_array_equal(got, buttons.astype(np.int32))
    assert all(joy.axes.size == 0 for _, _, joy in joys)


def test_every_message_is_the_bytes_rosbags_serialises(tmp_path: Path) -> None:
    """The writer patches stamps and values into CDR bytes laid out once by rosbags: each
    message read back, deserialised and serialised again by rosbags gives its bytes
    (joint states with and without velocity and effort, master pose and buttons, poses
    in another frame), over stamps that carry into the seconds and the sign of zero."""
    rng = np.random.default_rng(11)
    n, j = 30, len(NAMES)
    stamps = T0_NS + rng.integers(0, 3_000_000_000, n).cumsum()
    T = np.tile(np.eye(4), (n, 1, 1))
    T[:, :3, :3] = Rotation.random(n, random_state=12).as_matrix()
    T[:, :3, 3] = rng.uniform(-1.0, 1.0, (n, 3))
    q = rng.uniform(-3.0, 3.0, (n, j))
    q[0] = -0.0
    with BagWriter(tmp_path / "run", NAMES) as bag:
        for k, t in enumerate(stamps.tolist()):
            velocity = rng.normal(size=j) if k % 2 else None
            effort = rng.normal(size=j) if k % 3 else None
            bag.write_joint_state(t, q[k], velocity, effort)
        bag.write_master_many(stamps, T, rng.integers(0, 2, n), rng.integers(0, 2, n))
        bag.write_poses("/truth/tcp_pose", "base_footprint", stamps, T)
    store = get_typestore(Stores.ROS2_HUMBLE)
    types = {
        JOINT_STATES_TOPIC: "sensor_msgs/msg/JointState",
        MASTER_POSE_TOPIC: "geometry_msgs/msg/PoseStamped",
        MASTER_BUTTONS_TOPIC: "sensor_msgs/msg/Joy",
        "/truth/tcp_pose": "geometry_msgs/msg/PoseStamped",
    }
    for topic, msgtype in types.items():
        msgs = _messages(tmp_path / "run", topic)
        assert len(msgs) == n
        for _, raw, msg in msgs:
            assert bytes(store.serialize_cdr(msg, msgtype)) == raw
    first = _messages(tmp_path / "run", JOINT_STATES_TOPIC)[0][2]
    assert np.signbit(first.position).all()


def test_joint_state_batch_equals_single_messages(tmp_path: Path) -> None:
    stamps, q, dq = _stream(5, seconds=1.0)
    with BagWriter(tmp_path / "one" / "run", NAMES) as bag:
        for t, qk, dqk in zip(stamps.tolist(), q, dq, strict=True):
            bag.write_joint_state(t, qk, velocity=dqk)
    with BagWriter(tmp_path / "many" / "run", NAMES) as bag:
        bag.write_joint_states(stamps[:20], q[:20], dq[:20])
        bag.write_joint_states(stamps[20:], q[20:], dq[20:])
    one = _messages(tmp_path / "one" / "run", JOINT_STATES_TOPIC)
    many = _messages(tmp_path / "many" / "run", JOINT_STATES_TOPIC)
    assert len(many) == 50
    assert [(t, raw) for t, raw, _ in one] == [(t, raw) for t, raw, _ in many]


def test_a_batch_keeps_the_messages_before_a_bad_position(tmp_path: Path) -> None:
    stamps, q, _ = _stream(6, seconds=0.2)
    q[6, 2] = np.inf
    with BagWriter(tmp_path / "run", NAMES) as bag:
        with pytest.raises(InvalidSetting, match=f"{NAMES[2]} at stamp {stamps[6]} ns is inf"):
            bag.write_joint_states(stamps, q)
        with pytest.raises(InvalidSetting, match=r"\(10,\) per message, got \(9, 10\)"):
            bag.write_joint_states(stamps, q[:9])
    msgs = _messages(tmp_path / "run", JOINT_STATES_TOPIC)
    assert [t for t, _, _ in msgs] == stamps[:6].tolist()
    np.testing.assert_array_equal(np.stack([m.position for _, _, m in msgs]), q[:6])


def test_master_batch_equals_single_samples(tmp_path: Path) -> None:
    n = 25
    T = np.tile(np.eye(4), (n, 1, 1))
    T[:, :3, :3] = Rotation.random(n, random_state=9).as_matrix()
    T[:, :3, 3] = np.random.default_rng(9).uniform(-0.08, 0.08, (n, 3))
    stamps = T0_NS + 1_000_000 * np.arange(n)
    coupled, gripper = np.arange(n) % 2 == 0, np.arange(n) % 3 == 0
    with BagWriter(tmp_path / "one" / "run", NAMES) as bag:
        for k in range(n):
            bag.write_master(int(stamps[k]), T[k], bool(coupled[k]), bool(gripper[k]))
    with BagWriter(tmp_path / "many" / "run", NAMES) as bag:
        bag.write_master_many(stamps[:10], T[:10], coupled[:10], gripper[:10])
        bag.write_master_many(stamps[10:], T[10:], coupled[10:], gripper[10:])
    for topic in (MASTER_POSE_TOPIC, MASTER_BUTTONS_TOPIC):
        one = [(t, raw) for t, raw, _ in _messages(tmp_path / "one" / "run", topic)]
        many = [(t, raw) for t, raw, _ in _messages(tmp_path / "many" / "run", topic)]
        assert len(one) == n
        assert one == many


@pytest.mark.parametrize("error", [RuntimeError, KeyboardInterrupt, Terminated])
def test_interrupted_recording_is_kept(tmp_path: Path, error: type[BaseException]) -> None:
    path = tmp_path / "run"
    stamps, q, _ = _stream(seed=5)
    with pytest.raises(error), BagWriter(path, NAMES) as bag:
        for k in range(123):
            bag.write_joint_state(int(stamps[k]), q[k])
        bag.write_master(int(stamps[0]), np.eye(4), True, False)
        assert not path.exists()  # only the partial folder, until closed
        assert (tmp_path / "run.partial" / "run").is_dir()
        raise error("operator stopped the recording")
    assert bag.closed
    # An interrupt moves the closed bag onto its path; another error leaves it
    # closed in the partial folder.
    kept = path if issubclass(error, KeyboardInterrupt) else tmp_path / "run.partial" / "run"
    assert [p.relative_to(tmp_path) for p in tmp_path.glob("run*")] == [
        kept.relative_to(tmp_path).parts[0]
    ] or sorted(p.name for p in tmp_path.iterdir()) == [kept.relative_to(tmp_path).parts[0]]
    rec = load_recording([kept])
    assert len(rec) == 123
    np.testing.assert_array_equal(rec.positions, q[:123])
    np.testing.assert_array_equal(rec.stamps, stamps[:123])
    assert len(_messages(kept, MASTER_BUTTONS_TOPIC)) == 1


def test_an_existing_path_is_refused_unless_claimed(tmp_path: Path) -> None:
    path = tmp_path / "run"
    _write(path, seed=1)
    before = {p: p.read_bytes() for p in path.iterdir()}
    with pytest.raises(OutputExists, match="run: exists"):
        BagWriter(path, NAMES)
    assert {p: p.read_bytes() for p in path.iterdir()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_a_claimed_bag_is_replaced_on_close(tmp_path: Path) -> None:
    path = tmp_path / "run"
    _write(path, seed=1)
    with claimed([(path, RECORDING)], overwrite=True), BagWriter(path, NAMES) as bag:
        bag.write_joint_state(T0_NS, np.full(len(NAMES), 0.5))
        assert len(load_recording([path])) == 500  # the old bag stays until closed
    rec = load_recording([path])
    assert len(rec) == 1
    np.testing.assert_array_equal(rec.positions, np.full((1, len(NAMES)), 0.5))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_a_second_writer_to_one_path_is_refused(tmp_path: Path) -> None:
    with BagWriter(tmp_path / "run", NAMES) as bag:
        bag.write_joint_state(T0_NS, np.ones(len(NAMES)))
        with pytest.raises(OutputExists, match=r"run.partial: a partial recording"):
            BagWriter(tmp_path / "run", NAMES)
    assert len(load_recording([tmp_path / "run"])) == 1


def test_samples_are_committed_every_chunk(tmp_path: Path) -> None:
    """While the bag is open, the partial folder holds every chunk committed so far."""
    stamps, q, _ = _stream(seed=3)
    with BagWriter(tmp_path / "run", NAMES, chunk_s=1.0) as bag:
        for k in range(170):  # 3.4 s at 50 Hz: chunks [0, 1), [1, 2), [2, 3) s committed
            bag.write_joint_state(int(stamps[k]), q[k])
        bags = readable_bags(tmp_path / "run.partial", tmp_path / "scratch")
        committed = load_recording([copy for copy, _ in bags])
    assert [original for _, original in bags] == [tmp_path / "run.partial" / "run"]
    assert len(committed) == 150
    np.testing.assert_array_equal(committed.positions, q[:150])
    assert len(load_recording([tmp_path / "run"])) == 170


def test_close_is_idempotent_and_final(tmp_path: Path) -> None:
    bag = BagWriter(tmp_path / "run", NAMES)
    bag.write_joint_state(T0_NS, np.ones(len(NAMES)))
    bag.close()
    bag.close()
    with pytest.raises(ItcmError, match="closed"):
        bag.write_joint_state(T0_NS + DT_NS, np.ones(len(NAMES)))
    assert len(load_recording([tmp_path / "run"])) == 1


def test_bad_arguments_are_clear_errors(tmp_path: Path) -> None:
    with pytest.raises(InvalidSetting, match="storage"):
        BagWriter(tmp_path / "a", NAMES, storage="rosbag1")
    with pytest.raises(InvalidSetting, match="unique"):
        BagWriter(tmp_path / "b", ["x", "x"])
    with BagWriter(tmp_path / "run", NAMES) as bag:
        with pytest.raises(InvalidSetting, match=r"\(10,\)"):
            bag.write_joint_state(T0_NS, np.zeros(3))
        q = np.zeros(len(NAMES))
        q[3] = np.nan
        with pytest.raises(InvalidSetting, match=f"{NAMES[3]} at stamp {T0_NS} ns is nan"):
            bag.write_joint_state(T0_NS, q)
        with pytest.raises(InvalidSetting, match="stamp_ns"):
            bag.write_joint_state(-1, np.zeros(len(NAMES)))
        with pytest.raises(InvalidSetting, match="stamp_ns"):
            bag.write_joint_state(1.5, np.zeros(len(NAMES)))
        with pytest.raises(InvalidSetting, match="velocity"):
            bag.write_joint_state(T0_NS, np.zeros(len(NAMES)), velocity=np.zeros(2))
        sheared = np.eye(4)
        sheared[0, 1] = 0.1
        with pytest.raises(InvalidSetting, match=f"at stamp {T0_NS} ns is not a finite rigid"):
            bag.write_master(T0_NS, sheared, True, True)
        with pytest.raises(InvalidSetting, match="not a finite rigid pose"):
            bag.write_master(T0_NS, np.diag([1.0, 1.0, -1.0, 1.0]), True, True)
        poses = np.tile(np.eye(4), (3, 1, 1))
        poses[2, 0, 3] = np.nan
        stamps = [T0_NS, T0_NS + 1, T0_NS + 2]
        with pytest.raises(InvalidSetting, match=f"at stamp {T0_NS + 2} ns is not a finite rigid"):
            bag.write_master_many(stamps, poses, [True] * 3, [False] * 3)
        with pytest.raises(InvalidSetting, match=r"\(3, 4, 4\) poses and \(3,\) buttons"):
            bag.write_master_many(stamps, poses[:2], [True] * 3, [False] * 3)
    assert _topics(tmp_path / "run") == [JOINT_STATES_TOPIC]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_pose_topics_round_trip_and_refuse_bad_poses(tmp_path: Path) -> None:
    n = 12
    T = np.tile(np.eye(4), (n, 1, 1))
    T[:, :3, :3] = Rotation.random(n, random_state=5).as_matrix()
    T[:, :3, 3] = np.random.default_rng(6).uniform(-1.0, 1.0, (n, 3))
    stamps = T0_NS + DT_NS * np.arange(n)
    with BagWriter(tmp_path / "run", NAMES) as bag:
        bag.write_joint_state(int(stamps[0]), np.zeros(len(NAMES)))
        bag.write_poses("/truth/tcp_pose", "base_footprint", stamps[:5], T[:5])
        bag.write_poses("/truth/tcp_pose", "base_footprint", stamps[5:], T[5:])
        bad = T[:1].copy()
        bad[0, 0, 0] = 2.0
        with pytest.raises(InvalidSetting, match="/truth/x at stamp"):
            bag.write_poses("/truth/x", "base_footprint", stamps[:1], bad)
        with pytest.raises(InvalidSetting, match="own method"):
            bag.write_poses(MASTER_POSE_TOPIC, MASTER_FRAME, stamps[:1], T[:1])
    poses = _messages(tmp_path / "run", "/truth/tcp_pose")
    assert [t for t, _, _ in poses] == stamps.tolist()
    for (_, _, pose), Tk in zip(poses, T, strict=True):
        assert pose.header.frame_id == "base_footprint"
        o, p = pose.pose.orientation, pose.pose.position
        R = Rotation.from_quat([o.x, o.y, o.z, o.w]).as_matrix()
        np.testing.assert_allclose(R, Tk[:3, :3], rtol=0, atol=1e-12)
        np.testing.assert_allclose([p.x, p.y, p.z], Tk[:3, 3], rtol=0, atol=1e-12)


def test_messages_inserted_at_once_give_the_bytes_of_rosbags_own_writes(tmp_path: Path) -> None:
    """With sqlite3 the messages are held until their chunk's commit, packed then (the
    chunk's poses in one quaternion conversion) and go into rosbags' table by
    multi-row INSERTs (several of 128 rows per chunk here, and a shorter one), its
    counts and time range updated alongside; the bag (database and metadata.yaml,
    chunk commits included) is the one `Writer.write` per message, each call's poses
    converted on their own, gives: for joint states with their poses, master samples
    and a pose topic, over several chunks, with rotations that scipy takes as they
    are and ones it orthogonalises (1e-9 off)."""
    stamps, q, dq = _stream(12, seconds=6.0)
    n = len(stamps)
    rng = np.random.default_rng(14)
    T = np.tile(np.eye(4), (n, 1, 1))
    T[:, :3, :3] = Rotation.random(n, random_state=13).as_matrix()
    T[::2, :3, :3] += rng.uniform(-1e-9, 1e-9, (len(T[::2]), 3, 3))
    T[:, :3, 3] = rng.uniform(-1.0, 1.0, (n, 3))
    buttons = np.arange(n) % 2 == 0
    for name, per_message in (("many", False), ("one", True)):
        with BagWriter(tmp_path / name / "run", NAMES, chunk_s=1.5) as bag:
            if per_message:
                bag._cursor = None  # each message through rosbags' Writer.write
            for k in range(0, n, 25):
                window = slice(k, k + 25)
                poses = [("/truth/tcp_pose", "base_footprint", T[window])]
                bag.write_joint_states(stamps[window], q[window], dq[window], poses=poses)
                bag.write_master_many(stamps[window], T[window], buttons[window], ~buttons[window])
            bag.write_poses("/truth/cup_pose", "base_footprint", stamps[-3:] + 1, T[-3:])
    many, one = tmp_path / "many" / "run", tmp_path / "one" / "run"
    assert sorted(f.name for f in many.iterdir()) == ["metadata.yaml", "run.db3"]
    for f in sorted(many.iterdir()):
        assert f.read_bytes() == (one / f.name).read_bytes(), f.name
    assert len(_messages(many, "/truth/tcp_pose")) == len(_messages(many, MASTER_POSE_TOPIC)) == n
    assert "message_count: 3" in (many / "metadata.yaml").read_text()


def test_held_messages_keep_the_values_of_their_call(tmp_path: Path) -> None:
    """Messages are packed at the chunk's commit; arrays the caller changes after its
    call (a reused buffer) do not change what was written."""
    stamps, q, _ = _stream(15, seconds=0.2)
    buffer_q, buffer_T = q[:1].copy(), np.eye(4)[None].copy()
    with BagWriter(tmp_path / "run", NAMES) as bag:
        for k, t in enumerate(stamps.tolist()):
            buffer_q[:], buffer_T[0, :3, 3] = q[k], k
            bag.write_joint_states([t], buffer_q, poses=[("/truth/tcp_pose", "world", buffer_T)])
            bag.write_master_many([t], buffer_T, [True], [False])
            bag.write_poses("/truth/cup_pose", "world", [t], buffer_T)
    np.testing.assert_array_equal(load_recording([tmp_path / "run"]).positions, q)
    for topic in ("/truth/tcp_pose", "/truth/cup_pose", MASTER_POSE_TOPIC):
        xs = [m.pose.position.x for _, _, m in _messages(tmp_path / "run", topic)]
        assert xs == list(range(len(stamps))), topic


def test_the_poses_of_joint_states_are_checked_topic_by_topic(tmp_path: Path) -> None:
    """The poses of all topics of a `write_joint_states` are checked at once; a fault
    is named as `write_poses` names it, the first topic's before the second's, and
    nothing is written."""
    stamps, q, _ = _stream(16, seconds=0.1)
    good = np.tile(np.eye(4), (len(stamps), 1, 1))
    tilted = good.copy()
    tilted[3, 0, 0] = 1.1
    cases = [
        ([("/a", "w", good), ("/b", "w", tilted)], f"/b at stamp {stamps[3]} ns"),
        ([("/a", "w", good[:2]), ("/b", "w", tilted)], r"/a: expected \(5, 4, 4\)"),
        ([("/a", "w", tilted), ("/b", "w", good[:2])], f"/a at stamp {stamps[3]} ns"),
        ([("/a", "w", good), (MASTER_POSE_TOPIC, "w", good)], "own method"),
    ]
    with BagWriter(tmp_path / "run", NAMES) as bag:
        for poses, error in cases:
            with pytest.raises(InvalidSetting, match=error):
                bag.write_joint_states(stamps, q, poses=poses)
        bag.write_joint_states(stamps, q, poses=[("/a", "w", good), ("/b", "w", good)])
    assert len(_messages(tmp_path / "run", JOINT_STATES_TOPIC)) == len(stamps)
    assert len(_messages(tmp_path / "run", "/b")) == len(stamps)
