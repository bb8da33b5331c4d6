"""The thesis' performance and effort metrics of one trial, from a bag (SPEC.md §6).

MuJoCo-free, so they run on a real robot's bags as on ours. A trial's bag holds

- `/master/pose` (`geometry_msgs/PoseStamped`): the pen in `master_base` [m],
- `/master/buttons` (`sensor_msgs/Joy`): `buttons` = [coupled, gripper] (0/1; the
  gripper closes while its button is held),
- `/joint_states` (`sensor_msgs/JointState`): lift and arm joints of the slave, from
  which `itcm.robot` gives the TCP in `base_footprint`,

see `itcm.bags`. The master signals (~1 kHz) are put on a uniform grid at their own
mean rate, low-passed by a zero-phase 2nd-order Butterworth filter at 50 Hz
(`scipy.signal.sosfiltfilt`) and resampled to 50 Hz (the thesis' processing); the
metrics are taken over the trial, from coupling to its end, clutched moves included
(they are steering effort too).

The trial ends when, after the last release of the cup, the TCP is first 0.30 m
from the place position (given in `base_footprint`). Segments: approach (coupling →
first close), transfer (→ the first open after it), retreat (→ the end); their sum
is the task completion time. Without a place position there is no end: tct and
retreat are None and the metrics run to the last sample.
"""

from __future__ import annotations

import math
import sqlite3
import struct
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.rosbag2 import ReaderError
from rosbags.serde import SerdeError
from rosbags.typesys import Stores, get_typestore
from scipy import signal
from scipy.spatial.transform import Rotation

from itcm.bags import JOY_TYPE, MASTER_BUTTONS_TOPIC, MASTER_POSE_TOPIC, POSE_TYPE
from itcm.errors import InvalidRecording, InvalidSetting
from itcm.recording import (
    cdr_order,
    header_stamps,
    load_recording,
    sqlite_files,
    sqlite_messages,
)
from itcm.robot import TCP_FRAME, TiagoKinematics

_NS_PER_S = 1_000_000_000
_MIN_SAMPLES = 16  # sosfiltfilt pads 3·(2·sections + 1) samples at each end
_MASTER_TYPES = {MASTER_POSE_TOPIC: POSE_TYPE, MASTER_BUTTONS_TOPIC: JOY_TYPE}
_ROS2 = get_typestore(Stores.ROS2_HUMBLE)


