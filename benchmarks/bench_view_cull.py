"""The segmentation's view cull against the whole scene, on frames of real trials.

Runs a small experiment (`--participants 1 --practice 1 --reps 1`, 6 trials), keeps
every `--every`-th head-camera state, and renders each as the whole scene and as the
cull leaves it. It prints how many frames differ from the whole scene's (target 0),
also when the view is judged from the scene's first eye camera alone (and so with
bounding spheres only, as the previous release's cull did: MuJoCo draws from the mean
of the two eyes), the geoms
left out per frame by the bounding spheres alone and with the meshes' hulls, and
the CPU milliseconds per frame whole and culled. Exits non-zero when a culled frame
differs.

Run: `.venv/bin/python benchmarks/bench_view_cull.py [--map out/demo/map.itcm.npz]`.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from itcm.cli import main as itcm
from sim import physics
from sim.physics import HEAD_CAMERA, Physics
from sim.view_cull import ViewCull


def capture(map_path: str, every: int) -> tuple[list[np.ndarray], Physics]:
    """Every `every`-th state at which a trial rendered its head camera, and a scene."""
    states: list[np.ndarray] = []
    seen: list[Physics] = []
    render = physics.Physics.render_segmentation

    def keep(self: Physics, camera: str = HEAD_CAMERA) -> np.ndarray:
        if not seen:
            seen.append(self)
        if (len(states) * every) <= keep.calls:
            states.append(self.get_state())
        keep.calls += 1
        return render(self, camera)

    keep.calls = 0
    physics.Physics.render_segmentation = keep
    try:
        with tempfile.TemporaryDirectory() as tmp:
            size = ["--participants", "1", "--practice", "1", "--reps", "1", "--workers", "1"]
            out = str(Path(tmp) / "e")
            code = itcm(["experiment", "--map", map_path, "--out", out, "--no-films", *size])
            if code != 0:
                sys.exit(code)
    finally:
        physics.Physics.render_segmentation = render
    return states, Physics(seen[0].settings)


def run() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--map", default="out/demo/map.itcm.npz", help="ITCM of the conditions")
    p.add_argument("--every", type=int, default=7, help="keep every n-th frame")
    args = p.parse_args()
    states, scene = capture(args.map, args.every)
    scene.set_state(states[0])
    scene.render_segmentation()
    seg = scene._segmentation
    cam = scene.settings.camera
    aspect = cam.width / cam.height
    cull, spheres = ViewCull(scene.model), ViewCull(scene.model)
    spheres.hull_of[:] = -1
    differ = {"mean of the eyes": 0, "first eye alone": 0, "first eye, spheres only": 0}
    left = {"spheres": 0, "spheres and hulls": 0}
    cpu = {"whole": 0.0, "culled": 0.0}
    for state in states:
        scene.set_state(state)
        seg.update_scene(scene.data, HEAD_CAMERA)
        t = time.process_time()
        whole = seg.render().copy()
        cpu["whole"] += time.process_time() - t
        t = time.process_time()
        culled = scene.render_segmentation()
        cpu["culled"] += time.process_time() - t
        differ["mean of the eyes"] += int((culled != whole).any())
        seg.update_scene(scene.data, HEAD_CAMERA)
        left["spheres and hulls"] += cull(seg.scene, scene.data, aspect)
        seg.update_scene(scene.data, HEAD_CAMERA)
        left["spheres"] += spheres(seg.scene, scene.data, aspect)
        for judged, by in (("first eye alone", cull), ("first eye, spheres only", spheres)):
            seg.update_scene(scene.data, HEAD_CAMERA)
            second = seg.scene.camera[1].pos.copy()
            seg.scene.camera[1].pos[:] = seg.scene.camera[0].pos  # judged by the first eye
            by(seg.scene, scene.data, aspect)
            seg.scene.camera[1].pos[:] = second  # and drawn from both, as MuJoCo draws
            differ[judged] += int((seg.render() != whole).any())
    n = len(states)
    print(f"{n} head-camera frames of 6 trials ({cam.width} × {cam.height})")
    for judged, k in differ.items():
        print(f"  view judged from the {judged}: {k} of {n} frames differ from the whole scene's")
    for by, k in left.items():
        print(f"  geoms left out by the {by}: {k / n:.1f} a frame")
    for how, s in cpu.items():
        print(f"  {how}: {s / n * 1e3:.2f} CPU ms a frame")
    return 1 if differ["mean of the eyes"] else 0


if __name__ == "__main__":
    sys.exit(run())
