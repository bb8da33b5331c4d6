"""What a head-camera segmentation frame costs, and what coarser robot meshes would save.

Takes every `--every`-th state at which 6 trials of a small experiment rendered the
head camera (`bench_view_cull.capture`) and renders each state's segmentation
(`Physics.render_segmentation`, the view cull included) four ways, alternated
`--rounds` times (the machine's speed drifts within minutes):

- whole: the scene as the trials draw it;
- hull meshes: every mesh drawn as its convex hull (scipy's Qhull; the robot's
  meshes have ~92,000 triangles, their hulls ~16,000), the coarsest a mesh can be
  and keep its extent;
- no meshes: the robot's meshes left out, the lower bound of any coarsening;
- nothing: every geom left out (the frame's fixed cost: the scene update, the cull,
  clearing, reading back and decoding the pixels).

Prints each way's median CPU ms a frame (the process's CPU, rasteriser threads
included) with its range over the rounds, and how many pixels the hull meshes
change (a segment other than the whole frame's).

Run: `.venv/bin/python benchmarks/bench_frame_parts.py [--map out/demo/map.itcm.npz]
[--every 5] [--rounds 5]`.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable

import mujoco
import numpy as np
from bench_view_cull import capture
from scipy.spatial import ConvexHull

from sim import view_cull
from sim.physics import Physics

_MESH, _NONE = mujoco.mjtGeom.mjGEOM_MESH, mujoco.mjtGeom.mjGEOM_NONE


def hull_meshes(scene: Physics) -> Physics:
    """A copy of `scene` whose meshes are drawn as their convex hulls.

    Each mesh's faces in the compiled model are replaced, in place, by its hull's
    (faces wound outwards) over the same vertices, before the renderer uploads them;
    the geoms, their frames and the collision data are unchanged.
    """
    hulled = Physics(scene.settings)
    model = hulled.model
    for mesh in range(model.nmesh):
        start, count = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
        vertices = model.mesh_vert[start : start + count].astype(float)  # (V, 3) [m]
        faces = ConvexHull(vertices).simplices  # (F, 3) into vertices
        a, b, c = (vertices[faces[:, i]] for i in range(3))
        centre = vertices[np.unique(faces)].mean(axis=0)
        inward = np.einsum("ij,ij->i", np.cross(b - a, c - a), a - centre) < 0
        faces[inward] = faces[inward][:, ::-1]
        first = model.mesh_faceadr[mesh]
        model.mesh_face[first : first + len(faces)] = faces
        model.mesh_facenormal[first : first + len(faces)] = 0  # no lighting in the pass
        model.mesh_facenum[mesh] = len(faces)
    return hulled


def frame_ms(scene: Physics, states: list[np.ndarray], leave_out: Callable) -> float:
    """Mean CPU ms of `scene.render_segmentation` over `states`, with the scene's geoms
    for which `leave_out(geom)` holds left out after the view cull."""
    cull = view_cull.ViewCull.__call__

    def culled(self, s: mujoco.MjvScene, data: mujoco.MjData, aspect: float) -> int:
        n = cull(self, s, data, aspect)
        for g in s.geoms[: s.ngeom]:
            if leave_out(g):
                g.type = _NONE
        return n

    view_cull.ViewCull.__call__ = culled
    try:
        start = time.process_time()
        for state in states:
            scene.set_state(state)
            scene.render_segmentation()
        return (time.process_time() - start) / len(states) * 1e3
    finally:
        view_cull.ViewCull.__call__ = cull


def changed_pixels(whole: Physics, hulled: Physics, states: list[np.ndarray]) -> float:
    """The fraction of pixels whose (object id, type) the hull meshes change."""
    changed = total = 0
    for state in states:
        whole.set_state(state)
        hulled.set_state(state)
        a, b = whole.render_segmentation(), hulled.render_segmentation()
        changed += int((a != b).any(axis=-1).sum())
        total += a.shape[0] * a.shape[1]
    return changed / total


def run() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--map", default="out/demo/map.itcm.npz", help="ITCM of the conditions")
    p.add_argument("--every", type=int, default=5, help="keep every n-th frame")
    p.add_argument("--rounds", type=int, default=5)
    args = p.parse_args()
    states, whole = capture(args.map, args.every)
    hulled = hull_meshes(whole)
    faces = " → ".join(str(int(s.model.mesh_facenum.sum())) for s in (whole, hulled))
    print(f"{len(states)} head-camera frames of 6 trials; mesh triangles {faces}")
    ways = {
        "whole": (whole, lambda g: False),
        "hull meshes": (hulled, lambda g: False),
        "no meshes": (whole, lambda g: g.type == _MESH),
        "nothing": (whole, lambda g: True),
    }
    for scene, _ in ways.values():
        scene.set_state(states[0])
        scene.render_segmentation()  # the renderer made before timing
    ms: dict[str, list[float]] = {way: [] for way in ways}
    for _ in range(args.rounds):
        for way, (scene, leave_out) in ways.items():
            ms[way].append(frame_ms(scene, states, leave_out))
    base = float(np.median(ms["whole"]))
    for way, values in ms.items():
        median = float(np.median(values))
        print(
            f"  {way}: {median:.2f} CPU ms a frame ({min(values):.2f}–{max(values):.2f}), "
            f"{median / base:.0%} of the whole frame's"
        )
    print(f"  pixels the hull meshes change: {changed_pixels(whole, hulled, states):.1%}")
    return 0


if __name__ == "__main__":
    sys.exit(run())
