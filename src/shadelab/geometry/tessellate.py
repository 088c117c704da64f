"""From the body to its certified polyhedron: where the vertices go, and the Mesh.

With a tolerance, vertices are placed so that every segment's rim deviation is
about the same (curvature-equalised): a short arc of a curve X(t) departs from
its chord by its sagitta, about kappa |X'|^2 dt^2 / 8, so segments of equal
sagitta have dt proportional to 1 / w(t) with w = sqrt(kappa |X'|^2) =
sqrt(|X' x X''| / |X'|). We take w as the larger of the base and top rims'
weights, space the points evenly in the integral of w, and then check the
certified bound of ``deviation.py``; if any segment is over the tolerance
(higher-order terms), the count grows and the placement is redone.
"""
from __future__ import annotations

import math

import numbers

import numpy as np

from ..errors import SceneError
from ..values import finite_number, show
from .deviation import segment_deviations
from .mesh import Mesh

__all__ = ["tessellate", "segments_for_tolerance", "uniform_angles", "equalised_angles", "MAX_SEGMENTS"]

_GRID = 1 << 14  # samples of the weight w(t); w is smooth, so the placement is accurate far beyond need


MAX_SEGMENTS = 1_000_000  # a tolerance that needs more segments is refused


def uniform_angles(n: int) -> np.ndarray:
    return np.arange(n) * (2.0 * math.pi / n)


def _weight(body, t: np.ndarray) -> np.ndarray:
    """sqrt(kappa |X'|^2) of the base and the top rim, whichever is larger."""
    w_base = np.sqrt(body.a * body.b / np.linalg.norm(body.base_tangent(t), axis=-1))
    step = 1e-5
    d1 = body.top_tangent(t)
    d2 = (body.top_tangent(t + step) - body.top_tangent(t - step)) / (2 * step)
    w_top = np.sqrt(np.linalg.norm(np.cross(d1, d2), axis=-1) / np.linalg.norm(d1, axis=-1))
    return np.maximum(w_base, w_top)


def _weight_integral(body) -> tuple[np.ndarray, np.ndarray]:
    t = np.linspace(0.0, 2.0 * math.pi, _GRID + 1)
    w = _weight(body, t)
    cumulative = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(t))])
    return t, cumulative


def equalised_angles(body, n: int, grid=None) -> np.ndarray:
    """n angles, evenly spaced in the integral of the weight, starting at t = 0."""
    t, cumulative = grid if grid is not None else _weight_integral(body)
    return np.interp(np.arange(n) * (cumulative[-1] / n), cumulative, t)


def _too_many(tolerance: float, count: float) -> SceneError:
    shown = f"{int(math.ceil(count)):,}" if count < 1e12 else f"{count:.3g}"
    return SceneError(f"tessellation.tolerance = {tolerance!r}: would need about {shown} "
                      f"segments; at most {MAX_SEGMENTS:,} are allowed (use a larger tolerance)")


def _checked_tolerance(tolerance) -> float:
    """The tolerance as the scene's schema takes it (numpy numbers too): finite and > 0."""
    x = finite_number(tolerance)
    if x is None or x <= 0:
        raise SceneError(f"tessellation.tolerance = {show(tolerance)}: must be a finite number > 0")
    return x


def _checked_segments(segments) -> int:
    """The segment count as the schema takes it: an integer (numpy's too) in [3, MAX_SEGMENTS]."""
    if isinstance(segments, np.ndarray) and segments.ndim == 0:
        segments = segments[()]
    if isinstance(segments, (bool, np.bool_)) or not isinstance(segments, numbers.Integral) \
            or not 3 <= segments <= MAX_SEGMENTS:
        raise SceneError(f"tessellation.segments = {show(segments)}: must be an integer >= 3 and <= {MAX_SEGMENTS}")
    return int(segments)


def segments_for_tolerance(body, tolerance: float, estimate_only: bool = False):
    """The angles of the fewest-segment equalised placement within ``tolerance``.

    Returns (angles, base_dev, top_dev); with estimate_only, only refuses a tolerance
    that would need more than MAX_SEGMENTS and returns None."""
    tolerance = _checked_tolerance(tolerance)
    grid = _weight_integral(body)
    estimate = grid[1][-1] / math.sqrt(8.0 * tolerance)
    if not math.isfinite(estimate):
        raise SceneError(f"tessellation.tolerance = {tolerance!r}: cannot be certified for this body "
                         "(its sizes overflow double precision)")
    n = max(3, math.ceil(estimate))
    if n > MAX_SEGMENTS:
        raise _too_many(tolerance, n)
    if estimate_only:
        return None
    while True:
        t = equalised_angles(body, n, grid)
        d_base, d_top = segment_deviations(body, t)
        worst = max(d_base.max(), d_top.max())
        if worst <= tolerance:
            return t, d_base, d_top
        n = max(n + 1, math.ceil(n * math.sqrt(worst / tolerance)))
        if n > MAX_SEGMENTS:
            raise _too_many(tolerance, n)


def tessellate(body, tolerance: float | None = None, segments: int | None = None) -> Mesh:
    """The convex polyhedron of ``body`` with a certified deviation. Exactly one of
    ``tolerance`` (model units) or ``segments`` (uniform in angle, >= 3)."""
    if (tolerance is None) == (segments is None):
        raise SceneError("tessellation: give exactly one of tolerance or segments")
    if segments is not None:
        t = uniform_angles(_checked_segments(segments))
        d_base, d_top = segment_deviations(body, t)
    else:
        tolerance = _checked_tolerance(tolerance)
        t, d_base, d_top = segments_for_tolerance(body, tolerance)
    return build_mesh(body, t, float(max(d_base.max(), d_top.max())), tolerance)


