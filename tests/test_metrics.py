"""Metrics on analytic signals, the published SPARC/LDLJ example, and a bag end to end."""

from __future__ import annotations

import math

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Writer
from rosbags.typesys import Stores, get_typestore
from scipy.spatial.transform import Rotation

from itcm.bags import BagWriter
from itcm.errors import InvalidRecording, InvalidSetting
from itcm.metrics import (
    MasterSignals,
    MetricSettings,
    _rosbags_master,
    _sqlite_master,
    bag_metrics,
    cumulative_steering_angle,
    cumulative_steering_translation,
    filter_resample,
    ldlj,
    read_master,
    sparc,
    speed_profile,
    trial_metrics,
)
from itcm.robot import ARM_JOINTS, LIFT_JOINT
from tests.trial_bags import T0_NS, trial_bag

RATE = 1000.0  # the master's rate [Hz]


def _master(t: np.ndarray, p: np.ndarray, rpy: np.ndarray | None = None) -> MasterSignals:
    n = t.shape[0]
    return MasterSignals(
        t=t,
        position=p,
        rpy=np.zeros((n, 3)) if rpy is None else rpy,
        coupled=np.ones(n, bool),
        gripper=np.zeros(n, bool),
        t0_ns=0,
    )


def _filtered(master: MasterSignals) -> np.ndarray:
    s = MetricSettings()
    return filter_resample(master.t, np.column_stack([master.position, master.rpy]), s)


def test_a_pen_once_round_a_circle_gives_cst_two_pi_r():
    """A minimum-jerk angle profile from 0 to 2π over 4 s at 1 kHz, radius 0.05 m."""
    r, duration = 0.05, 4.0
    t = np.arange(0, duration + 1e-9, 1 / RATE)
    tau = t / duration
    phi = 2 * math.pi * (10 * tau**3 - 15 * tau**4 + 6 * tau**5)
    p = np.column_stack([r * np.cos(phi), r * np.sin(phi), np.full_like(t, 0.1)])
    x = _filtered(_master(t, p))
    assert x.shape == (201, 6)  # 4 s at 50 Hz, both ends included
    assert cumulative_steering_translation(x[:, :3]) == pytest.approx(2 * math.pi * r, rel=1e-3)


def test_a_yaw_swing_gives_csa_two_a_n():
    """yaw(t) = a·(1 − cos(2π t / T)) / 2: each period goes 0 → a → 0 once.

    Amplitude a = the swing's peak-to-trough excursion; n = the number of periods
    (back and forth); the angle travelled is a out and a back per period: 2an.
    """
    a, n, period = 0.6, 5, 1.2
    t = np.arange(0, n * period + 1e-9, 1 / RATE)
    yaw = a * (1 - np.cos(2 * math.pi * t / period)) / 2
    rpy = np.column_stack([np.zeros_like(t), np.zeros_like(t), yaw])
    q = Rotation.from_euler("xyz", rpy).as_quat()  # as a bag would hold it
    rpy_back = np.unwrap(Rotation.from_quat(q).as_euler("xyz"), axis=0)
    x = _filtered(_master(t, np.zeros((t.size, 3)), rpy_back))
    assert cumulative_steering_angle(x[:, 3:]) == pytest.approx(2 * a * n, rel=1e-3)


def test_csa_takes_absolute_values_not_the_net_change():
    rpy = np.array([[0, 0, 0], [0.1, -0.2, 0.3], [0, 0, 0]])
    assert cumulative_steering_angle(rpy) == pytest.approx(1.2)


def test_sparc_and_ldlj_equal_the_reference_implementations_published_example():
    """siva82kb/smoothness (Balasubramanian's reference implementation), smoothness.py,
    the docstring examples of `spectral_arclength` and `log_dimensionless_jerk`:
    t = arange(−1, 1, 0.01), speed = exp(−5t²), fs = 100 Hz → SPARC −1.41403126171,
    LDLJ −5.81635741476."""
    t = np.arange(-1, 1, 0.01)
    v = np.exp(-5 * t**2)
    assert sparc(v, 100.0) == pytest.approx(-1.41403126171, abs=1e-4)
    assert ldlj(v, 100.0) == pytest.approx(-5.81635741476, abs=1e-4)


def test_sparc_is_scale_free_and_a_minimum_jerk_profile_is_near_its_smooth_bound():
    t = np.arange(0, 1.0, 0.01)
    v = 30 * t**2 * (1 - t) ** 2  # minimum-jerk speed profile over D = 1 s
    assert sparc(v, 100.0) == pytest.approx(sparc(7.0 * v, 100.0), abs=1e-12)
    assert -1.8 < sparc(v, 100.0) < -1.4  # a single smooth bump


