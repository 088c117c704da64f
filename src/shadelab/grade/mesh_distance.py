"""The two-sided distance between a student's mesh and the true body, measured densely.

The true surface is stood in for by the body's own certified polyhedron at a tolerance
``fine`` far below the one graded (geometry/: its vertices lie on the true surface and its
surface is within ``fine`` of it, both ways), so every distance below is the true one
within +- ``fine`` (reported). Both directions are maxima over point samples, so each is
a measured lower bound of the exact supremum, short of it by at most about the sample
spacing (reported):

- student -> true: points on the student's triangles (area-weighted, seeded, plus every
  vertex), each with its exact distance to the fine polyhedron;
- true -> student: points on the fine polyhedron (area-weighted, plus every vertex: the
  rims, where an inscribed polyhedron is farthest, densely), each with its exact distance
  to the student's triangles.

Distances to triangles: the closest point on a triangle (Ericson 2005, 5.1.5), tried only
on triangles whose bounding box comes within a bound found first (the nearest sample).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["MeshDistance", "mesh_distance", "distance_to_body", "distance_to_triangles"]


@dataclass(frozen=True)
class MeshDistance:
    two_sided: float
    student_to_true: float
    true_to_student: float
    student_points: int
    true_points: int
    spacing: float  # about the largest gap between neighbouring samples
    fine: float  # the stand-in polyhedron's certified distance from the true surface


def fine_polyhedron(body, tolerance: float):
    """(vertices, faces, certified deviation) of ``body``'s polyhedron within ``tolerance``."""
    mesh = body.tessellate(tolerance=tolerance)
    pos, tri = mesh.merged()
    return pos, tri, float(mesh.max_deviation if mesh.max_deviation is not None else tolerance)


def distance_to_body(body, p: np.ndarray, fine: float = 1e-5) -> np.ndarray:
    """Distance of points p (k, 3), model space, to the true body's surface, within +- ``fine``."""
    pos, tri, _ = fine_polyhedron(body, fine)
    return distance_to_triangles(np.asarray(p, float), pos, tri)


def _closest_on_triangles(p, a, b, c):
    """Closest points of triangles (a, b, c) to points p, all (..., 3) broadcast (Ericson)."""
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = np.einsum("...i,...i->...", ab, ap), np.einsum("...i,...i->...", ac, ap)
    bp = p - b
    d3, d4 = np.einsum("...i,...i->...", ab, bp), np.einsum("...i,...i->...", ac, bp)
    cp = p - c
    d5, d6 = np.einsum("...i,...i->...", ab, cp), np.einsum("...i,...i->...", ac, cp)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = va + vb + vc
        v = np.where(denom != 0, vb / denom, 0.0)
        w = np.where(denom != 0, vc / denom, 0.0)
        out = a + v[..., None] * ab + w[..., None] * ac  # inside the face
        # Edge regions (checked before the vertices, which override them).
        t_bc = np.clip((d4 - d3) / ((d4 - d3) + (d5 - d6)), 0, 1)
        e_bc = (va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0)
        out = np.where(e_bc[..., None], b + t_bc[..., None] * (c - b), out)
        t_ac = np.clip(d2 / (d2 - d6), 0, 1)
        e_ac = (vb <= 0) & (d2 >= 0) & (d6 <= 0)
        out = np.where(e_ac[..., None], a + t_ac[..., None] * ac, out)
        t_ab = np.clip(d1 / (d1 - d3), 0, 1)
        e_ab = (vc <= 0) & (d1 >= 0) & (d3 <= 0)
        out = np.where(e_ab[..., None], a + t_ab[..., None] * ab, out)
    out = np.where(((d6 >= 0) & (d5 <= d6))[..., None], c, out)
    out = np.where(((d3 >= 0) & (d4 <= d3))[..., None], b, out)
    out = np.where(((d1 <= 0) & (d2 <= 0))[..., None], a, out)
    return out


def distance_to_triangles(p: np.ndarray, vertices: np.ndarray, faces: np.ndarray,
                          near: np.ndarray | None = None) -> np.ndarray:
    """Exact distance of points p (k, 3) to the union of the triangles. ``near`` (m, 3):
    points on the triangles (samples); the distance to the nearest of them bounds the
    answer from above, so only triangles whose bounding box comes that close are tried."""
    from scipy.spatial import cKDTree

    tri = vertices[faces]
    lo, hi = tri.min(axis=1), tri.max(axis=1)
    samples = np.concatenate([vertices, near]) if near is not None else vertices
    bound = cKDTree(samples).query(p)[0] * (1.0 + 1e-12) + 1e-300
    out = bound.copy()
    chunk = max(1, 4_000_000 // max(1, len(faces)))
    for s in range(0, len(p), chunk):
        q, u = p[s:s + chunk], bound[s:s + chunk, None]
        near_box = np.zeros((len(q), len(faces)))
        for axis in range(3):  # squared distance from each point to each triangle's box
            c = q[:, axis, None]
            g = np.maximum(np.maximum(lo[None, :, axis] - c, c - hi[None, :, axis]), 0.0)
            near_box += g * g
        pi, ti = np.nonzero(near_box <= u * u)
        if len(pi) == 0:
            continue
        qq = q[pi]
        d = np.linalg.norm(_closest_on_triangles(qq, tri[ti, 0], tri[ti, 1], tri[ti, 2]) - qq, axis=-1)
        np.minimum.at(out, s + pi, d)
    return out


def _surface_samples(vertices, faces, count: int, seed: int) -> np.ndarray:
    import trimesh

    mesh = trimesh.Trimesh(vertices, faces, process=False)
    return np.concatenate([trimesh.sample.sample_surface(mesh, count, seed=seed)[0], vertices])


def mesh_distance(body, vertices: np.ndarray, faces: np.ndarray, tolerance: float, count: int = 10000,
                  seed: int = 0) -> MeshDistance:
    """The two-sided distance of the triangles (vertices, faces) to ``body``, both ways on
    ``count`` samples (plus the vertices), the true surface stood in for within
    ``tolerance`` / 20."""
    true_v, true_f, fine = fine_polyhedron(body, tolerance / 20.0)
    student = _surface_samples(vertices, faces, count, seed)
    truth = _surface_samples(true_v, true_f, count, seed + 1)
    d1 = float(distance_to_triangles(student, true_v, true_f, truth).max())
    d2 = float(distance_to_triangles(truth, vertices, faces, student).max())
    area = max(_area(vertices, faces), _area(true_v, true_f))
    return MeshDistance(max(d1, d2), d1, d2, len(student), len(truth), math.sqrt(area / count), fine)


def _area(vertices, faces) -> float:
    p = vertices[faces]
    return float(0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1).sum())
