"""The MuJoCo scene: compiles cleanly, agrees with Pinocchio, and its physics holds up."""

from __future__ import annotations

import math
import warnings

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from itcm.errors import InvalidSetting, UnknownName
from itcm.robot import ARM_JOINTS, HEAD_JOINTS, LIFT_JOINT, TCP_FRAME, WRIST_FRAME
from sim.physics import ROBOT_JOINTS, Physics, can_collide
from sim.scene import HEAD_CAMERA, CameraSettings, SceneSettings, base_pose_from_task, build_spec
from sim.view_cull import ViewCull, frustum_planes


@pytest.fixture(scope="module")
def physics():
    p = Physics()
    yield p
    p.close()


@pytest.fixture
def mujoco_warnings():
    """Every message MuJoCo passes to its warning handler (compile and step) while in use."""
    caught: list[str] = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(caught.append)
    yield caught
    mujoco.set_mju_user_warning(previous)


def test_the_warning_hook_sees_mujocos_warnings(mujoco_warnings):
    """The hook of the test below sees a warning of the engine (the control)."""
    spec = mujoco.MjSpec()
    spec.worldbody.add_body().add_freejoint()
    spec.body("world").first_body().add_geom(size=[0.1, 0, 0])
    model = spec.compile()
    data = mujoco.MjData(model)
    data.qvel[0] = np.nan
    mujoco.mj_step(model, data)
    assert mujoco_warnings and "QVEL" in mujoco_warnings[0]


def test_scene_compiles_and_steps_without_warnings(mujoco_warnings):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        model = build_spec().compile()
        data = mujoco.MjData(model)
        mujoco.mj_step(model, data, nstep=50)
    assert mujoco_warnings == []
    counts = [w.number for w in data.warning]
    assert not any(counts), counts
    assert np.isfinite(data.qpos).all()
    names = {model.actuator(i).name for i in range(model.nu)}
    assert {"torso_lift", "arm_1", "arm_7", "head_1", "head_2", "gripper_fingers"} <= names


def test_expert_base_pose_puts_the_task_at_the_expert_offset():
    pose = base_pose_from_task((0.88, 0.20, math.radians(2.9)))
    assert pose == SceneSettings().initial_base_pose
    p = Physics(SceneSettings(base_pose=pose))
    T_base_world = np.linalg.inv(p.base_pose())
    np.testing.assert_allclose(T_base_world[:2, 3], [0.88, 0.20], atol=1e-12)
    yaw = math.atan2(T_base_world[1, 0], T_base_world[0, 0])
    assert yaw == pytest.approx(math.radians(2.9), abs=1e-12)


def test_fk_agrees_with_pinocchio_at_1000_configurations(physics, kin, rng):
    n = 1000
    q = rng.uniform(kin.arm_lower, kin.arm_upper, (n, 7))
    lift = rng.uniform(*kin.lift_limits, n)
    base = np.c_[rng.uniform(-1, 1, (n, 2)), rng.uniform(-math.pi, math.pi, n)]
    T_wrist = kin.fk(WRIST_FRAME, q, lift)
    T_tcp = kin.fk(TCP_FRAME, q, lift)
    worst = 0.0
    for i in range(n):
        physics.set_base_pose(tuple(base[i]))
        physics.set_joints({LIFT_JOINT: lift[i], **dict(zip(ARM_JOINTS, q[i], strict=True))})
        mujoco.mj_kinematics(physics.model, physics.data)
        T_wb = physics.base_pose()
        for T_ref, T_mj in (
            (T_wrist[i], physics.body_pose(WRIST_FRAME)),
            (T_tcp[i], physics.site_pose(TCP_FRAME)),
        ):
            T_b = np.linalg.solve(T_wb, T_mj)
            worst = max(worst, np.abs(T_b[:3, 3] - T_ref[:3, 3]).max())
            rot = Rotation.from_matrix(T_b[:3, :3] @ T_ref[:3, :3].T).magnitude()
            worst = max(worst, rot)
    physics.reset()
    assert worst < 1e-9, worst


def test_cup_stands_still_on_the_table(physics):
    physics.reset()
    start = physics.cup_pose()[:3, 3]
    physics.step(int(5.0 / physics.model.opt.timestep))
    drift = np.linalg.norm(physics.cup_pose()[:3, 3] - start)
    assert drift < 1e-3, drift
    assert start[2] == pytest.approx(SceneSettings().table.height, abs=1e-3)


