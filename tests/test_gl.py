"""The rendering backend: chosen when MUJOCO_GL is unset, a clear error when none works."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np

from sim import gl
from tests.paths import ROOT

HIDDEN = {"MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY"}  # a headless machine, backend unset
ENV = {k: v for k, v in os.environ.items() if k not in HIDDEN} | {"PYTHONPATH": str(ROOT)}


def _itcm_scene(tmp_path, prelude: str = "") -> subprocess.CompletedProcess:
    """`itcm scene --out scene` in a fresh Python without MUJOCO_GL, cwd `tmp_path`."""
    run = "import sys\nfrom itcm.cli import main\nsys.exit(main(['scene', '--out', 'scene']))"
    script = f"{prelude}\n{run}"
    return subprocess.run(
        [sys.executable, "-c", script],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=ENV,
        timeout=120,
    )


NOTES = b"the user's own file\n"


def test_scene_renders_without_mujoco_gl_set(tmp_path):
    """Case 7 of issue 7: `itcm scene` with MUJOCO_GL unset renders (it crashed)."""
    (tmp_path / "notes.txt").write_bytes(NOTES)
    done = _itcm_scene(tmp_path)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "scene" / "head_camera.png").stat().st_size > 10_000
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt", "scene"]  # no log
    assert (tmp_path / "notes.txt").read_bytes() == NOTES


def test_no_working_backend_is_a_clear_error(tmp_path):
    """With libEGL and libOSMesa unloadable, `itcm scene` exits 2 naming both and MUJOCO_GL."""
    hide = """
import ctypes
real = ctypes.CDLL
def cdll(name, *args, **kwargs):
    if name and ("EGL" in name or "OSMesa" in name):
        raise OSError(f"{name}: hidden by the test")
    return real(name, *args, **kwargs)
ctypes.CDLL = cdll
"""
    (tmp_path / "notes.txt").write_bytes(NOTES)
    done = _itcm_scene(tmp_path, hide)
    assert done.returncode == 2, done.stderr
    err = done.stderr
    assert "itcm scene: error: no OpenGL context" in err
    assert "libEGL.so.1: hidden by the test" in err and "OSMesa: none of" in err
    assert "no display for GLFW" in err and "MUJOCO_GL" in err
    assert "Traceback" not in err and "GLFWError" not in err
    assert [p.name for p in tmp_path.iterdir()] == ["notes.txt"]  # nothing written
    assert (tmp_path / "notes.txt").read_bytes() == NOTES


def test_a_set_mujoco_gl_is_kept(monkeypatch):
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    assert gl.choose_backend() == "osmesa"
    assert os.environ["MUJOCO_GL"] == "osmesa"


def test_probes_agree_with_the_backend_in_use():
    """The test session renders with MUJOCO_GL (conftest: egl); its probe finds it working."""
    probe = dict(gl.PROBES)[os.environ["MUJOCO_GL"]]
    assert probe() is None


def test_probing_again_keeps_an_open_renderer_working():
    """EGL has one display per device and process: a probe must not end the renderer's."""
    from sim.physics import Physics

    physics = Physics()
    try:
        before = physics.render(width=64, height=48)
        assert dict(gl.PROBES)[os.environ["MUJOCO_GL"]]() is None
        physics.close()
        physics = Physics()
        np.testing.assert_array_equal(physics.render(width=64, height=48), before)
    finally:
        physics.close()


def test_a_segmentation_renderer_leaves_the_models_visual_settings_as_they_were():
    """Its own small buffer without multisampling is set up for it alone: a renderer
    made after it still gets the model's 1280 × 960, 4-sample buffer."""
    from sim.physics import Physics

    physics = Physics()
    vis = physics.model.vis
    before = (vis.global_.offwidth, vis.global_.offheight, vis.quality.offsamples)
    try:
        seg = gl.segmentation_renderer(physics.model, 48, 64)
        seg.update_scene(physics.data, "head_camera")
        ids = seg.render()
        seg.close()
        assert ids.shape == (48, 64, 2) and (ids[..., 0] >= 0).any()
        assert (vis.global_.offwidth, vis.global_.offheight, vis.quality.offsamples) == before
        big = gl.renderer(physics.model, before[1], before[0])  # the whole buffer still fits
        big.close()
    finally:
        physics.close()


def test_segmentation_of_more_than_255_geoms_is_mujocos():
    """Segment ids ≥ 255 need the image's green byte: a wall of 400 boxes seen whole
    decodes as MuJoCo's own segmentation rendering does, pixel for pixel."""
    import mujoco

    boxes = "".join(
        f'<geom type="box" size="0.024 0.024 0.01" pos="{(i % 20 - 9.5) * 0.05:.3f} '
        f'{(i // 20 - 9.5) * 0.05:.3f} 0"/>'
        for i in range(400)
    )
    model = mujoco.MjModel.from_xml_string(
        f'<mujoco><worldbody><camera name="top" pos="0 0 1.4"/>{boxes}</worldbody></mujoco>'
    )
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    seg = gl.segmentation_renderer(model, 120, 160)
    full = mujoco.Renderer(model, 120, 160)
    try:
        seg.update_scene(data, "top")
        ids = seg.render()
        full.enable_segmentation_rendering()
        full.update_scene(data, "top")
        np.testing.assert_array_equal(ids, full.render())
        assert ids.dtype == np.int32 and ids[..., 0].max() >= 300
    finally:
        seg.close()
        full.close()
