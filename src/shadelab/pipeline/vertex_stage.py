"""The vertex stage (NumPy): model -> world -> clip for positions, model -> world for
normals, and the per-mesh data the pipeline derives once (polygon normals, centroids)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["MeshData", "transform_points", "transform_directions", "to_clip"]


def transform_points(m: np.ndarray, p: np.ndarray) -> np.ndarray:
    """(n, 3) points through the 4x4 affine matrix m."""
    return p @ m[:3, :3].T + m[:3, 3]


def transform_directions(m: np.ndarray, d: np.ndarray) -> np.ndarray:
    """(n, 3) unit directions through m's linear part (a rotation times a uniform scale,
    so the inverse transpose is the matrix itself up to scale), renormalised."""
    out = d @ m[:3, :3].T
    return out / np.linalg.norm(out, axis=1, keepdims=True)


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

    @classmethod
    def of(cls, mesh, centre) -> "MeshData":
        idx, off = mesh.polygon_indices, mesh.polygon_offsets
        p = mesh.positions[idx]
        nxt = np.arange(len(idx)) + 1
        nxt[off[1:] - 1] = off[:-1]
        q = mesh.positions[idx[nxt]]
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
