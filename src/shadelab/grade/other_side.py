"""The other side of the cut: the small cone holding the apex, as a Mesh the renderer can
draw (Renderer.frame_for(scene, mesh=...)), at the polyhedron's own rim angles.

Its side is the fan of triangles (apex, T_i, T_i+1) with the cone's analytic normals at
the rim; the apex copies carry, in ``interpolation_normals``, a zero normal, so that
per-pixel interpolation gives at a point beta n_i + gamma n_i+1, constant along each
generatrix (the weighted-normal idea of geometry/tessellate.py carried to the apex); in
``normals`` they carry the unit mean of the two rim normals. The cut face is now this
piece's bottom: its outward normal is minus the kept body's cap normal.
"""
from __future__ import annotations

import numpy as np

from ..geometry import Mesh

__all__ = ["apex_piece", "reversed_winding"]


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _orient(tri: np.ndarray, positions: np.ndarray, outward: np.ndarray) -> np.ndarray:
    """Triangles turned counter-clockwise seen from outside (their normal along ``outward``)."""
    p = positions[tri]
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    flip = np.einsum("ij,ij->i", n, outward) < 0
    tri = tri.copy()
    tri[flip] = tri[flip][:, ::-1]
    return tri


def apex_piece(body, mesh) -> Mesh:
    """The part of ``body``'s cone on the apex's side of its cut, with ``mesh``'s rim angles."""
    t = np.asarray(mesh.angles, float)
    n = len(t)
    top = body.top_point(t)
    apex = np.array([0.0, 0.0, body.height])
    lateral = body.lateral_normal(t)
    cap_n = -np.asarray(body.cap_normal, float)
    nxt = (np.arange(n) + 1) % n
    positions = np.concatenate([top, top, np.repeat(apex[None], n, axis=0)])
    apex_unit = _unit(lateral + lateral[nxt])
    normals = np.concatenate([np.repeat(cap_n[None], n, axis=0), lateral, apex_unit])
    weighted = normals.copy()
    weighted[2 * n:] = 0.0
    # The cut face: a fan from vertex 0; the sides: one triangle per segment.
    cap_tri = np.stack([np.zeros(n - 2, np.int64), np.arange(1, n - 1), np.arange(2, n)], axis=1)
    cap_tri = _orient(cap_tri, positions, np.repeat(cap_n[None], n - 2, axis=0))
    side_tri = np.stack([2 * n + np.arange(n), n + np.arange(n), n + nxt], axis=1)
    side_tri = _orient(side_tri, positions, lateral + lateral[nxt])
    triangles = np.concatenate([cap_tri, side_tri]).astype(np.int64)
    triangle_polygon = np.concatenate([np.zeros(n - 2, np.int64), 1 + np.arange(n)])
    cap_poly = np.arange(n)
    p = top[cap_poly]
    if np.dot(np.cross(p[1] - p[0], p[2] - p[0]), cap_n) < 0:
        cap_poly = cap_poly[::-1]
    polygon_indices = np.concatenate([cap_poly, side_tri.ravel()]).astype(np.int64)
    polygon_offsets = np.concatenate([[0], n + 3 * np.arange(n + 1)]).astype(np.int64)
    vertex_ids = np.concatenate([np.arange(n), np.arange(n), np.full(n, n)]).astype(np.int64)
    return Mesh(positions, normals, triangles, triangle_polygon, polygon_indices, polygon_offsets, vertex_ids,
                t, float(mesh.max_deviation), None, None, weighted)


def reversed_winding(mesh) -> Mesh:
    """``mesh`` with every triangle's winding reversed and nothing else: culling then keeps
    the faces turned away (what a renderer with the winding rule the wrong way round draws)."""
    from dataclasses import replace

    return replace(mesh, triangles=np.ascontiguousarray(mesh.triangles[:, ::-1]))
