"""Perception on rendered head-camera images, against the simulator's truth."""

from __future__ import annotations

import math

import numpy as np
import pytest

from itcm.grid import matrix_from_rpy
from itcm.taskmap import BasePose
from sim.operator.human import PALM_TO_TCP
from sim.operator.perception import (
    GEOM,
    Perception,
    PerceptionSettings,
    SeenObject,
    box_of,
    cylinder_area,
    pixel_coordinates,
    pixel_rays,
    pixels_of,
    project,
    shows,
)
from sim.operator.trial import TrialScenario, resolve_pose, scene_knowledge, segmentation_frame
from sim.physics import Physics
from sim.scene import SceneSettings, base_pose_from_task
from sim.slave import Slave
from sim.teleop import CameraFrame


@pytest.fixture(scope="module")
def states():
    """50 random scene states at the expert pose: cup moved on the table, gripper
    driven to a random level pose near it; (frame, truth TCP, truth cup centre,
    goal) each."""
    x, y, yaw = base_pose_from_task(SceneSettings().expert_task)
    physics = Physics(resolve_pose(BasePose(x, y, yaw, 0.03, 0.0), TrialScenario()))
    physics.look_at(np.array([0.0, -0.075, 0.37]))
    slave = Slave(physics)
    rng = np.random.default_rng(7)
    cup_q = physics.qpos_address("cup_free")
    out = []
    for _ in range(50):
        physics.data.qpos[cup_q : cup_q + 2] = rng.uniform([-0.03, -0.12], [0.08, 0.05])
        physics.data.qvel[:] = 0.0
        cup = physics.in_base(physics.cup_pose())[:3, 3]
        goal = np.eye(4)
        goal[:3, :3] = matrix_from_rpy(np.array([[0.0, 0.0, rng.uniform(-0.4, 0.4)]]))[0]
        goal[:3, 3] = cup + rng.uniform([-0.25, -0.15, 0.10], [-0.08, 0.15, 0.25])
        slave.hold(goal, 0.6)
        T_tcp = physics.in_base(physics.tcp_pose())
        T_cup = physics.in_base(physics.cup_pose())
        out.append((segmentation_frame(physics), T_tcp, T_cup[:3, 3] + [0, 0, 0.045], goal))
    knowledge = scene_knowledge(physics.model)
    physics.close()
    return out, knowledge


def _perception(knowledge, seed: int) -> Perception:
    objects = {
        "gripper": SeenObject(knowledge.gripper),
        "cup": SeenObject(knowledge.cup, cylinder=knowledge.cup_size),
    }
    return Perception(
        PerceptionSettings(), objects, knowledge.table, knowledge.robot, np.random.default_rng(seed)
    )


def test_error_within_spread_and_larger_along_the_ray(states):
    frames, knowledge = states
    perception = _perception(knowledge, 3)
    along, across, z_along, z_across, offset_err, offset_sd = [], [], [], [], [], []
    for frame, T_tcp, cup, goal in frames:
        heading = goal[:3, 0]
        g = perception.estimate(frame, "gripper", goal[:3, 3] - PALM_TO_TCP * heading)
        c = perception.estimate(frame, "cup")
        if g is None or c is None:
            continue
        tcp = g.position + PALM_TO_TCP * heading
        for est, truth, seen in ((tcp, T_tcp[:3, 3], g), (c.position, cup, c)):
            e = est - truth
            a = float(e @ seen.ray)
            along.append(abs(a))
            across.append(float(np.linalg.norm(e - a * seen.ray)))
            z_along.append(a / seen.along_sd)
            z_across.append(across[-1] / seen.across_sd)
        est_off = tcp - c.position
        offset_err.append(float(np.linalg.norm(est_off - (T_tcp[:3, 3] - cup))))
        offset_sd.append(
            math.sqrt(g.along_sd**2 + c.along_sd**2 + 2 * g.across_sd**2 + 2 * c.across_sd**2)
        )
    assert len(offset_err) >= 20  # both seen (the rest: out of view or hidden)
    # within the model's stated spread: rms of the normalised errors ≈ 1 (≤ 1.5;
    # the across part is 2-D)
    assert math.sqrt(np.mean(np.square(z_along))) < 1.5
    assert math.sqrt(np.mean(np.square(z_across) / 2)) < 1.5
    assert np.sqrt(np.mean(np.square(offset_err))) < 1.5 * np.sqrt(np.mean(np.square(offset_sd)))
    # larger along the viewing ray than across it
    assert np.mean(along) > np.mean(across)


def test_noise_free_cup_reading_matches_truth(states):
    """With no spread the cup's position from its seen size is within 1 cm of truth
    when it is wholly visible."""
    frames, knowledge = states
    perception = _perception(knowledge, 0)
    errors = []
    for frame, _, cup, _ in frames:
        reading = perception.measure(frame, "cup")
        if reading is not None:
            ray, dist = reading
            errors.append(np.linalg.norm(frame.T_base_cam[:3, 3] + dist * ray - cup))
    assert len(errors) >= 20
    assert np.median(errors) < 0.01


def test_projection_and_rays_are_inverse():
    seg = np.zeros((180, 240, 2), np.int32)
    T = np.eye(4)
    frame = CameraFrame(np.zeros((0, 0, 3), np.uint8), seg, math.radians(45), T)
    p = np.array([0.1, -0.05, 0.8])
    uv = project(frame, p)
    ray = pixel_rays(frame, uv[None])[0]
    np.testing.assert_allclose(ray, p / np.linalg.norm(p), atol=1e-9)
    assert project(frame, np.array([0.0, 0.0, -1.0])) is None


