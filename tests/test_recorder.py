"""Workspace recording through the chain: limits, self-collision, height band, bags."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from itcm.errors import InvalidSetting
from itcm.recording import load_recording
from itcm.robot import ARM_JOINTS, LIFT_JOINT, TCP_FRAME
from sim.commands.record import record_settings
from sim.controller import BODY_GEOMS, FOREARM_GEOMS, ControllerSettings, ik_model
from sim.master import MasterSettings
from sim.physics import ROBOT_JOINTS
from sim.recorder import RecordSettings, record, record_shard, shard_paths
from sim.scene import SceneSettings
from sim.sweep import SweepSettings

SCENE = SceneSettings()


@pytest.fixture(scope="module")
def sweep_bag(tmp_path_factory):
    """A 2-minute raster sweep with the default settings (the chain under test)."""
    out = tmp_path_factory.mktemp("rec") / "sweep"
    settings = RecordSettings(minutes=2.0, master_log=False)
    (result,) = record(SCENE, settings, out, show_progress=False)
    return settings, result, load_recording([out])


def test_two_minute_sweep_has_50hz_joint_states(sweep_bag):
    _, result, rec = sweep_bag
    assert len(rec) == result.joint_states == 50 * 120
    assert rec.names == ROBOT_JOINTS
    np.testing.assert_array_equal(np.diff(rec.stamps), 20_000_000)
    assert rec.stamps[0] == 20_000_000


def test_sweep_stays_within_joint_limits(sweep_bag, kin):
    _, _, rec = sweep_bag
    q = rec.arm()
    assert np.all(q >= kin.arm_lower) and np.all(q <= kin.arm_upper), (
        (q - kin.arm_lower).min(),
        (kin.arm_upper - q).min(),
    )
    lift = rec.lift()
    assert np.all(lift >= kin.lift_limits[0]) and np.all(lift <= kin.lift_limits[1])


def test_sweep_has_no_self_collision(sweep_bag):
    _, _, rec = sweep_bag
    model = ik_model(SCENE.robot)
    data = mujoco.MjData(model)
    adr = [int(model.joint(n).qposadr[0]) for n in (LIFT_JOINT, *ARM_JOINTS)]
    cols = [rec.names.index(n) for n in (LIFT_JOINT, *ARM_JOINTS)]
    pairs = [(model.geom(a).id, model.geom(b).id) for a in FOREARM_GEOMS for b in BODY_GEOMS]
    nearest = np.inf
    for row in rec.positions[::5]:
        data.qpos[adr] = row[cols]
        mujoco.mj_kinematics(model, data)
        for a, b in pairs:
            nearest = min(nearest, mujoco.mj_geomDistance(model, data, a, b, 0.5, None))
    assert nearest > 0.0, nearest


def test_tcp_stays_in_the_height_band(sweep_bag, kin):
    settings, _, rec = sweep_bag
    z = kin.fk(TCP_FRAME, rec.arm(), rec.lift())[:, 2, 3]
    deviation = z - settings.master.filter_height
    in_band = np.mean(np.abs(deviation) <= 0.025)
    print(
        f"TCP height: mean {deviation.mean() * 1e3:+.1f} mm, std {deviation.std() * 1e3:.1f} mm, "
        f"{in_band:.1%} within ±25 mm"
    )
    # The slave leaves the plane where the goal is out of reach or blocked (position
    # first, all three axes alike); most of the sweep lies in the band.
    assert in_band > 0.9
    assert abs(np.median(deviation)) < 0.005


def test_same_seed_same_bag(tmp_path):
    settings = RecordSettings(minutes=0.05, sweep=SweepSettings(strategy="random", seed=7))
    a, b = tmp_path / "a", tmp_path / "b"
    record(SCENE, settings, a, show_progress=False)
    record(SCENE, settings, b, show_progress=False)
    ra, rb = load_recording([a]), load_recording([b])
    np.testing.assert_array_equal(ra.positions, rb.positions)
    np.testing.assert_array_equal(ra.stamps, rb.stamps)
    other = dataclasses.replace(settings, sweep=SweepSettings(strategy="random", seed=8))
    record(SCENE, other, tmp_path / "c", show_progress=False)
    assert not np.array_equal(load_recording([tmp_path / "c"]).positions, ra.positions)


class _StopAfter:
    """A progress sink that interrupts the recording after `seconds` of sim time."""

    def __init__(self, seconds: float) -> None:
        self.left = seconds

    def put(self, seconds: float) -> None:
        self.left -= seconds
        if self.left <= 0:
            raise KeyboardInterrupt


def test_interrupted_recording_leaves_a_readable_bag(tmp_path):
    settings = RecordSettings(minutes=1.0)
    path = tmp_path / "cut"
    with pytest.raises(KeyboardInterrupt):
        record_shard(SCENE, settings, 0, path, _StopAfter(1.9))  # reports every 0.2 s
    rec = load_recording([path])
    assert len(rec) == 2 * 50
    assert [p.name for p in tmp_path.iterdir()] == ["cut"]


def test_shards_read_as_one_recording(tmp_path):
    settings = RecordSettings(minutes=0.1, shards=2, workers=2, master_log=False)
    results = record(SCENE, settings, tmp_path / "run", show_progress=False)
    paths = shard_paths(tmp_path / "run", 2)
    assert [r.path for r in results] == [str(p) for p in paths]
    rec = load_recording(paths)
    assert len(rec) == 50 * 6
    np.testing.assert_array_equal(np.diff(rec.stamps), 20_000_000)
    whole = load_recording([tmp_path / "run"])  # the folder of shards reads the same
    np.testing.assert_array_equal(whole.positions, rec.positions)
    (tmp_path / "run" / "shard_007").mkdir()  # as if left by an earlier, longer recording
    record(SCENE, settings, tmp_path / "run", show_progress=False, overwrite=True)
    names = ["itcm-output.json", "shard_000", "shard_001"]  # replaced whole
    assert sorted(p.name for p in (tmp_path / "run").iterdir()) == names


def test_master_stream_is_logged_at_its_rate(tmp_path):
    settings = RecordSettings(minutes=0.02, master=MasterSettings(rate_hz=1000.0))
    (result,) = record(SCENE, settings, tmp_path / "m", show_progress=False)
    assert result.master_samples == round(1.2 * 1000)
    assert result.joint_states == round(1.2 * 50)


def test_record_lift_is_the_recorded_lift(tmp_path):
    settings = record_settings(None, minutes=0.02, lift=0.12, master_log=False)
    record(SCENE, settings, tmp_path / "l", show_progress=False)
    np.testing.assert_allclose(load_recording([tmp_path / "l"]).lift(), 0.12, atol=2e-3)
    with pytest.raises(InvalidSetting, match="lift"):
        record(SCENE, dataclasses.replace(settings, lift=0.5), tmp_path / "x", show_progress=False)


def test_uncoupled_start_holds_the_controlled_frame(tmp_path, kin):
    """Before the clutch is first pressed the slave holds where it is, whichever frame
    it tracks (the goal was the TCP's pose even for `arm_7_link`)."""
    wrist = ControllerSettings(frame="arm_7_link")
    settings = RecordSettings(minutes=0.01, master_log=False, controller=wrist)
    settings = dataclasses.replace(settings, sweep=dataclasses.replace(settings.sweep, grab=0.6))
    record(SCENE, settings, tmp_path / "w", show_progress=False)
    rec = load_recording([tmp_path / "w"])
    p = kin.fk("arm_7_link", rec.arm()[:25], rec.lift()[:25])[:, :3, 3]
    assert np.linalg.norm(p - p[0], axis=1).max() < 0.005


def test_edge_operator_same_seed_same_bag(tmp_path):
    """The operator reacts to the simulated arm; the simulation is deterministic."""
    settings = RecordSettings(minutes=0.1, master_log=False, approach=1.0)
    record(SCENE, settings, tmp_path / "a", show_progress=False)
    record(SCENE, settings, tmp_path / "b", show_progress=False)
    a, b = load_recording([tmp_path / "a"]), load_recording([tmp_path / "b"])
    np.testing.assert_array_equal(a.positions, b.positions)