@dataclass(frozen=True)
class MetricSettings:
    """How the metrics are computed; every default is the thesis' (SPEC.md §6).

    Attributes:
        filter_cutoff_hz: cut-off of the zero-phase Butterworth low-pass [Hz].
        filter_order: order of that filter (applied forwards and backwards).
        rate_hz: rate the filtered signals are resampled to [Hz].
        retreat_distance: the trial ends with the TCP this far from the place
            position [m].
        sparc_pad_level: SPARC zero padding to 2^(⌈log₂N⌉ + pad_level) points
            (Balasubramanian et al. 2015's default).
        sparc_cutoff_hz: SPARC's upper frequency bound [Hz] (ibid.).
        sparc_amplitude_threshold: SPARC keeps the band up to the last frequency
            whose normalised magnitude is at least this (ibid.).
    """

    filter_cutoff_hz: float = 50.0
    filter_order: int = 2
    rate_hz: float = 50.0
    retreat_distance: float = 0.30
    sparc_pad_level: int = 4
    sparc_cutoff_hz: float = 10.0
    sparc_amplitude_threshold: float = 0.05

    def __post_init__(self) -> None:
        for name in ("filter_cutoff_hz", "rate_hz", "retreat_distance", "sparc_cutoff_hz"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise InvalidSetting(f"metrics.{name} must be a positive number, got {value}")
        if self.filter_order < 1 or self.sparc_pad_level < 0:
            raise InvalidSetting(
                f"metrics.filter_order must be ≥ 1 and sparc_pad_level ≥ 0, got "
                f"{self.filter_order} and {self.sparc_pad_level}"
            )
        if not 0 < self.sparc_amplitude_threshold < 1:
            raise InvalidSetting(
                "metrics.sparc_amplitude_threshold must lie in (0, 1), got "
                f"{self.sparc_amplitude_threshold}"
            )


@dataclass(frozen=True)
class MasterSignals:
    """The master's signals as recorded (not yet filtered).

    Attributes:
        t: (N,) sample times [s] from `t0_ns`, increasing.
        position: (N, 3) pen position in `master_base` [m].
        rpy: (N, 3) pen roll, pitch, yaw [rad] (R = Rz(yaw)·Ry(pitch)·Rx(roll)),
            each unwrapped over time so it has no 2π jumps.
        coupled: (N,) the coupling button is held.
        gripper: (N,) the gripper button is held (the gripper is closed).
        t0_ns: stamp of the first sample [ns].
    """

    t: np.ndarray
    position: np.ndarray
    rpy: np.ndarray
    coupled: np.ndarray
    gripper: np.ndarray
    t0_ns: int


@dataclass(frozen=True)
class TrialMetrics:
    """The metrics of one trial (SPEC.md §6); None where the trial gives none.

    Attributes:
        tct: task completion time [s], coupling → TCP `retreat_distance` from the
            place position after the last release.
        csa: cumulative steering angle Σ(|Δroll| + |Δpitch| + |Δyaw|) [rad].
        cst: cumulative steering translation Σ‖Δp‖ of the pen [m].
        sal: SPARC of the pen's speed (dimensionless, ≤ 0; more negative = less smooth).
        ldlj: log dimensionless jerk of the pen's speed (dimensionless; more negative
            = less smooth).
        approach_s: coupling → first close [s].
        transfer_s: first close → the first open after it [s].
        retreat_s: that open → end of the trial [s].
        gripper_actions: closes plus opens of the gripper during the trial (2 for one
            clean pick and place).
        failure: why the bag shows no complete trial ("" if it does): "never
            coupled", "never closed", "never opened", "no retreat". That the cup fell
            is the simulator's (or the experimenter's) to say, not the bag's.
    """

    tct: float | None
    csa: float
    cst: float
    sal: float
    ldlj: float
    approach_s: float | None
    transfer_s: float | None
    retreat_s: float | None
    gripper_actions: int
    failure: str

    def as_dict(self) -> dict[str, Any]:
        """The metrics as plain Python values (JSON-ready; None becomes null)."""
        return asdict(self)


def read_master(path: str | Path) -> MasterSignals:
    """`/master/pose` and `/master/buttons` of a ROS 2 bag folder or ROS 1 `.bag` file.

    Buttons are matched to each pose by their last value at or before the pose's
    stamp (zero-order hold; poses before the first button message take its values), so
    the two topics may be sampled apart. A ROS 2 bag in one sqlite3 database is read
    with sqlite3 (`_sqlite_master`), any other through rosbags (`_rosbags_master`):
    the same numbers, bit for bit.

    Raises:
        InvalidRecording: the bag is unreadable, lacks a topic, has fewer than 16
            pose samples, a non-finite or non-unit quaternion, or stamps that do not
            increase.
    """
    path = Path(path)
    if not path.exists():
        raise InvalidRecording(f"{path}: bag not found")
    (pose_ns, poses), (button_ns, buttons) = _sqlite_master(path) or _rosbags_master(path)
    if button_ns.size and buttons.shape[1] < 2:
        raise InvalidRecording(
            f"{path}: {MASTER_BUTTONS_TOPIC} at stamp {button_ns[0]} ns has "
            f"{buttons.shape[1]} buttons, needs [coupled, gripper]"
        )
    if len(pose_ns) < _MIN_SAMPLES or not button_ns.size:
        raise InvalidRecording(
            f"{path}: {len(pose_ns)} master poses and {len(button_ns)} button messages; "
            f"the metrics need at least {_MIN_SAMPLES} and 1"
        )
    order = np.argsort(pose_ns, kind="stable")
    stamps, data = pose_ns[order], poses[order]
    if (np.diff(stamps) <= 0).any():
        k = int(np.flatnonzero(np.diff(stamps) <= 0)[0])
        raise InvalidRecording(f"{path}: two master poses share the stamp {stamps[k]} ns")
    norms = np.linalg.norm(data[:, 3:], axis=1)
    bad = np.flatnonzero(~np.isfinite(data).all(axis=1) | (np.abs(norms - 1) > 1e-3))
    if bad.size:
        raise InvalidRecording(
            f"{path}: the master pose at stamp {stamps[bad[0]]} ns is not a finite pose "
            f"with a unit quaternion: {data[bad[0]].tolist()}"
        )
    b_order = np.argsort(button_ns, kind="stable")
    b_ns, b = button_ns[b_order], buttons[b_order, :2].astype(bool)
    idx = np.clip(np.searchsorted(b_ns, stamps, side="right") - 1, 0, None)
    rpy = np.unwrap(Rotation.from_quat(data[:, 3:]).as_euler("xyz"), axis=0)
    t0 = int(stamps[0])
    return MasterSignals(
        t=(stamps - t0) / _NS_PER_S,
        position=data[:, :3],
        rpy=rpy,
        coupled=b[idx, 0],
        gripper=b[idx, 1],
        t0_ns=t0,
    )


# (stamps (N,) [ns], values (N, K)) of a master topic as `_decode` gives them
_Topic = tuple[np.ndarray, np.ndarray]


def _sqlite_master(path: Path) -> tuple[_Topic, _Topic] | None:
    """The master topics (`_decode`d) of a ROS 2 bag in one uncompressed sqlite3
    database, read with sqlite3 itself (`itcm.recording.sqlite_messages`); None for any
    other bag, or one this reading does not take (a topic missing or of another type,
    a database sqlite3 or the CDR decoding refuses): `_rosbags_master` reads it then,
    and says what is wrong.

    Why not rosbags' reader: on opening it parses the YAML metadata, counts the
    messages of every topic and builds the bag's message types, and it yields each
    message through Python generators (`read_master` of a 34-s trial's bag, as every
    trial of the experiment is scored: 0.17 s of CPU through it, 0.08 s so). The messages are
    those it reads, in its order: each topic's rows by log time, ties in insertion
    order (its query's `ORDER BY timestamp` runs on the timestamp index, whose ties
    are in row order).
    """
    try:
        files = sqlite_files(path) if path.is_dir() else None
    except InvalidRecording:
        return None
    if files is None or len(files) != 1 or not files[0].is_file():
        return None
    decoded = []
    for topic, msgtype in _MASTER_TYPES.items():
        try:
            raws, log_ns, have = sqlite_messages(files, topic, msgtype)
        except (InvalidRecording, sqlite3.Error, ValueError):  # another type, a bad database
            return None
        if have:  # no such topic
            return None
        try:
            decoded.append(_decode(_ROS2.deserialize_cdr, topic, msgtype, log_ns, raws))
        except InvalidRecording as err:
            raise InvalidRecording(f"{path}: {err}") from err
        except (SerdeError, struct.error, ValueError, TypeError, IndexError):
            return None
    return decoded[0], decoded[1]


def _rosbags_master(path: Path) -> tuple[_Topic, _Topic]:
    """The master topics (`_decode`d) of any bag rosbags reads (ROS 1 or 2, any
    storage), else `InvalidRecording`."""
    store = get_typestore(Stores.ROS1_NOETIC if path.suffix == ".bag" else Stores.ROS2_HUMBLE)
    try:
        with AnyReader([path], default_typestore=store) as reader:
            conns = {c.topic: c for c in reader.connections}
            missing = [t for t in (MASTER_POSE_TOPIC, MASTER_BUTTONS_TOPIC) if t not in conns]
            if missing:
                raise InvalidRecording(
                    f"{path}: no topic {missing}; the bag has {sorted(reader.topics)}"
                )
            raw: dict[str, tuple[list[int], list[bytes]]] = {t: ([], []) for t in conns}
            wanted = [conns[MASTER_POSE_TOPIC], conns[MASTER_BUTTONS_TOPIC]]
            for conn, log_ns, message in reader.messages(connections=wanted):
                raw[conn.topic][0].append(log_ns)
                raw[conn.topic][1].append(message)
            try:
                poses, buttons = (
                    _decode(reader.deserialize, c.topic, c.msgtype, *raw[c.topic]) for c in wanted
                )
            except InvalidRecording as err:
                raise InvalidRecording(f"{path}: {err}") from err
    except InvalidRecording:
        raise
    except (AnyReaderError, ReaderError, SerdeError, struct.error, OSError, ValueError) as err:
        raise InvalidRecording(f"{path}: not a readable bag: {type(err).__name__}: {err}") from err
    return poses, buttons


def _values(msg: Any) -> list[float]:
    """A message's numbers `read_master` keeps: a pose's x y z, qx qy qz qw; a Joy's
    buttons."""
    if hasattr(msg, "pose"):
        p, q = msg.pose.position, msg.pose.orientation
        return [p.x, p.y, p.z, q.x, q.y, q.z, q.w]
    return [float(b) for b in msg.buttons]


def _decode(
    deserialize: Callable[[bytes, str], Any],
    topic: str,
    msgtype: str,
    log_ns: Sequence[int] | np.ndarray,
    raws: list[bytes],
) -> _Topic:
    """Stamps (N,) [ns] (the log time where a header stamp is 0) and values (N, K) of
    one topic's serialised messages (`_values`; a Joy's K its button count).

    rosbags deserialises one message at a time in Python (about 40 µs each: a 1 kHz
    master stream of a 40-s trial took longer to read than a fifth of the trial took
    to simulate). In ROS 2 CDR the numbers kept are the message's tail (a PoseStamped
    ends in its 7 float64, a Joy in its int32 buttons), so when every message has the
    first one's length and the same bytes but for the stamp (bytes 4–12) and that
    tail (the same frame id, counts and axes), they are one numpy view, checked
    against rosbags' reading of the first. Any other topic (ROS 1, messages of other
    layouts) is deserialised message by message.
    """
    times = np.array(log_ns, dtype=np.int64)
    if not raws:
        return times, np.zeros((0, 7 if msgtype == POSE_TYPE else 2))
    first = deserialize(raws[0], msgtype)
    kept = np.array(_values(first))
    tail = 8 * kept.size if msgtype == POSE_TYPE else 4 * kept.size
    length = len(raws[0])
    order = cdr_order(raws[0])
    cdr = order is not None and tail <= length - 12
    data = np.zeros((0, length), np.uint8)
    if cdr and set(map(len, raws)) == {length}:
        data = np.frombuffer(b"".join(raws), np.uint8).reshape(-1, length)
        same = (data[:, :4] == data[0, :4]).all() and (
            data[:, 12 : length - tail] == data[0, 12 : length - tail]
        ).all()
        if not same:
            data = data[:0]
    if not len(data):
        msgs = [first, *(deserialize(r, msgtype) for r in raws[1:])]
        head = np.array([m.header.stamp.sec * _NS_PER_S + m.header.stamp.nanosec for m in msgs])
        values = [_values(m) for m in msgs]
        short = [i for i, v in enumerate(values) if len(v) < 2]
        if short:
            raise InvalidRecording(
                f"{topic} at stamp {head[short[0]] or times[short[0]]} ns has "
                f"{len(values[short[0]])} buttons, needs [coupled, gripper]"
            )
        width = 7 if msgtype == POSE_TYPE else 2
        return np.where(head != 0, head, times), np.array([v[:width] for v in values], float)
    head = header_stamps(data, order)
    kind = order + ("f8" if msgtype == POSE_TYPE else "i4")
    values = data[:, length - tail :].copy().view(kind).astype(float)
    if not np.array_equal(values[0], kept):
        raise InvalidRecording(f"{topic}: the messages are not the CDR rosbags reads")
    return np.where(head != 0, head, times), values


def filter_resample(t: np.ndarray, x: np.ndarray, settings: MetricSettings) -> np.ndarray:
    """Zero-phase Butterworth low-pass, then resampling to `settings.rate_hz`.

    The samples are first interpolated linearly onto a uniform grid at their own mean
    rate (a filter needs uniform samples); the low-pass is skipped when its cut-off is
    at or above that grid's Nyquist frequency (nothing to remove).

    Args:
        t: (N,) increasing sample times [s].
        x: (N, D) signal, any units.
        settings: filter and rate.

    Returns:
        (M, D) signal at t[0] + k / rate_hz, k = 0 … M-1, M = ⌊(t[-1] - t[0])·rate⌋ + 1.
    """
    t = np.asarray(t, float)
    x = np.asarray(x, float).reshape(t.shape[0], -1)
    fs = (t.shape[0] - 1) / (t[-1] - t[0])
    grid = t[0] + np.arange(t.shape[0]) / fs
    uniform = np.column_stack([np.interp(grid, t, col) for col in x.T])
    if settings.filter_cutoff_hz < fs / 2:
        sos = signal.butter(settings.filter_order, settings.filter_cutoff_hz, fs=fs, output="sos")
        uniform = signal.sosfiltfilt(sos, uniform, axis=0)
    m = math.floor((t[-1] - t[0]) * settings.rate_hz + 1e-9) + 1
    out_t = t[0] + np.arange(m) / settings.rate_hz
    return np.column_stack([np.interp(out_t, grid, col) for col in uniform.T])


def cumulative_steering_translation(position: np.ndarray) -> float:
    """cst = Σ_k ‖p_{k+1} − p_k‖: the pen's path length [m] (SPEC.md §6, the thesis).

    Args:
        position: (N, 3) pen positions [m], uniformly resampled.
    """
    return float(np.linalg.norm(np.diff(position, axis=0), axis=1).sum())


def cumulative_steering_angle(rpy: np.ndarray) -> float:
    """csa = Σ_k (|Δroll| + |Δpitch| + |Δyaw|) [rad] (SPEC.md §6, the thesis).

    With the absolute values (the thesis writes the sum without them, which would
    telescope to the net change of each angle). Near pitch = ±90° the Euler angles
    are ill-defined; a hand-held pen does not go there.

    Args:
        rpy: (N, 3) unwrapped roll, pitch, yaw [rad], uniformly resampled.
    """
    return float(np.abs(np.diff(rpy, axis=0)).sum())


def speed_profile(position: np.ndarray, rate_hz: float) -> np.ndarray:
    """(N,) speed ‖dp/dt‖ [m/s] of (N, 3) positions [m] sampled at `rate_hz` [Hz]
    (second-order central differences, `numpy.gradient`)."""
    return np.linalg.norm(np.gradient(position, 1.0 / rate_hz, axis=0), axis=1)


def sparc(
    speed: np.ndarray,
    rate_hz: float,
    pad_level: int = 4,
    cutoff_hz: float = 10.0,
    amplitude_threshold: float = 0.05,
) -> float:
    """Spectral arc length (SPARC) of a speed profile; dimensionless, ≤ 0.

    Balasubramanian, Melendez-Calderon, Roby-Brami & Burdet, "On the analysis of
    movement smoothness", J. NeuroEng. Rehabil. 12:112 (2015): the magnitude of the
    zero-padded (2^(⌈log₂N⌉ + pad_level) points) Fourier transform, normalised by its
    maximum; the band [0, cutoff_hz] narrowed to the first … last frequency whose
    magnitude is ≥ `amplitude_threshold`; minus the arc length of that curve with the
    frequency axis normalised by the band's width. Written from the paper's formula.

    Args:
        speed: (N,) speed profile [any unit; the measure is scale-free].
        rate_hz: sampling rate [Hz].

    Raises:
        InvalidSetting: `speed` is empty, not finite, or zero everywhere, or its
            spectrum has nothing above the threshold below the cut-off.
    """
    v = np.asarray(speed, float).ravel()
    if v.size < 2 or not np.isfinite(v).all() or not np.abs(v).max() > 0:
        raise InvalidSetting(
            f"SPARC needs a finite, non-zero speed profile of ≥ 2 samples, got {v.size} samples"
        )
    nfft = 2 ** (math.ceil(math.log2(v.size)) + pad_level)
    magnitude = np.abs(np.fft.rfft(v, nfft))
    magnitude /= magnitude.max()
    freq = np.fft.rfftfreq(nfft, 1.0 / rate_hz)
    band = freq <= cutoff_hz
    freq, magnitude = freq[band], magnitude[band]
    kept = np.flatnonzero(magnitude >= amplitude_threshold)
    if not kept.size:
        raise InvalidSetting(
            f"SPARC: no frequency up to {cutoff_hz} Hz reaches {amplitude_threshold} of the "
            "spectrum's peak (is this a speed profile?)"
        )
    freq, magnitude = freq[kept[0] : kept[-1] + 1], magnitude[kept[0] : kept[-1] + 1]
    width = freq[-1] - freq[0]
    return -float(np.hypot(np.diff(freq) / width, np.diff(magnitude)).sum())


def ldlj(speed: np.ndarray, rate_hz: float) -> float:
    """Log dimensionless jerk of a speed profile; dimensionless, more negative = less smooth.

    LDLJ = −ln( (D³ / v_peak²) · ∫ (d²v/dt²)² dt ), the speed-based form of
    Balasubramanian et al. (2015; Hogan & Sternad 2009 for the dimensionless jerk),
    discretised as that paper's authors do: D = N / rate, d²v/dt² by second
    differences, the integral by a sum times 1 / rate.

    Args:
        speed: (N,) speed profile [m/s], N ≥ 3.
        rate_hz: sampling rate [Hz].

    Raises:
        InvalidSetting: fewer than 3 samples, not finite, zero everywhere, or no jerk.
    """
    v = np.asarray(speed, float).ravel()
    if v.size < 3 or not np.isfinite(v).all() or not np.abs(v).max() > 0:
        raise InvalidSetting(
            f"LDLJ needs a finite, non-zero speed profile of ≥ 3 samples, got {v.size} samples"
        )
    dt = 1.0 / rate_hz
    jerk = np.diff(v, 2) / dt**2
    integral = float((jerk**2).sum() * dt)
    if integral == 0:
        raise InvalidSetting("LDLJ of a speed profile without jerk (constant slope) is infinite")
    return -math.log((v.size * dt) ** 3 / np.abs(v).max() ** 2 * integral)


def _edges(held: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Indices where a button goes down (rises) and up (falls), between samples k-1, k."""
    change = np.diff(held.astype(np.int8))
    return np.flatnonzero(change > 0) + 1, np.flatnonzero(change < 0) + 1


def tcp_distance(
    path: str | Path,
    place_base: np.ndarray,
    t0_ns: int,
    kinematics: TiagoKinematics,
) -> tuple[np.ndarray, np.ndarray]:
    """Distance of the TCP from the place position over the bag's `/joint_states`.

    Args:
        path: the bag.
        place_base: (3,) place position in `base_footprint` [m].
        t0_ns: time origin [ns] (the master's first stamp).
        kinematics: the robot whose TCP is meant.

    Returns:
        (times [s] from t0_ns (K,), distances [m] (K,)).
    """
    rec = load_recording([path])
    order = np.argsort(rec.stamps, kind="stable")
    T = kinematics.fk(TCP_FRAME, rec.arm()[order], rec.lift()[order])
    return (rec.stamps[order] - t0_ns) / _NS_PER_S, np.linalg.norm(T[:, :3, 3] - place_base, axis=1)


def trial_metrics(
    master: MasterSignals,
    tcp_time: np.ndarray | None = None,
    tcp_dist: np.ndarray | None = None,
    settings: MetricSettings | None = None,
) -> TrialMetrics:
    """The metrics of one trial from its master signals and the TCP's distance.

    Args:
        master: the raw master signals (`read_master`).
        tcp_time: (K,) times [s, same origin as `master.t`] of `tcp_dist`, or None
            (no place position: no tct, no retreat).
        tcp_dist: (K,) distance of the TCP from the place position [m], or None.
        settings: filter, rate, retreat distance, SPARC parameters.

    Raises:
        InvalidSetting: the trial's pen does not move (SPARC and LDLJ undefined).
    """
    s = settings or MetricSettings()
    t = master.t
    down, _ = _edges(master.coupled)
    start_k = 0 if master.coupled[0] else (int(down[0]) if down.size else None)
    failure = ""
    if start_k is None:
        failure, start_k = "never coupled", 0
    t_start = float(t[start_k])
    closes, opens = _edges(master.gripper)
    closes, opens = closes[closes >= start_k], opens[opens >= start_k]
    first_close = float(t[closes[0]]) if closes.size else None
    later_opens = opens[opens > closes[0]] if closes.size else opens[:0]
    first_open = float(t[later_opens[0]]) if later_opens.size else None
    t_end: float | None = None
    if not failure and first_close is None:
        failure = "never closed"
    elif not failure and first_open is None:
        failure = "never opened"
    elif not failure and tcp_time is not None and tcp_dist is not None:
        last_open = float(t[later_opens[-1]])
        away = np.flatnonzero((tcp_time >= last_open) & (tcp_dist >= s.retreat_distance))
        if away.size:
            t_end = float(tcp_time[away[0]])
        else:
            failure = "no retreat"
    stop_k = int(np.searchsorted(t, t_end, side="right")) if t_end is not None else t.shape[0]
    window = slice(start_k, max(stop_k, start_k + _MIN_SAMPLES))
    tw = t[window]
    x = filter_resample(tw, np.column_stack([master.position[window], master.rpy[window]]), s)
    speed = speed_profile(x[:, :3], s.rate_hz)
    in_trial = (closes < stop_k).sum() + (opens < stop_k).sum()
    return TrialMetrics(
        tct=None if t_end is None else t_end - t_start,
        csa=cumulative_steering_angle(x[:, 3:]),
        cst=cumulative_steering_translation(x[:, :3]),
        sal=sparc(
            speed, s.rate_hz, s.sparc_pad_level, s.sparc_cutoff_hz, s.sparc_amplitude_threshold
        ),
        ldlj=ldlj(speed, s.rate_hz),
        approach_s=None if first_close is None else first_close - t_start,
        transfer_s=None if first_open is None or first_close is None else first_open - first_close,
        retreat_s=None if t_end is None or first_open is None else t_end - first_open,
        gripper_actions=int(in_trial),
        failure=failure,
    )


def bag_metrics(
    path: str | Path,
    place_base: np.ndarray | None = None,
    settings: MetricSettings | None = None,
    kinematics: TiagoKinematics | None = None,
) -> TrialMetrics:
    """The metrics of the trial recorded in one bag (see the module docstring).

    Args:
        path: ROS 2 bag folder or ROS 1 `.bag` file with the master topics (and
            `/joint_states` when `place_base` is given).
        place_base: (3,) place position in `base_footprint` [m], or None (no tct).
        settings: see `MetricSettings`.
        kinematics: the robot (default: the TIAGo of `itcm.robot`).
    """
    master = read_master(path)
    if place_base is None:
        return trial_metrics(master, settings=settings)
    place = np.asarray(place_base, float)
    if place.shape != (3,) or not np.isfinite(place).all():
        raise InvalidSetting(f"the place position must be 3 finite numbers [m], got {place}")
    tcp_time, dist = tcp_distance(path, place, master.t0_ns, kinematics or TiagoKinematics())
    return trial_metrics(master, tcp_time, dist, settings)
