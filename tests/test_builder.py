"""Map generation: vectorised steps against plain loops, cell centres, bad recordings."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from itcm.build_settings import BuildSettings
from itcm.builder import build_map
from itcm.errors import InvalidRecording, InvalidSetting
from itcm.grid import Grid
from itcm.robot import TCP_FRAME
from itcm.scores import joint_limit_penalty, manipulability, visibility
from itcm.scoring import view_cone
from itcm.settings import from_dict
from itcm.transforms import rigid_inverse

HEIGHT = 0.41


def samples_at_height(kin, rng, n, height=HEIGHT, spread=0.02):
    """n random in-limit arm samples, each with the lift that puts its TCP at
    height ± spread [m] (the lift moves the TCP straight up)."""
    q = rng.uniform(kin.arm_lower, kin.arm_upper, (8 * n, 7))
    z0 = kin.fk(TCP_FRAME, q, 0.0)[:, 2, 3]
    lift = height - z0 + rng.uniform(-spread, spread, 8 * n)
    ok = (lift >= kin.lift_limits[0]) & (lift <= kin.lift_limits[1])
    assert ok.sum() >= n
    return q[ok][:n], lift[ok][:n]


def reference_build(q, lift, kin, settings):
    """The map generation written out per sample, with plain loops."""
    grid = settings.map_grid()
    cone = view_cone(kin, settings)
    cam = kin.camera_position_shoulder()
    best: dict[tuple[int, ...], tuple[float, int, np.ndarray]] = {}
    in_band = [
        i
        for i in range(len(q))
        if abs(kin.fk(TCP_FRAME, q[i], lift[i])[2, 3] - settings.reference_height) <= grid.step / 2
    ]
    ref_lift = sorted(lift[i] for i in in_band)[(len(in_band) - 1) // 2]
    for i in in_band:
        T = kin.fk(TCP_FRAME, q[i], lift[i])
        raised = np.eye(4)
        raised[2, 3] = lift[i] - ref_lift  # the base at the reference lift, raised
        T_inv = np.linalg.inv(T) @ raised
        cell = grid.cells(T_inv[None])[0]
        centre = grid.centres(cell[None])[0]
        d_t = np.linalg.norm(T_inv[:3, 3] - centre[:3, 3]) / (math.sqrt(3) * grid.step / 2)
        angle = (
            Rotation.from_matrix(centre[:3, :3]).inv() * Rotation.from_matrix(T_inv[:3, :3])
        ).magnitude()
        d_r = min(angle / (math.sqrt(3) * grid.rot_step / 2), 1.0)
        c = (1 - d_t) * (1 - d_r) if settings.nearest == "closeness" else -d_t * d_r
        key = tuple(int(v) for v in cell)
        if key not in best or c > best[key][0]:
            best[key] = (c, i, T)
    cells, w_c, vis = [], [], []
    lo, hi = kin.arm_lower, kin.arm_upper
    for key, (_, i, T) in best.items():
        J = kin.arm_jacobian(q[i][None], TCP_FRAME, lift[i])[0]
        sigma = np.linalg.svd(J, compute_uv=False)
        prod = 1.0
        for j in range(7):
            prod *= (q[i, j] - lo[j]) * (hi[j] - q[i, j]) / (hi[j] - lo[j]) ** 2
        w_c.append(sigma[-1] / sigma[0] * (1 - math.exp(-settings.penalty_k * prod)))
        d = T[:3, 3] - kin.shoulder_position(lift[i]) - cam
        yaw = math.atan2(d[1], d[0])
        pitch = math.atan(d[2] / math.hypot(d[0], d[1]))
        parts = []
        for a, lb, ub, goal in (
            (yaw, cone.yaw_lower, cone.yaw_upper, cone.yaw_goal),
            (pitch, cone.pitch_lower, cone.pitch_upper, cone.pitch_goal),
        ):
            parts.append(max(0.0, 1 - abs((a - goal) / (ub - goal))) if lb <= a <= ub else 0.0)
        vis.append(sum(parts) / 2)
        cells.append(key)
    w_c, vis = np.array(w_c), np.array(vis)
    manip = (w_c - w_c.min()) / (w_c.max() - w_c.min())
    visib = (vis - vis.min()) / (vis.max() - vis.min())
    return {c: (m, v) for c, m, v in zip(cells, manip, visib, strict=True)}


@pytest.fixture(scope="module")
def built(kin):
    rng = np.random.default_rng(7)
    q, lift = samples_at_height(kin, rng, 3000)
    # A few off-height samples too: the height filter must drop exactly these.
    q_off, lift_off = samples_at_height(kin, rng, 200, height=HEIGHT + 0.2)
    q, lift = np.concatenate([q, q_off]), np.concatenate([lift, lift_off])
    settings = BuildSettings()
    return q, lift, settings, build_map(q, lift, kin, settings, sources=("a.bag", "b.bag"))


@pytest.mark.parametrize(
    "settings",
    [
        BuildSettings(),
        BuildSettings(grid=Grid(step=0.3, rot_step=math.pi / 2)),
        BuildSettings(grid=Grid(step=0.3, rot_step=math.pi / 2), nearest="distance_product"),
    ],
    ids=["default-grid", "coarse-grid", "coarse-grid-literal-rule"],
)
def test_build_equals_the_plain_loop_reference(kin, built, settings):
    q, lift, _, _ = built
    part = slice(2400, 3200)  # 600 samples at the height, 200 above it
    ref = reference_build(q[part], lift[part], kin, settings)
    m = build_map(q[part], lift[part], kin, settings)
    assert m.meta.n_kept == 600
    # The coarse grid puts two or more samples in a cell: the selection really selects.
    assert len(m) <= (600 if settings.grid.step == 0.05 else 500)
    assert sorted(ref) == [tuple(c) for c in m.cells.tolist()]
    for c, manip, visib in zip(m.cells.tolist(), m.manip, m.visib, strict=True):
        assert (manip, visib) == pytest.approx(ref[tuple(c)], abs=1e-9)
    np.testing.assert_allclose(m.score, (m.manip + m.visib) / 2, atol=1e-15)


def test_build_on_samples_at_height(kin, built):
    q, lift, _, m = built
    assert m.meta.n_samples == 3200
    assert m.meta.n_kept == 3000
    assert 0 < len(m) <= 3000
    assert m.meta.sources == ("a.bag", "b.bag")
    assert m.meta.robot_hash == kin.model_hash
    assert m.meta.lift == np.sort(lift[:3000])[1499]  # the lower median: a recorded lift
    assert m.meta.kind == "itcm"
    assert m.meta.settings["grid"]["step"] == 0.05
    assert m.grid.z_origin == -HEIGHT
    for name in ("manip", "visib"):
        a = getattr(m, name)
        assert a.min() == 0.0 and a.max() == 1.0
    assert np.all((m.score >= 0) & (m.score <= 1))
    # Every kept pose is a recorded sample's inverse TCP pose at the task height, its
    # base raised by the sample's lift above the reference lift.
    all_T = rigid_inverse(kin.fk(TCP_FRAME, q, lift))
    all_T[:, :3, 3] += all_T[:, :3, 2] * (lift - m.meta.lift)[:, None]
    match = np.abs(all_T[None, :, :3, 3] - m.T_tcp_base[:50, None, :3, 3]).max(axis=2).min(axis=1)
    assert match.max() < 1e-12


def test_kept_samples_lie_within_half_a_step_of_their_cell_centre(built):
    *_, m = built
    np.testing.assert_array_equal(m.grid.cells(m.T_tcp_base), m.cells)
    offset = np.abs(m.T_tcp_base[:, :3, 3] - m.centres()[:, :3, 3])
    assert np.all(offset <= m.grid.step / 2 + 1e-12)
    mean = offset.mean(axis=0)
    np.testing.assert_allclose(m.meta.centre_error, mean, rtol=1e-12)
    # Uniform samples in a cell would average step/4 = 12.5 mm per axis.
    assert np.all(mean < m.grid.step / 4 + 0.002)
    print(f"mean |offset| to the cell centre [mm]: x, y, z = {np.round(1e3 * mean, 2)}")


def test_reference_height_is_layer_zero_of_a_level_tcp(kin):
    settings = BuildSettings(reference_height=0.5)
    T = np.eye(4)
    T[2, 3] = 0.5  # a level TCP at the reference height: the base is 0.5 m below it
    cell = settings.map_grid().cells(rigid_inverse(T[None]))[0]
    assert cell[2] == 0


def test_build_settings_from_toml_table():
    s = from_dict(
        BuildSettings,
        {"reference_height": 0.6, "penalty_k": 7, "grid": {"step": 0.1}},
        "build",
    )
    assert s.reference_height == 0.6 and s.penalty_k == 7.0 and s.grid.step == 0.1
    assert s.map_grid().z_origin == -0.6
    with pytest.raises(InvalidSetting, match="unknown"):
        from_dict(BuildSettings, {"height": 0.4}, "build")
    with pytest.raises(InvalidSetting, match="z_origin"):
        BuildSettings(grid=Grid(z_origin=0.3))
    with pytest.raises(InvalidSetting, match="penalty_k"):
        BuildSettings(penalty_k=0.0)


def test_bad_recordings_are_refused_clearly(kin, rng):
    q, lift = samples_at_height(kin, rng, 50)
    nan = q.copy()
    nan[17, 2] = np.nan
    with pytest.raises(InvalidRecording, match=r"arm_3_joint is nan at sample 17"):
        build_map(nan, lift, kin)
    bad_lift = lift.copy()
    bad_lift[4] = np.inf
    with pytest.raises(InvalidRecording, match=r"torso_lift_joint is inf at sample 4"):
        build_map(q, bad_lift, kin)
    out = q.copy()
    out[9, 3] = kin.arm_upper[3] + 0.02
    with pytest.raises(
        InvalidRecording,
        match=r"arm_4_joint = 2\.37619 at sample 9 is outside its limits \[-0\.392699, 2\.35619\]",
    ):
        build_map(out, lift, kin)
    # Within the tolerance (a servo's overshoot) it is accepted; with the check off,
    # anything finite goes.
    out[9, 3] = kin.arm_upper[3] + 0.0066
    build_map(out, lift, kin)
    out[9, 3] = kin.arm_upper[3] + 0.02
    build_map(out, lift, kin, dataclasses.replace(BuildSettings(), check_limits=False))
    with pytest.raises(InvalidRecording, match="no samples"):
        build_map(np.zeros((0, 7)), np.zeros(0), kin)
    with pytest.raises(InvalidRecording, match=r"\(N, 7\)"):
        build_map(q[:, :6], lift, kin)
    with pytest.raises(InvalidRecording, match=r"lift samples must be \(50,\)"):
        build_map(q, lift[:10], kin)
    high, lift_high = samples_at_height(kin, rng, 20, height=0.9)
    with pytest.raises(InvalidRecording, match=r"0\.41 ± 0\.025 m.*span \[0\.8\d+, 0\.9\d+\] m"):
        build_map(high, lift_high, kin)


def test_one_cell_map_keeps_its_raw_scores(kin, rng):
    q, lift = samples_at_height(kin, rng, 1)
    m = build_map(q, lift, kin)
    assert len(m) == 1
    J = kin.arm_jacobian(q, TCP_FRAME, lift)
    w_c = manipulability(J) * joint_limit_penalty(q, kin.arm_lower, kin.arm_upper)
    p_sh = kin.fk(TCP_FRAME, q, lift)[:, :3, 3] - kin.shoulder_position(lift)
    visib = visibility(p_sh, kin.camera_position_shoulder(), view_cone(kin, BuildSettings()))
    assert m.manip[0] == pytest.approx(w_c[0], rel=1e-12)
    assert m.visib[0] == pytest.approx(visib[0], rel=1e-12)
    assert m.score[0] == pytest.approx((w_c[0] + visib[0]) / 2, rel=1e-12)
    assert m.manip[0] < 1.0
