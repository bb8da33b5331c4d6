"""The Gymnasium pick-and-place (sim/envs/pick_place.py): API checks, determinism,
copies, the action's scaling through the master, rewards and termination."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import sim  # noqa: F401  (registers the environments)
from itcm.errors import InvalidSetting
from itcm.mapfile import save_map
from itcm.merge import plan
from itcm.robot import TiagoKinematics
from itcm.scenario import load_task_settings
from sim.envs import VARIANTS, EnvSettings, PickPlaceEnv
from sim.envs.pick_place import DEFAULT_SCENARIO
from sim.envs.registration import MAX_EPISODE_STEPS
from tests.maps import level_map, ring_cells

ROBOT_HASH = TiagoKinematics().model_hash


@pytest.fixture(scope="module")
def env():
    e = PickPlaceEnv(render_mode="rgb_array")
    yield e
    e.close()


def _action(**kw) -> np.ndarray:
    """Action (8,) from named parts: move (3,), turn (3,), gripper, coupled (bool)."""
    a = np.zeros(8, np.float32)
    a[:3] = kw.get("move", (0, 0, 0))
    a[3:6] = kw.get("turn", (0, 0, 0))
    a[6] = 1.0 if kw.get("gripper", False) else -1.0
    a[7] = 1.0 if kw.get("coupled", True) else -1.0
    return a


@pytest.mark.parametrize("env_id", sorted(VARIANTS))
def test_check_env_passes_for_every_registered_variant(env_id):
    made = gym.make(env_id, render_mode="rgb_array")
    assert made.spec.max_episode_steps == MAX_EPISODE_STEPS == 7500
    check_env(made.unwrapped, skip_render_check=False)
    made.close()


def test_same_seed_gives_identical_observations_and_another_seed_another_cup(env):
    actions = np.random.default_rng(5).uniform(-1, 1, (15, 8)).astype(np.float32)

    def run(seed):
        obs, _ = env.reset(seed=seed)
        out = [obs]
        for a in actions:
            out.append(env.step(a)[0])
        return out

    first, again, other = run(3), run(3), run(4)
    for a, b in zip(first, again, strict=True):
        for key in a:
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    cup3, cup4 = first[0]["achieved_goal"], other[0]["achieved_goal"]
    assert 1e-4 < np.linalg.norm(cup3 - cup4) <= 2 * math.sqrt(2) * env.settings.cup_jitter


def test_observations_are_copies_of_the_simulator(env):
    obs, _ = env.reset(seed=0)
    d = env.physics.data
    live = [d.qpos, d.qvel, d.xpos, d.xmat, d.site_xpos, d.site_xmat, d.ctrl]
    for key, value in obs.items():
        assert not any(np.shares_memory(value, buf) for buf in live), key
    held = {k: v.copy() for k, v in obs.items()}
    for _ in range(5):
        env.step(_action(move=(1, 0, 0)))
    assert not np.array_equal(obs["joint_pos"], env.physics.joint_positions())
    for key in obs:
        np.testing.assert_array_equal(obs[key], held[key], err_msg=key)


def test_pen_increment_is_scaled_by_the_master_onto_the_goal(env):
    env.reset(seed=0)
    s, m = env.settings, env.scenario.master
    obs, *_ = env.step(_action(move=(1.0, -0.5, 0.25), turn=(0, 0, 1.0)))
    pen = np.array([1.0, -0.5, 0.25]) * s.pen_step
    np.testing.assert_allclose(obs["pen"][:3], pen, atol=1e-7)
    np.testing.assert_allclose(obs["pen"][3:], [0, 0, s.rot_step], atol=1e-7)
    goal = env.loop.goal
    np.testing.assert_allclose(goal[:3, 3], np.asarray(m.slave_origin) + m.scale * pen, atol=1e-7)
    c, n = math.cos(s.rot_step), math.sin(s.rot_step)
    np.testing.assert_allclose(goal[:3, :3], [[c, -n, 0], [n, c, 0], [0, 0, 1]], atol=1e-7)
    assert obs["buttons"].tolist() == [1, 0]


def test_uncoupled_pen_moves_nothing_and_the_pen_stays_in_its_workspace(env):
    obs, _ = env.reset(seed=0)
    tcp = env.physics.in_base(env.physics.tcp_pose())
    for _ in range(30):
        obs, *_ = env.step(_action(move=(1, 1, 1), coupled=False))
    np.testing.assert_allclose(obs["pen"][:3], np.asarray(env.scenario.master.workspace) / 2)
    np.testing.assert_allclose(env.loop.goal, tcp, atol=1e-12)
    assert obs["buttons"].tolist() == [0, 0]


def test_goal_variant_moves_the_tcp_goal_from_the_tcp():
    e = PickPlaceEnv(control="goal")
    obs, _ = e.reset(seed=0)
    start = obs["pen"].copy()
    np.testing.assert_allclose(start[:3], obs["tcp_pose"][:3], atol=1e-12)
    obs, *_ = e.step(_action(move=(0, 0, -1.0)))
    step = e.settings.pen_step * e.scenario.master.scale
    np.testing.assert_allclose(e.loop.goal[:3, 3], start[:3] + np.array([0, 0, -step]), atol=1e-9)
    e.close()


def test_privileged_variant_observes_the_cup_pose_and_the_others_do_not():
    made = gym.make("itcm/PickPlacePrivileged-v0")
    obs, _ = made.reset(seed=1)
    p = made.unwrapped.physics
    T = p.in_base(p.cup_pose())
    np.testing.assert_allclose(obs["cup_pose"][:3], T[:3, 3])
    np.testing.assert_allclose(obs["achieved_goal"], T[:3, 3])
    assert "cup_pose" not in gym.make("itcm/PickPlace-v0").observation_space.spaces
    made.close()


def test_render_and_image_observation_are_the_head_camera():
    e = PickPlaceEnv(render_mode="rgb_array", image=True, settings=EnvSettings(image=(64, 48)))
    obs, _ = e.reset(seed=0)
    frame = e.render()
    assert frame.shape == obs["image"].shape == (48, 64, 3) and frame.dtype == np.uint8
    np.testing.assert_array_equal(frame, obs["image"])
    assert frame.std() > 5  # not a blank image
    e.close()


def test_compute_reward_sparse_dense_and_failure_terms(env):
    place = np.array([0.8, 0.0, 0.4])
    cups = place + np.array([[0.0, 0.0, 0.0], [0.05, 0.0, 0.0], [0.0, 0.1, 0.0]])
    infos = np.array([{"failure": None}, {"failure": None}, {"failure": "cup fell"}])
    r = env.compute_reward(cups, np.tile(place, (3, 1)), infos)
    np.testing.assert_allclose(r, [0.0, 0.0, -2.0])  # 0.05 m is inside the 0.06-m circle
    dense = PickPlaceEnv.__new__(PickPlaceEnv)
    dense.settings, dense.scenario = EnvSettings(reward="dense"), env.scenario
    np.testing.assert_allclose(dense.compute_reward(cups, place, infos), [0.0, -0.05, -1.1])


def test_success_after_release_inside_the_circle_and_failure_when_the_cup_falls(env):
    env.reset(seed=0)
    env.step(_action(gripper=True, coupled=False))
    p = env.physics
    adr = p.qpos_address("cup_free")
    s = env.scenario.scene
    p.data.qpos[adr : adr + 2] = s.place_xy
    p.forward()
    _, reward, terminated, truncated, info = env.step(_action(coupled=False))
    assert info["is_success"] and info["placed"] and terminated and not truncated
    assert reward == 0.0
    assert info["tcp_to_place"] >= env.scenario.trial.retreat_distance
    env.reset(seed=0)
    p.data.qpos[adr + 3 : adr + 7] = [math.cos(math.pi / 4), math.sin(math.pi / 4), 0, 0]
    p.forward()
    _, reward, terminated, _, info = env.step(_action(coupled=False))
    assert terminated and info["failure"] == "cup fell"
    assert not (info["is_success"] or info["placed"])
    assert reward == -2.0 and info["reward_terms"] == {"place": -1.0, "failure": -1.0}


def test_base_pose_as_a_tuple_and_bad_input():
    e = PickPlaceEnv(base_pose=(-0.9, -0.2, 0.1))
    e.reset(seed=0)
    T = e.physics.base_pose()
    np.testing.assert_allclose(T[:2, 3], [-0.9, -0.2], atol=1e-9)
    assert math.atan2(T[1, 0], T[0, 0]) == pytest.approx(0.1)
    e.close()
    with pytest.raises(InvalidSetting, match="--map"):
        PickPlaceEnv(base_pose="itcm-high")
    with pytest.raises(InvalidSetting, match="control"):
        PickPlaceEnv(control="torque")
    with pytest.raises(InvalidSetting, match="8 finite"):
        e = PickPlaceEnv()
        e.reset(seed=0)
        e.step(np.full(8, np.nan))


def test_itcm_poses_are_those_itcm_plan_gives_for_the_scenario_task(tmp_path):
    cells, r, off = ring_cells()
    itcm = level_map(cells, 1.0 - (r - 0.45) * 2 - 0.1 * np.abs(off), 0.05, ROBOT_HASH)
    save_map(itcm, tmp_path / "ring.npz")
    _, task_map = plan(itcm, load_task_settings(DEFAULT_SCENARIO))
    for name, want in (("itcm-high", task_map.best_world), ("itcm-low", task_map.worst_world)):
        e = PickPlaceEnv(base_pose=name, map_path=str(tmp_path / "ring.npz"))
        assert e.base_pose == want and e.physics.settings.lift == want.lift
        T = e.physics.base_pose()
        np.testing.assert_allclose(T[:2, 3], [want.x, want.y], atol=1e-9)
        e.close()


def test_async_vector_env_over_two():
    envs = gym.vector.AsyncVectorEnv([lambda: gym.make("itcm/PickPlace-v0")] * 2)
    obs, _ = envs.reset(seed=[7, 7])
    np.testing.assert_array_equal(obs["achieved_goal"][0], obs["achieved_goal"][1])
    obs, reward, *_ = envs.step(np.tile(_action(move=(1, 0, 0)), (2, 1)))
    assert obs["joint_pos"].shape == (2, 17) and reward.shape == (2,)
    envs.close()


def test_pose7_quaternion_is_scipys_canonical_one():
    from scipy.spatial.transform import Rotation

    from sim.envs.pick_place import pose7

    for R in Rotation.random(20, random_state=1).as_matrix():
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, [0.1, -0.2, 0.3]
        q = pose7(T)
        np.testing.assert_allclose(q[:3], [0.1, -0.2, 0.3])
        want = Rotation.from_matrix(R).as_quat(canonical=True)
        np.testing.assert_allclose(q[3:], want, atol=1e-9)
