"""Leaving out of a scene the geoms that cover no pixel of its camera's image.

A segmentation or depth frame (no lighting, so no shadow falls into view from outside
it) is the same, pixel for pixel, without the geoms that lie wholly outside the view
frustum, and software GL then skips their triangles: the robot's base alone has 21,000,
its shoulder link 20,000. A geom lies wholly outside when its bounding sphere does, or,
for a mesh, when every vertex of its convex hull lies beyond one and the same plane of
the frustum (a convex polytope beyond a plane holds the whole mesh beyond it).
"""

from __future__ import annotations

import contextlib
import math

import mujoco
import numpy as np
from scipy.spatial import ConvexHull, QhullError

from itcm.transforms import cross

# plain ints: comparing a scene geom's field with the enum costs ~1 µs a geom
_OBJ_GEOM, _GEOM_NONE = int(mujoco.mjtObj.mjOBJ_GEOM), int(mujoco.mjtGeom.mjGEOM_NONE)
_GEOM_MESH = int(mujoco.mjtGeom.mjGEOM_MESH)
_MARGIN = 1e-6  # [m] beyond a plane by more than this (the scene's geoms are float32)


def frustum_planes(camera: mujoco.MjvGLCamera, aspect: float) -> tuple[np.ndarray, np.ndarray]:
    """The five planes bounding what a perspective `camera` sees (four sides and the
    near plane; MuJoCo's cameras are symmetric), `aspect` = width / height.

    Returns:
        normals (5, 3): unit outward normals in the world; offsets (5,): a point p
        [m] lies beyond plane i by `normals[i] @ (p - camera.pos) + offsets[i]` [m].
    """
    forward = np.asarray(camera.forward, float)
    up = np.asarray(camera.up, float)
    axes = np.array([cross(forward, up), up, forward])  # (3, 3) rows: right, up, forward
    ty = camera.frustum_top / camera.frustum_near  # tan of the half field of view
    tx = ty * aspect
    cx, cy = 1.0 / math.hypot(1.0, tx), 1.0 / math.hypot(1.0, ty)
    in_camera = np.array(  # the unit normals in the camera's (right, up, forward) axes
        [[0, 0, -1], [cx, 0, -tx * cx], [-cx, 0, -tx * cx], [0, cy, -ty * cy], [0, -cy, -ty * cy]]
    )
    return in_camera @ axes, np.array([camera.frustum_near, 0.0, 0.0, 0.0, 0.0])


class ViewCull:
    """The frustum cull of one model's scenes: each geom's bounding sphere, and each
    mesh geom's convex hull (its mesh's vertices, in the geom's frame, found once
    here for each mesh: a robot link's visual and collision geoms share theirs).

    Args:
        model: the model whose scenes are culled.
    """

    def __init__(self, model: mujoco.MjModel) -> None:
        self.rbound = model.geom_rbound.copy()
        self.hull_of = np.full(model.ngeom, -1)  # geom id → its mesh's hull, -1: no mesh
        meshes = np.flatnonzero(model.geom_type == _GEOM_MESH)
        self.hull_of[meshes] = model.geom_dataid[meshes]
        self.hulls = []  # per mesh: its hull's vertices (3, k) [m], rows x, y, z
        for mesh in range(model.nmesh):
            start = model.mesh_vertadr[mesh]
            vertices = model.mesh_vert[start : start + model.mesh_vertnum[mesh]].astype(float)
            with contextlib.suppress(QhullError):  # flat or degenerate: all vertices
                vertices = vertices[ConvexHull(vertices).vertices]
            self.hulls.append(np.ascontiguousarray(vertices.T))

    def __call__(self, scene: mujoco.MjvScene, data: mujoco.MjData, aspect: float) -> int:
        """Leave out of `scene` (updated from `data`) every model geom wholly outside
        the view frustum of the camera `mjr_render` draws a mono scene with, the mean
        of `scene.camera[0]` and `[1]` (the two eyes, the model's `ipd` apart), for an
        image of `aspect` = width / height; returns how many were left out. A geom is
        left out by making its scene entry `mjGEOM_NONE`, which `mjr_render` draws as
        nothing. Infinite planes (bounding radius 0) are always kept.
        """
        geoms = [g for g in scene.geoms[: scene.ngeom] if g.objtype == _OBJ_GEOM]
        if not geoms:
            return 0
        camera = mujoco.mjv_averageCamera(scene.camera[0], scene.camera[1])
        normals, offsets = frustum_planes(camera, aspect)
        ids = np.array([g.objid for g in geoms])
        beyond = (data.geom_xpos[ids] - np.asarray(camera.pos, float)) @ normals.T + offsets
        r = self.rbound[ids]
        outside = (beyond > r[:, None] + _MARGIN).any(axis=1)  # (n,) by the sphere
        hull = self.hull_of[ids]
        check = np.flatnonzero(~outside & (hull >= 0))  # meshes whose sphere is in view
        if check.size:
            R = data.geom_xmat[ids[check]].reshape(-1, 3, 3)
            outside[check] = self._hulls_outside(hull[check], R, normals, beyond[check])
        outside &= r > 0
        left_out = np.flatnonzero(outside).tolist()
        for i in left_out:
            geoms[i].type = _GEOM_NONE
        return len(left_out)

    def _hulls_outside(
        self, hulls: np.ndarray, R: np.ndarray, normals: np.ndarray, origin: np.ndarray
    ) -> np.ndarray:
        """(k,) whether each of the hulls (k,) lies wholly beyond one of the planes with
        unit `normals` (5, 3), its geom turned by R (k, 3, 3) in the world, the geom
        frame's origin `origin` (k, 5) [m] beyond each plane."""
        local = normals @ R  # (k, 5, 3) the planes' normals in each geom's frame
        return np.array(
            [
                ((n @ self.hulls[h]).min(axis=1) + o > _MARGIN).any()
                for h, n, o in zip(hulls, local, origin, strict=True)
            ]
        )
