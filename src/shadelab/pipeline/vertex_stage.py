"""The vertex stage: model -> world -> clip for positions, model -> world for normals
(one numba pass over the vertices), and the per-mesh data the pipeline derives once
(polygon normals, centroids, edges)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from ..jit.specialise import call_fast
from .attribute_planes import PlaneKeys, plane_keys
from .setup import new_window, window_vertex
from .work_queue import run_shared, take

__all__ = ["MeshData", "transform_points", "transform_directions", "to_clip", "vertex_stage", "max_offset_squared"]


# Vertices a work item: large enough that a small mesh (the default scene's) is done by
# the calling thread alone, with no hand-off to the pool (tens of microseconds, more than
# its work), small enough that a 16,000-vertex mesh is shared between threads. In parallel because at 4096
# segments (16,000 vertices) the sequential loop cost 0.07 ms a frame more; in a thread
# pool (work_queue.run_shared), not numba's prange, whose parfor lowering cost 1 CPU s
# more of the first compile.
VERTEX_CHUNK = 8192


@njit(cache=True, error_model="numpy", nogil=True)
def _vertex_stage(queue, world_from_model, clip_from_world, normal_scale, positions, normals, p_world, p_clip,
                  n_world, width, height, codes, win_i, win_f):
    m, c = world_from_model, clip_from_world
    n = positions.shape[0]
    chunk = take(queue)
    while chunk * VERTEX_CHUNK < n:
        for i in range(chunk * VERTEX_CHUNK, min(n, (chunk + 1) * VERTEX_CHUNK)):
            x, y, z = positions[i, 0], positions[i, 1], positions[i, 2]
            for r in range(3):
                p_world[i, r] = m[r, 0] * x + m[r, 1] * y + m[r, 2] * z + m[r, 3]
            wx, wy, wz = p_world[i, 0], p_world[i, 1], p_world[i, 2]
            for r in range(4):
                p_clip[i, r] = c[r, 0] * wx + c[r, 1] * wy + c[r, 2] * wz + c[r, 3]
            nx, ny, nz = normals[i, 0], normals[i, 1], normals[i, 2]
            # Rotation times uniform scale: the inverse transpose is the matrix itself up to
            # scale. One factor for all vertices, not a per-vertex renormalisation: lengths
            # carry the generatrix weights (tessellate.py), as with OpenGL's normal matrix.
            ax = m[0, 0] * nx + m[0, 1] * ny + m[0, 2] * nz
            ay = m[1, 0] * nx + m[1, 1] * ny + m[1, 2] * nz
            az = m[2, 0] * nx + m[2, 1] * ny + m[2, 2] * nz
            n_world[i, 0], n_world[i, 1], n_world[i, 2] = ax * normal_scale, ay * normal_scale, az * normal_scale
            window_vertex(p_clip, i, width, height, codes, win_i, win_f)  # for the set-up, while the vertex is at hand
        chunk = take(queue)


def vertex_stage(world_from_model, clip_from_world, positions, normals, width: int, height: int):
    """(p_world (N, 3), p_clip (N, 4), n_world (N, 3), window) of the mesh's render
    vertices in a width x height sample grid: window holds each vertex's outcode and
    projection for the set-up (setup.window_vertex). n_world keeps the lengths of
    ``normals`` (unit normals stay unit)."""
    n = len(positions)
    p_world, p_clip, n_world = np.empty((n, 3)), np.empty((n, 4)), np.empty((n, 3))
    window = new_window(n)
    normal_scale = 1.0 / float(np.linalg.norm(world_from_model[:3, 0]))  # 1 / the uniform scale
    run_shared(_vertex_stage, -(-n // VERTEX_CHUNK), world_from_model, clip_from_world, normal_scale, positions,
               normals, p_world, p_clip, n_world, width, height, *window)
    return p_world, p_clip, n_world, window


def transform_points(m: np.ndarray, p: np.ndarray) -> np.ndarray:
    """(n, 3) points through the 4x4 affine matrix m."""
    return p @ m[:3, :3].T + m[:3, 3]


@njit(cache=True, error_model="numpy", nogil=True)
def _transform_directions(m, d, out):
    for i in range(d.shape[0]):
        x, y, z = d[i, 0], d[i, 1], d[i, 2]
        ax = m[0, 0] * x + m[0, 1] * y + m[0, 2] * z
        ay = m[1, 0] * x + m[1, 1] * y + m[1, 2] * z
        az = m[2, 0] * x + m[2, 1] * y + m[2, 2] * z
        length = math.sqrt(ax * ax + ay * ay + az * az)
        out[i, 0], out[i, 1], out[i, 2] = ax / length, ay / length, az / length


def transform_directions(m: np.ndarray, d: np.ndarray) -> np.ndarray:
    """(n, 3) unit directions through m's linear part (a rotation times a uniform scale,
    so the inverse transpose is the matrix itself up to scale), renormalised.

    One numba loop: a curved body has a polygon per triangle, and numpy's product, norm
    and division over its 62,000 face normals (an ellipsoid at tolerance 1e-4) took 2 ms a
    frame on an idle core, and 10-40 ms on a busy machine, where OpenBLAS's threads for
    the product wait for a core."""
    out = np.empty((len(d), 3))
    call_fast(_transform_directions, np.ascontiguousarray(m, np.float64), np.ascontiguousarray(d, np.float64), out)
    return out


@njit(cache=True, error_model="numpy", nogil=True)
def max_offset_squared(points, origin):
    """The largest squared distance of the (n, 3) points from ``origin`` (0 for none)."""
    best = 0.0
    ox, oy, oz = origin[0], origin[1], origin[2]
    for i in range(points.shape[0]):
        dx, dy, dz = points[i, 0] - ox, points[i, 1] - oy, points[i, 2] - oz
        best = max(best, dx * dx + dy * dy + dz * dz)
    return best


def to_clip(clip_from_world: np.ndarray, p_world: np.ndarray) -> np.ndarray:
    """(n, 4) clip coordinates of (n, 3) world points."""
    return p_world @ clip_from_world[:, :3].T + clip_from_world[:, 3]


@dataclass(frozen=True, eq=False)
class MeshData:
    """What the pipeline derives from a Mesh once: polygon planes and centroids (model
    space), polygon edges with their faces, the centre and bounding radius."""

    mesh: object
    polygon_normals: np.ndarray
    polygon_centroids: np.ndarray
    edges: np.ndarray
    edge_faces: np.ndarray
    centre: np.ndarray
    radius: float
    _keys: dict = field(default_factory=dict, repr=False)

    def plane_keys(self, weighted: bool) -> PlaneKeys:
        """The PlaneKeys (attribute_planes.py) for the mesh's weighted interpolation
        normals (``weighted``) or its unit normals."""
        keys = self._keys.get(weighted)
        if keys is None:
            mesh = self.mesh
            # a normal field (the torus's tube) is evaluated per pixel where the weighted normals are (Frame.normal_field)
            field = mesh.normal_field.triangles if weighted and mesh.normal_field is not None else None
            keys = self._keys[weighted] = plane_keys(mesh, mesh.interpolation_normals if weighted else mesh.normals,
                                                     field)
        return keys

    @classmethod
    def of(cls, mesh, centre) -> "MeshData":
        idx, off = mesh.polygon_indices, mesh.polygon_offsets
        p = mesh.positions[idx]
        q = mesh.positions[idx[mesh.polygon_next]]
        # Newell's method: the exact plane normal of a planar polygon, robust for slivers.
        newell = np.stack([(p[:, 1] - q[:, 1]) * (p[:, 2] + q[:, 2]),
                           (p[:, 2] - q[:, 2]) * (p[:, 0] + q[:, 0]),
                           (p[:, 0] - q[:, 0]) * (p[:, 1] + q[:, 1])], axis=1)
        normals = np.add.reduceat(newell, off[:-1], axis=0)
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        centroids = np.add.reduceat(p, off[:-1], axis=0) / np.diff(off)[:, None]
        edges, faces = mesh.edges
        radius = float(np.linalg.norm(mesh.positions - centre, axis=1).max())
        return cls(mesh, normals, centroids, edges, faces, np.asarray(centre, dtype=float), radius)