def _ik(kin, T_goal, lift, q0, iterations=400):
    """Damped least squares IK on the Pinocchio model (test helper)."""
    q = q0.copy()
    for _ in range(iterations):
        T = kin.fk(TCP_FRAME, q, lift)
        e = np.r_[
            T_goal[:3, 3] - T[:3, 3], Rotation.from_matrix(T_goal[:3, :3] @ T[:3, :3].T).as_rotvec()
        ]
        J = kin.arm_jacobian(q, TCP_FRAME, lift)[0]
        q = np.clip(
            q + 0.5 * J.T @ np.linalg.solve(J @ J.T + 1e-4 * np.eye(6), e),
            kin.arm_lower + 1e-3,
            kin.arm_upper - 1e-3,
        )
    return q, float(np.linalg.norm(e))


def test_gripper_grasps_and_lifts_the_cup(kin, rng):
    settings = SceneSettings(base_pose=base_pose_from_task((0.72, -0.05, 0.0)), lift=0.05)
    p = Physics(settings)
    cup = p.cup_pose()
    T_goal = p.in_base(cup)
    T_goal[:3, :3] = np.linalg.solve(p.base_pose()[:3, :3], np.eye(3))  # level, approach +x
    T_goal[2, 3] += 0.045
    for _ in range(20):  # random restarts: DLS from one start can stall at a joint limit
        q, err = _ik(kin, T_goal, settings.lift, rng.uniform(kin.arm_lower, kin.arm_upper))
        if err < 1e-6:
            break
    assert err < 1e-6
    p.set_joints(dict(zip(ARM_JOINTS, q, strict=True)))
    p.step(250)
    z0 = p.cup_pose()[2, 3]
    p.set_gripper(0.0, teleport=False)
    p.step(500)
    opening = p.joint_positions(("gripper_left_finger_joint",))[0]
    assert opening == pytest.approx(SceneSettings().cup.radius, abs=3e-3)
    p.command({LIFT_JOINT: settings.lift + 0.10})
    p.step(2000)
    rise = p.cup_pose()[2, 3] - z0
    assert rise == pytest.approx(0.10, abs=5e-3), rise
    tcp_to_cup = np.linalg.norm(p.tcp_pose()[:3, 3] - p.cup_pose()[:3, 3])
    assert tcp_to_cup < 0.06
    p.close()


def test_head_camera_sees_the_cup(physics):
    physics.reset()
    img = physics.render()
    cam = physics.settings.camera
    assert img.shape == (cam.height, cam.width, 3)
    p_cup = physics.cup_pose() @ np.array([0.0, 0.0, 0.06, 1.0])
    x, y, z = np.linalg.solve(physics.camera_pose(), p_cup)[:3]
    f = (cam.height / 2) / math.tan(math.radians(cam.fovy_deg) / 2)
    u, v = round(cam.width / 2 + f * x / z), round(cam.height / 2 + f * y / z)
    assert 0 <= u < cam.width and 0 <= v < cam.height
    r, g, b = img[v, u].astype(int)
    assert r > 120 and r > 2 * g and r > 2 * b, (u, v, img[v, u])
    # A pixel well away from the cup is not cup coloured (the table or floor).
    r2, g2, b2 = img[5, 5].astype(int)
    assert not (r2 > 2 * g2 and r2 > 2 * b2)


def test_bad_input_is_a_clear_error(physics):
    with pytest.raises(UnknownName, match="valid joints"):
        physics.set_joints({"arm_8_joint": 0.0})
    with pytest.raises(InvalidSetting, match="off the floor"):
        physics.set_base_pose((5.0, 0.0, 0.0))
    with pytest.raises(InvalidSetting, match="finite"):
        physics.set_base_pose((float("nan"), 0.0, 0.0))
    with pytest.raises(InvalidSetting, match="yaw"):
        physics.set_base_pose((0.0, 0.0, 4.0))
    with pytest.raises(InvalidSetting, match="not finite"):
        physics.set_joints({"arm_1_joint": float("inf")})
    with pytest.raises(InvalidSetting, match="arm_home"):
        SceneSettings(arm_home=(0.0,) * 6)


def test_named_quantities_are_copies(physics):
    q = physics.joint_positions()
    assert len(q) == len(ROBOT_JOINTS)
    assert not np.shares_memory(q, physics.data.qpos)
    T = physics.tcp_pose()
    T[:] = 0.0
    assert np.abs(physics.tcp_pose()).sum() > 0
    assert not np.shares_memory(
        physics.render(width=64, height=48), physics.render(width=64, height=48)
    )
    assert {*HEAD_JOINTS} <= set(physics.joint_names())