def test_tremor_gives_a_more_negative_sparc_and_ldlj():
    """A 2 s, 0.2 m minimum-jerk reach, then the same with a 4 Hz, 2 mm tremor along it
    (physiological tremor lies at 4–12 Hz; SPARC's band ends at 10 Hz)."""
    duration = 2.0
    t = np.arange(0, duration + 1e-9, 1 / RATE)
    tau = t / duration
    s = 0.2 * (10 * tau**3 - 15 * tau**4 + 6 * tau**5)
    smooth = np.column_stack([s, np.zeros_like(t), np.zeros_like(t)])
    shaky = smooth + 0.002 * np.column_stack(
        [np.sin(2 * math.pi * 4 * t), np.zeros_like(t), np.zeros_like(t)]
    )
    v_smooth = speed_profile(_filtered(_master(t, smooth))[:, :3], 50.0)
    v_shaky = speed_profile(_filtered(_master(t, shaky))[:, :3], 50.0)
    assert sparc(v_shaky, 50.0) < sparc(v_smooth, 50.0) - 0.5
    assert ldlj(v_shaky, 50.0) < ldlj(v_smooth, 50.0)


def test_the_filter_is_zero_phase_and_removes_what_is_above_its_cut_off():
    t = np.arange(0, 4 + 1e-9, 1 / RATE)
    slow, fast = np.sin(2 * math.pi * 1.0 * t), 0.5 * np.sin(2 * math.pi * 200.0 * t)
    out = filter_resample(t, (slow + fast)[:, None], MetricSettings())[:, 0]
    t50 = np.arange(out.size) / 50.0
    inner = slice(10, -10)  # away from the ends' padding
    assert np.abs(out - np.sin(2 * math.pi * t50))[inner].max() < 2e-3  # no lag, no 200 Hz


def test_sparc_refuses_a_pen_at_rest_and_a_signal_without_a_low_band():
    with pytest.raises(InvalidSetting, match="non-zero"):
        sparc(np.zeros(50), 50.0)
    t = np.arange(0, 2, 0.02)
    with pytest.raises(InvalidSetting, match="no frequency"):
        sparc(np.sin(2 * math.pi * 20 * t), 50.0)  # zero mean, all of it at 20 Hz