def test_cylinder_area_side_and_top():
    assert cylinder_area(0.04, 0.09, np.array([1.0, 0.0, 0.0])) == pytest.approx(0.08 * 0.09)
    assert cylinder_area(0.04, 0.09, np.array([0.0, 0.0, -1.0])) == pytest.approx(math.pi * 0.0016)


def test_judging_a_reading_moves_it_by_the_spreads_along_and_across_the_ray():
    """`judge` puts a reading at its distance along the ray, misjudged by `along_sd`·d
    along the ray (half that with the shadow) and `across_sd`·d across it, perpendicular."""
    s = PerceptionSettings()
    perception = Perception(s, {}, (), (), np.random.default_rng(0))
    frame = CameraFrame(np.zeros((0, 0, 3), np.uint8), np.zeros((4, 4, 2)), 1.0, np.eye(4))
    ray, dist = np.array([0.6, 0.0, 0.8]), 1.5
    exact = perception.judge(frame, ray, dist, np.zeros(3)).position
    np.testing.assert_allclose(exact, dist * ray)
    along = perception.judge(frame, ray, dist, np.array([1.0, 0, 0])).position - exact
    np.testing.assert_allclose(along, s.along_sd * dist * ray)
    shadow = perception.judge(frame, ray, dist, np.array([1.0, 0, 0]), shadow=True)
    np.testing.assert_allclose(shadow.position - exact, s.shadow_gain * along)
    across = perception.judge(frame, ray, dist, np.array([0, 1.0, 1.0])).position - exact
    assert abs(across @ ray) < 1e-12
    assert np.linalg.norm(across) == pytest.approx(math.sqrt(2) * s.across_sd * dist)


def test_one_looks_misjudgements_are_shared_between_objects_as_set():
    """Draws of one look are standard normal per component; between two objects the
    along-ray parts correlate by `shared_depth`, the across parts by `shared_across`."""
    s = PerceptionSettings(shared_depth=0.8, shared_across=0.5)
    perception = Perception(s, {}, (), (), np.random.default_rng(3))
    z = np.array([perception.judgement(2) for _ in range(20000)])  # (K, 2, 3)
    np.testing.assert_allclose(z.reshape(-1, 3).std(axis=0), 1.0, atol=0.03)
    corr = [np.corrcoef(z[:, 0, k], z[:, 1, k])[0, 1] for k in range(3)]
    np.testing.assert_allclose(corr, [0.8, 0.5, 0.5], atol=0.03)


def test_shows_is_isin_over_a_segmentation_and_its_object_ids():
    """The lookup table gives `np.isin`'s mask: over a trial's head-camera ids (−1 for
    nothing) against the robot's, the table's, the cup's and no geoms, and for ids beyond every
    geom's (objects of other types)."""
    physics = Physics(resolve_pose(BasePose(-0.6, 0.3, -0.4, 0.03, 0.7), TrialScenario()))
    try:
        known = scene_knowledge(physics.model)
        ids = segmentation_frame(physics).segmentation[..., 0]
    finally:
        physics.close()
    beyond = np.array([[-1, 0, 500], [3, 499, -1]])
    for image in (ids, beyond):
        for geoms in (known.robot, known.table, known.cup, (), (498, 499)):
            members = np.asarray(geoms, int)
            got = shows(image, members)
            np.testing.assert_array_equal(got, np.isin(image, members))
    assert 0 < shows(ids, np.asarray(known.table, int)).sum() < ids.size
    assert shows(beyond, np.array([499])).tolist() == [[False, False, False], [False, True, False]]


def test_masks_and_pixel_coordinates_are_the_plain_ones(rng):
    """`pixels_of`, `pixel_coordinates` and `hidden_in_part`, which look at a mask's box
    only or compare (id, type) pairs as one item, give what the whole-image numpy
    operations give: random segmentations of few ids and types, contiguous and not,
    blobs at the image's edges, empty masks."""
    perception = Perception(PerceptionSettings(), {}, (), (1, 2, 5), rng)
    for k in range(200):
        h, w = rng.integers(1, 30, size=2)
        seg = np.stack([rng.integers(-1, 8, (h, w)), rng.choice([-1, 1, 5], (h, w))], axis=-1)
        seg = seg.astype(np.int32)
        if k % 4 == 3:
            seg = np.asfortranarray(seg)  # not C-contiguous: the plain path
        for geoms in ([3], [0], [7], [2, 4], []):
            geoms = np.asarray(geoms, int)
            mask = pixels_of(seg, geoms)
            expected = np.isin(seg[..., 0], geoms) & (seg[..., 1] == GEOM)
            np.testing.assert_array_equal(mask, expected)
            rows, cols = pixel_coordinates(mask)
            rows0, cols0 = np.nonzero(mask)
            assert rows.dtype == rows0.dtype and rows.tolist() == rows0.tolist()
            assert cols.tolist() == cols0.tolist()
            assert (box_of(mask) is None) == (not mask.any())
            grown = mask.copy()
            grown[1:] |= mask[:-1]
            grown[:-1] |= mask[1:]
            grown[:, 1:] |= mask[:, :-1]
            grown[:, :-1] |= mask[:, 1:]
            robot = np.isin(seg[..., 0], perception.robot_geoms)
            frame = CameraFrame(np.zeros((0, 0, 3), np.uint8), seg, 1.0, np.eye(4))
            assert perception.hidden_in_part(frame, mask) == bool((grown & robot).any())