def test_segmentation_without_the_geoms_out_of_view_is_the_full_segmentation(rng):
    """The frustum cull and the segmentation's own small buffer without multisampling
    leave the segmentation pixel for pixel as MuJoCo renders the whole scene, with the
    arm swung through the view and the head turned about; the cull does leave geoms
    out (always some: the base, below the camera), and the meshes' hulls leave out
    more than their bounding spheres would."""
    settings = SceneSettings(camera=CameraSettings(width=160, height=120))
    p = Physics(settings)
    full = mujoco.Renderer(p.model, 120, 160)  # the scene's own 4-sample 1280 × 960 buffer
    full.enable_segmentation_rendering()
    m = p.model
    cull, spheres_only = ViewCull(m), ViewCull(m)
    spheres_only.hull_of[:] = -1
    culled, by_spheres = [], []
    for _ in range(25):
        p.reset()
        arm = {n: rng.uniform(*m.joint(n).range) for n in ARM_JOINTS}
        head = {n: rng.uniform(*m.joint(n).range) for n in HEAD_JOINTS}
        p.set_joints({**arm, **head})
        p.forward()
        full.update_scene(p.data, HEAD_CAMERA)
        np.testing.assert_array_equal(p.render_segmentation(), full.render())
        full.update_scene(p.data, HEAD_CAMERA)
        culled.append(cull(full.scene, p.data, 160 / 120))
        full.update_scene(p.data, HEAD_CAMERA)
        by_spheres.append(spheres_only(full.scene, p.data, 160 / 120))
    full.close()
    p.close()
    assert min(culled) >= 1 and max(culled) > min(culled), culled
    assert all(h >= s for h, s in zip(culled, by_spheres, strict=True)), (culled, by_spheres)
    assert sum(culled) > sum(by_spheres), (culled, by_spheres)


def test_the_cull_judges_the_view_of_the_camera_that_draws_it():
    """`mjr_render` draws a mono scene from the mean of the scene's two eye cameras,
    the model's `ipd` (68 mm) apart. A cup just inside the image's edge on the second
    eye's side lies, by its bounding sphere, 2 mm outside the first eye's view: the
    cull keeps it, and its pixels are those of the whole scene."""
    p = Physics(SceneSettings(camera=CameraSettings(width=160, height=120)))
    full = mujoco.Renderer(p.model, 120, 160)
    full.enable_segmentation_rendering()
    m, cup = p.model, p.model.geom("cup_visual").id
    full.update_scene(p.data, HEAD_CAMERA)
    eye = full.scene.camera[0]
    first, _ = frustum_planes(eye, 160 / 120)
    side = 1 + int(np.argmax(first[1:3] @ (full.scene.camera[1].pos - eye.pos)))
    centre = np.asarray(eye.pos, float) + 0.8 * np.asarray(eye.forward, float)
    centre += first[side] * (m.geom_rbound[cup] + 0.002 - first[side] @ (centre - eye.pos))
    free = m.joint("cup_free").qposadr[0]
    p.data.qpos[free : free + 3] += centre - p.data.geom_xpos[cup]
    p.forward()
    full.update_scene(p.data, HEAD_CAMERA)
    whole = full.render()
    assert (whole[..., 0] == cup).sum() > 0
    np.testing.assert_array_equal(p.render_segmentation(), whole)
    full.close()
    p.close()


def test_contact_detection_is_off_only_where_no_geoms_can_touch():
    """With furniture a contact can arise (the cup stands on the table); without, no
    two geoms pass the contype/conaffinity test, so `Physics` turns contact detection
    off, and the robot moves exactly as with it on."""
    furnished = Physics()
    assert can_collide(furnished.model)
    assert not furnished.model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    furnished.close()
    free = Physics(SceneSettings(furniture=False))
    assert not can_collide(free.model)
    assert free.model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    start = free.get_state()
    free.command({"arm_1_joint": 1.5, "arm_4_joint": 0.3, LIFT_JOINT: 0.2})
    free.step(300)
    off = free.get_state()
    free.set_state(start)
    free.command({"arm_1_joint": 1.5, "arm_4_joint": 0.3, LIFT_JOINT: 0.2})
    free.model.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    free.step(300)
    np.testing.assert_array_equal(free.get_state(), off)
    assert np.abs(off - start).max() > 0.1  # the arm did move
    free.close()