def test_buttons_sampled_apart_from_the_pose_hold_their_last_value(tmp_path):
    """Poses at 1 kHz, buttons at 10 Hz (a robot's bag may do that): each pose takes
    the buttons last sent, at or before its stamp."""
    store = get_typestore(Stores.ROS2_HUMBLE)
    types = store.types
    t = np.arange(0, 1, 1 / RATE)

    def header(k: int) -> object:
        ns = T0_NS + k * 1_000_000
        time = types["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)
        return types["std_msgs/msg/Header"](stamp=time, frame_id="")

    with Writer(tmp_path / "b", version=Writer.VERSION_LATEST) as w:
        pose_c = w.add_connection("/master/pose", "geometry_msgs/msg/PoseStamped", typestore=store)
        joy_c = w.add_connection("/master/buttons", "sensor_msgs/msg/Joy", typestore=store)
        for k in range(t.size):
            ns = T0_NS + k * 1_000_000
            if k % 100 == 37:  # buttons between pose samples' stamps: at 37 ms, 137 ms, ...
                joy = types["sensor_msgs/msg/Joy"](
                    header=header(k),
                    axes=np.zeros(0, np.float32),
                    buttons=np.array([k >= 300, k >= 600], np.int32),
                )
                w.write(joy_c, ns, store.serialize_cdr(joy, "sensor_msgs/msg/Joy"))
            pose = types["geometry_msgs/msg/PoseStamped"](
                header=header(k),
                pose=types["geometry_msgs/msg/Pose"](
                    position=types["geometry_msgs/msg/Point"](x=t[k], y=0.0, z=0.0),
                    orientation=types["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
                ),
            )
            w.write(pose_c, ns, store.serialize_cdr(pose, "geometry_msgs/msg/PoseStamped"))
    m = read_master(tmp_path / "b")
    assert m.t.size == 1000 and m.t0_ns == T0_NS
    np.testing.assert_allclose(m.position[:, 0], t)
    k = np.arange(1000)
    last_sent = np.maximum(k - (k - 37) % 100, 37)  # before 37 ms: the first message
    np.testing.assert_array_equal(m.coupled, last_sent >= 300)
    np.testing.assert_array_equal(m.gripper, last_sent >= 600)


def test_a_trial_bag_gives_its_tct_segments_and_gripper_actions(tmp_path, kin):
    place = trial_bag(tmp_path / "trial", kin)
    m = bag_metrics(tmp_path / "trial", place, kinematics=kin)
    assert m.failure == ""
    assert m.tct == pytest.approx(6.0, abs=1e-6)
    assert m.approach_s == pytest.approx(1.0, abs=1e-6)
    assert m.transfer_s == pytest.approx(1.5, abs=1e-6)
    assert m.retreat_s == pytest.approx(3.5, abs=1e-6)
    assert m.approach_s + m.transfer_s + m.retreat_s == pytest.approx(m.tct)
    assert m.gripper_actions == 2
    # 6 s of the 8 s circle of radius 0.05 m; yaw 0.3·sin(φ), φ from 22.5° up to its
    # peak at 90°, down to its trough at 270°, up again to 292.5°
    assert m.cst == pytest.approx(0.05 * 2 * math.pi * 6 / 8, rel=2e-3)
    phi0, phi1 = 2 * math.pi * 0.5 / 8, 2 * math.pi * 6.5 / 8
    expected_csa = 0.3 * ((1 - math.sin(phi0)) + 2 + (1 + math.sin(phi1)))
    assert m.csa == pytest.approx(expected_csa, rel=2e-3)
    assert m.sal < 0 and m.ldlj < 0


def test_a_bag_without_place_has_no_tct_and_one_without_release_says_so(tmp_path, kin):
    trial_bag(tmp_path / "trial", kin)
    m = bag_metrics(tmp_path / "trial")
    assert m.tct is None and m.retreat_s is None and m.failure == ""
    assert m.approach_s == pytest.approx(1.0, abs=1e-6)
    master = read_master(tmp_path / "trial")
    held = MasterSignals(**{**master.__dict__, "gripper": master.t >= 1.5})
    assert trial_metrics(held).failure == "never opened"
    loose = MasterSignals(**{**master.__dict__, "coupled": np.zeros_like(master.coupled)})
    assert trial_metrics(loose).failure == "never coupled"


def test_bad_bags_are_clear_errors(tmp_path):
    with pytest.raises(InvalidRecording, match="not found"):
        read_master(tmp_path / "nothing")
    with BagWriter(tmp_path / "joints", (LIFT_JOINT, *ARM_JOINTS)) as bag:
        bag.write_joint_state(T0_NS, np.zeros(8))
    with pytest.raises(InvalidRecording, match="/master/pose"):
        read_master(tmp_path / "joints")
    (tmp_path / "junk").mkdir()
    (tmp_path / "junk" / "metadata.yaml").write_text("not: a bag")
    with pytest.raises(InvalidRecording, match="not a readable bag"):
        read_master(tmp_path / "junk")


@pytest.mark.parametrize("odd_frame", [None, 57])
def test_the_master_topics_read_in_bulk_equal_rosbags_message_by_message(tmp_path, odd_frame):
    """read_master's numpy view of the CDR bytes against rosbags' own deserialisation of
    every message; a message of another layout (a longer frame id) is read one by one."""
    store = get_typestore(Stores.ROS2_HUMBLE)
    types = store.types
    rng = np.random.default_rng(3)
    n = 200
    xyz, quat = rng.normal(size=(n, 3)), Rotation.random(n, random_state=4).as_quat()
    pressed = rng.integers(0, 2, (n, 2)).astype(np.int32)
    with Writer(tmp_path / "b", version=Writer.VERSION_LATEST) as w:
        pose_c = w.add_connection("/master/pose", "geometry_msgs/msg/PoseStamped", typestore=store)
        joy_c = w.add_connection("/master/buttons", "sensor_msgs/msg/Joy", typestore=store)
        for k in range(n):
            ns = T0_NS + k * 1_000_000
            frame = "a_longer_frame_id" if k == odd_frame else "master_base"
            stamp = types["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)
            head = types["std_msgs/msg/Header"](stamp=stamp, frame_id=frame)
            pose = types["geometry_msgs/msg/PoseStamped"](
                header=head,
                pose=types["geometry_msgs/msg/Pose"](
                    position=types["geometry_msgs/msg/Point"](*xyz[k]),
                    orientation=types["geometry_msgs/msg/Quaternion"](*quat[k]),
                ),
            )
            joy = types["sensor_msgs/msg/Joy"](
                header=head, axes=np.zeros(0, np.float32), buttons=pressed[k]
            )
            w.write(pose_c, ns, store.serialize_cdr(pose, "geometry_msgs/msg/PoseStamped"))
            w.write(joy_c, ns, store.serialize_cdr(joy, "sensor_msgs/msg/Joy"))
    with AnyReader([tmp_path / "b"], default_typestore=store) as reader:
        msgs = [(c.topic, reader.deserialize(raw, c.msgtype)) for c, _, raw in reader.messages()]
    poses = [m.pose for topic, m in msgs if topic == "/master/pose"]
    joys = [m.buttons for topic, m in msgs if topic == "/master/buttons"]
    m = read_master(tmp_path / "b")
    want_xyz = np.array([[p.position.x, p.position.y, p.position.z] for p in poses])
    want_q = np.array(
        [[p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w] for p in poses]
    )
    np.testing.assert_array_equal(m.position, want_xyz)
    np.testing.assert_array_equal(m.position, xyz)
    np.testing.assert_array_equal(
        m.rpy, np.unwrap(Rotation.from_quat(want_q).as_euler("xyz"), axis=0)
    )
    np.testing.assert_array_equal(np.column_stack([m.coupled, m.gripper]), np.array(joys, bool))
    np.testing.assert_array_equal(m.t, np.arange(n) / 1000)


def _same_topics(a: tuple, b: tuple) -> bool:
    """Two `(stamps, values)` pairs per topic equal bit for bit, dtypes and shapes too."""
    return all(
        x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes()
        for topic_a, topic_b in zip(a, b, strict=True)
        for x, y in zip(topic_a, topic_b, strict=True)
    )


@pytest.mark.parametrize("odd_frame", [None, 57])
def test_the_master_topics_read_with_sqlite3_equal_rosbags_reader(tmp_path, kin, odd_frame):
    """`_sqlite_master` (rows selected with sqlite3) against `_rosbags_master` (rosbags'
    reader): bit-identical stamps and values for a trial's bag; and for a bag whose
    log times are out of order, tie, and stand in for zero header stamps, with a
    message of another layout (read one by one) or none."""
    trial_bag(tmp_path / "trial", kin)
    fast = _sqlite_master(tmp_path / "trial")
    assert fast is not None and _same_topics(fast, _rosbags_master(tmp_path / "trial"))
    store = get_typestore(Stores.ROS2_HUMBLE)
    types = store.types
    rng = np.random.default_rng(8)
    n = 60
    log_ns = T0_NS + 1_000_000 * rng.integers(0, 20, n)  # unsorted, many ties
    quat = Rotation.random(n, random_state=8).as_quat()
    with Writer(tmp_path / "b", version=Writer.VERSION_LATEST) as w:
        pose_c = w.add_connection("/master/pose", "geometry_msgs/msg/PoseStamped", typestore=store)
        joy_c = w.add_connection("/master/buttons", "sensor_msgs/msg/Joy", typestore=store)
        for k in range(n):
            ns = 0 if k % 7 == 3 else T0_NS + 1_000_000 * k  # zero: the log time counts
            stamp = types["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)
            frame = "a_longer_frame_id" if k == odd_frame else "master_base"
            head = types["std_msgs/msg/Header"](stamp=stamp, frame_id=frame)
            pose = types["geometry_msgs/msg/PoseStamped"](
                header=head,
                pose=types["geometry_msgs/msg/Pose"](
                    position=types["geometry_msgs/msg/Point"](*rng.normal(size=3)),
                    orientation=types["geometry_msgs/msg/Quaternion"](*quat[k]),
                ),
            )
            buttons = rng.integers(0, 2, 2).astype(np.int32)
            joy = types["sensor_msgs/msg/Joy"](
                header=head, axes=np.zeros(0, np.float32), buttons=buttons
            )
            w.write(pose_c, int(log_ns[k]), store.serialize_cdr(pose, pose_c.msgtype))
            w.write(joy_c, int(log_ns[k]), store.serialize_cdr(joy, joy_c.msgtype))
    fast = _sqlite_master(tmp_path / "b")
    assert fast is not None and _same_topics(fast, _rosbags_master(tmp_path / "b"))


def test_bags_sqlite3_does_not_take_are_read_by_rosbags(tmp_path):
    """An mcap bag, a master topic of another type: `_sqlite_master` declines, and
    `read_master` reads the first through rosbags and names the second's fault."""
    n = 40
    T = np.tile(np.eye(4), (n, 1, 1))
    T[:, :3, 3] = np.linspace(0, 0.1, n)[:, None]
    stamps = T0_NS + 1_000_000 * np.arange(n)
    on = np.ones(n, bool)
    for storage in ("sqlite3", "mcap"):
        with BagWriter(tmp_path / storage, (LIFT_JOINT,), storage=storage) as bag:
            bag.write_master_many(stamps, T, on, ~on)
    assert _sqlite_master(tmp_path / "mcap") is None
    assert _same_topics(
        _rosbags_master(tmp_path / "mcap"), _sqlite_master(tmp_path / "sqlite3") or ()
    )
    np.testing.assert_array_equal(read_master(tmp_path / "mcap").position, T[:, :3, 3])
    store = get_typestore(Stores.ROS2_HUMBLE)
    with Writer(tmp_path / "odd", version=Writer.VERSION_LATEST) as w:
        w.add_connection("/master/pose", "geometry_msgs/msg/PoseStamped", typestore=store)
        w.add_connection("/master/buttons", "std_msgs/msg/String", typestore=store)
    assert _sqlite_master(tmp_path / "odd") is None
    with pytest.raises(InvalidRecording, match="master poses"):
        read_master(tmp_path / "odd")