def balanced_triangulation(n: int) -> np.ndarray:
    """(n - 2, 3) corners, as positions along a convex n-gon's ring, of a triangulation by
    recursive halving: one triangle across the middle, then each remaining arc split at
    its midpoint. A fan's n - 2 slivers each reach across the whole cap; here a row of
    pixels meets O(log n) triangles instead of O(n), and the rasterizer walks that many
    fewer rows. Corners keep the ring's order, so every triangle keeps its winding."""
    if n == 3:
        return np.array([[0, 1, 2]])
    a, b = n // 3, (2 * n) // 3
    triangles = [np.array([[0, a, b]])]
    lo = np.array([0, a, b])
    hi = np.array([a, b, n])
    while len(lo):
        keep = hi - lo >= 2
        lo, hi = lo[keep], hi[keep]
        mid = (lo + hi) // 2
        triangles.append(np.stack([lo, mid, hi], axis=1))
        lo, hi = np.concatenate([lo, mid]), np.concatenate([mid, hi])
    return np.concatenate(triangles) % n


# Why the top rim's side normals are weighted by mu = |T - P| / |B - P| (P the apex, B a
# base rim point, T = P + mu (B - P) the top rim point on its generatrix):
#
# A side quad B0 B1 T1 T0 lies in the plane of the triangle P B0 B1. Every point X of that
# plane is X = P + l0 (B0 - P) + l1 (B1 - P), where (1 - l0 - l1, l0, l1) are X's
# barycentric coordinates in P B0 B1: affine functions of X. X lies on the line from P
# through B(t) = (1 - t) B0 + t B1 exactly when l0 : l1 = (1 - t) : t, i.e.
# t = l1 / (l0 + l1), with l0 + l1 > 0 on the quad. So the generatrix interpolation
#     N(X) ~ (1 - t) N0 + t N1 ~ l0 N0 + l1 N1 =: F(X)      (equal up to the factor l0 + l1 > 0)
# and F is affine on the plane. F takes the values B0 -> N0 (l0 = 1), B1 -> N1,
# T0 = P + mu0 (B0 - P) -> mu0 N0 and T1 -> mu1 N1. A triangle's linear interpolation of
# its three vertex values is the one affine function that takes them at its vertices,
# so each of the quad's two triangles, given N0, N1, mu0 N0, mu1 N1 at its corners,
# interpolates F itself: normalize(F) = normalize((1 - t) N0 + t N1), the same on both
# sides of the diagonal and constant along every line through the apex. The rasterizer's
# barycentrics are perspective-correct, i.e. the model-space affine ones, so this holds
# per pixel; the vertex stage must transform normals by the linear map alone (no
# per-vertex renormalisation), as OpenGL's normal matrix does, or the weights are lost.
# Across a side edge N0 (or N1) is shared by both quads, so the normal is continuous.
# Only the interpolation normals are weighted: Gouraud lights the unit normals.


def build_mesh(body, t: np.ndarray, max_deviation: float, tolerance: float | None) -> Mesh:
    """Vertices, polygons and triangles of the polyhedron with rim angles ``t``.

    Render vertices are split at the rims (4n of them): the side uses the cone's
    analytic normals, each cap its plane's normal; every copy of a rim point is
    the same float64 triple, so neighbouring faces meet bit for bit."""
    n = len(t)
    base = body.base_point(t)
    top = body.top_point(t)
    side_normals = body.lateral_normal(t)
    positions = np.concatenate([base, top, base, top])
    normals = np.concatenate([
        side_normals, side_normals,
        np.broadcast_to([0.0, 0.0, -1.0], (n, 3)),
        np.broadcast_to(body.cap_normal, (n, 3)),
    ])
    i = np.arange(n)
    j = (i + 1) % n
    side_b, side_t, cap_b, cap_t = i, n + i, 2 * n + i, 3 * n + i
    # Polygons, counter-clockwise seen from outside: side quads, then base (reversed), then top.
    quads = np.stack([side_b, side_b[j], side_t[j], side_t], axis=1)
    polygon_indices = np.concatenate([quads.ravel(), cap_b[::-1], cap_t])
    polygon_offsets = np.concatenate([np.arange(n + 1) * 4, [5 * n, 6 * n]])
    tri_side = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    cap = balanced_triangulation(n)
    tri_base = cap_b[::-1][cap]
    tri_top = cap_t[cap]
    triangles = np.concatenate([tri_side, tri_base, tri_top]).astype(np.int64)
    triangle_polygon = np.concatenate([i, i, np.full(n - 2, n), np.full(n - 2, n + 1)]).astype(np.int64)
    vertex_ids = np.concatenate([i, n + i, i, n + i])  # render vertex -> geometric vertex
    interpolation_normals = normals.copy()
    interpolation_normals[n:2 * n] *= body.mu(t)[:, None]  # see the proof above build_mesh
    return Mesh(positions=positions, normals=np.ascontiguousarray(normals), triangles=triangles,
                triangle_polygon=triangle_polygon, polygon_indices=polygon_indices.astype(np.int64),
                polygon_offsets=polygon_offsets.astype(np.int64), vertex_ids=vertex_ids,
                angles=np.asarray(t, dtype=float), max_deviation=max_deviation, tolerance=tolerance, body=body,
                interpolation_normals=np.ascontiguousarray(interpolation_normals))
