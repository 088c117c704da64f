"""The two-sided distance between a student's mesh and the true body, measured densely.

Both directions are maxima over point samples, so each is a measured lower bound of the
exact one, short of it by at most about the sample spacing (reported):

- student -> true: points on the student's triangles (area-weighted, seeded, plus every
  vertex); the distance of each to the true surface is exact: the lateral surface is
  ruled, so its distance is the least distance to a generatrix segment B(t)..T(t) (t on a
  grid of 1024, then a golden-section search in the best cell; the segments' ends are
  the two rims), the base disk's is |z| over the base ellipse, the cap's the distance to
  the cut plane over the cut ellipse.
- true -> student: points on the true surface (base, cap and side by area, and both rim
  ellipses densely, where an inscribed polyhedron is farthest), each with its exact
  distance to the student's triangles (closest point on a triangle, Ericson 2005, 5.1.5).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["MeshDistance", "mesh_distance", "distance_to_body", "distance_to_triangles"]

_T_GRID = 512
_CHUNK = 512


@dataclass(frozen=True)
class MeshDistance:
    two_sided: float
    student_to_true: float
    true_to_student: float
    student_points: int
    true_points: int
    spacing: float  # about the largest gap between neighbouring samples


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|p - closest point of segment ab|, broadcasting (..., 3)."""
    ab = b - a
    t = np.clip(np.einsum("...i,...i->...", p - a, ab) / np.maximum(np.einsum("...i,...i->...", ab, ab), 1e-300),
                0.0, 1.0)
    return np.linalg.norm(p - (a + t[..., None] * ab), axis=-1)


def _lateral_distance(body, p: np.ndarray) -> np.ndarray:
    """Exact distance of points p (k, 3) to the truncated lateral surface."""
    grid = np.linspace(0.0, 2.0 * math.pi, _T_GRID, endpoint=False)
    step = grid[1] - grid[0]
    out = np.empty(len(p))
    for s in range(0, len(p), _CHUNK):
        q = p[s:s + _CHUNK]
        d = _segment_distance(q[:, None, :], body.base_point(grid)[None], body.top_point(grid)[None])
        best = grid[np.argmin(d, axis=1)]
        lo, hi = best - step, best + step
        g = (math.sqrt(5.0) - 1.0) / 2.0

        def f(t):
            return _segment_distance(q, body.base_point(t), body.top_point(t))

        x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)
        f1, f2 = f(x1), f(x2)
        for _ in range(40):
            left = f1 < f2
            hi = np.where(left, x2, hi)
            lo = np.where(left, lo, x1)
            x2n = np.where(left, x1, lo + g * (hi - lo))
            x1n = np.where(left, hi - g * (hi - lo), x2)
            x1, x2 = x1n, x2n
            f1, f2 = f(x1), f(x2)
        out[s:s + len(q)] = np.minimum(np.minimum(f1, f2), d.min(axis=1))
    return out


def distance_to_body(body, p: np.ndarray) -> np.ndarray:
    """Exact distance of points p (k, 3), model space, to the true body's surface."""
    p = np.asarray(p, float)
    d = _lateral_distance(body, p)
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    over_base = (x / body.a) ** 2 + (y / body.b) ** 2 <= 1.0
    d = np.where(over_base, np.minimum(d, np.abs(z)), d)
    A, B, C, D = body._unit_plane
    norm = math.sqrt(A * A + B * B + C * C)
    n = np.array([A, B, C]) / norm
    signed = (p @ np.array([A, B, C]) + D) / norm
    q = p - signed[:, None] * n  # the foot on the cut plane
    h = body.height
    inside_cone = ((q[:, 0] / body.a) ** 2 + (q[:, 1] / body.b) ** 2 <= (1.0 - q[:, 2] / h) ** 2) \
        & (q[:, 2] >= 0.0) & (q[:, 2] <= h)
    return np.where(inside_cone, np.minimum(d, np.abs(signed)), d)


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
        gap = np.maximum(np.maximum(lo[None] - q[:, None], q[:, None] - hi[None]), 0.0)
        pi, ti = np.nonzero(np.einsum("ijk,ijk->ij", gap, gap) <= u * u)
        if len(pi) == 0:
            continue
        qq = q[pi]
        d = np.linalg.norm(_closest_on_triangles(qq, tri[ti, 0], tri[ti, 1], tri[ti, 2]) - qq, axis=-1)
        np.minimum.at(out, s + pi, d)
    return out


def _true_samples(body, count: int, rim_count: int, rng) -> np.ndarray:
    """Points on the true surface: base, cap and side by area, and both rims."""
    base_area, cap_area, side_area = math.pi * body.a * body.b, body.top_cap_area(), body.lateral_area()
    total = base_area + cap_area + side_area
    nb, nc = int(count * base_area / total), int(count * cap_area / total)
    ns = count - nb - nc
    # Base: uniform in the ellipse.
    r, t = np.sqrt(rng.random(nb)), rng.random(nb) * 2 * math.pi
    base = np.stack([body.a * r * np.cos(t), body.b * r * np.sin(t), np.zeros(nb)], axis=1)
    # Cap: uniform in the cut ellipse, drawn as the apex-side radial scaling of the rim
    # (a point of the cap is apex-free: T's convex combination with the cap's centre).
    t = rng.random(nc) * 2 * math.pi
    rim = body.top_point(t)
    centre = body.top_point(np.linspace(0, 2 * math.pi, 720, endpoint=False)).mean(axis=0)
    r = np.sqrt(rng.random(nc))[:, None]
    cap = centre + r * (rim - centre)
    # Side: along generatrices, with density proportional to the distance from the apex.
    t = rng.random(ns) * 2 * math.pi
    b_pts, t_pts = body.base_point(t), body.top_point(t)
    apex = np.array([0.0, 0.0, body.height])
    mu = body.mu(t)  # |T - P| / |B - P|
    u = np.sqrt(mu ** 2 + rng.random(ns) * (1.0 - mu ** 2))  # area grows like u^2 from the apex
    side = apex + u[:, None] * (b_pts - apex)
    del t_pts
    rim_t = np.linspace(0, 2 * math.pi, rim_count, endpoint=False)
    return np.concatenate([base, cap, side, body.base_point(rim_t), body.top_point(rim_t)])


def mesh_distance(body, vertices: np.ndarray, faces: np.ndarray, count: int = 20000,
                  seed: int = 0) -> MeshDistance:
    """The two-sided distance of the triangles (vertices, faces) to ``body``, both ways on
    ``count`` samples (plus the student's vertices and 2 x 2048 rim points)."""
    import trimesh

    rng = np.random.default_rng(seed)
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    student = np.concatenate([trimesh.sample.sample_surface(mesh, count, seed=seed)[0], vertices])
    truth = _true_samples(body, count, 2048, rng)
    d1 = float(distance_to_body(body, student).max())
    d2 = float(distance_to_triangles(truth, vertices, faces, student).max())
    spacing = math.sqrt(max(mesh.area, body.area()) / count)
    return MeshDistance(max(d1, d2), d1, d2, len(student), len(truth), spacing)
