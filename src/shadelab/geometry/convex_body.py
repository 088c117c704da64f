"""The general body: one convex ruled quadric solid (or none) cut by any number of
half-spaces, its structure, its certified polyhedron and its exact measures.

K = Q ∩ H_1 ∩ ... ∩ H_m, each H_i = {X : n_i . X + D_i <= 0} (the normal points out of
the kept part), Q an EllipticCone or EllipticCylinder (quadric.py) or all of space (a
convex polyhedron given by its planes).

Structure along the generatrices
--------------------------------
Every generatrix t of Q meets K in an interval s in [lo(t), hi(t)] (quadric.py: each
plane is k(t) s <= e(t)). Between breakpoints the plane giving lo (L) and the one giving
hi (H) stay the same, so the side of K is a sequence of pieces [t_a, t_b] with fixed
(L, H), and each of its rims is one conic arc, the curve X(t, e_L / k_L) on plane L
(resp. H). A breakpoint is where two bounds are equal (e_i k_j = e_j k_i) or a bound
changes sides (k_i = 0) or a plane crosses the nappe's end (e_i = 0): each the root of one
sinusoid, because one of k, e is constant (quadric.py), so the roots are closed-form.

The polyhedron
--------------
Its vertices are points of the true surface: the rims sampled at angles t (breakpoints
included), the apex where kept, and the corners where three planes meet inside Q. Its
faces: side quads between consecutive generatrices (planar: two generatrices of a cone
meet at the apex, of a cylinder are parallel; a quad whose two ends meet becomes a
triangle), and, on each plane, the convex polygon of the vertices lying on it (taken in
angular order: every vertex on a plane is on the boundary of K's face there). All
vertices are on the boundary of the convex K, so the polyhedron K_n = conv(vertices) is
inside K and convex; deviation.py's argument then bounds the two-sided distance by the
largest distance of an extreme point of K from K_n. The extreme points of K are on the
rims (a ruled side has no other, a plane face none inside), at the apex and at the
corners, which are vertices: so the rim chords' bounds (rim_bounds below) certify it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import combinations

import numpy as np

from ..errors import SceneError
from .corners import plane_corners
from .mesh import Mesh
from .tessellate import MAX_SEGMENTS, balanced_triangulation

__all__ = ["ConvexBody", "MIN_THICKNESS"]

APEX = -1  # the nappe's end (s = s_min = 0 of the cone) bounds a generatrix, not a plane
# A body thinner than this fraction of its quadric's (or planes') size is refused as a
# sliver: at 1e-6 its thin side is 1/60 pixel when its long side fills a 16384-pixel
# frame (the scene's MAX_PROPORTION), and convexity checks of float64 vertices still hold.
MIN_THICKNESS = 1e-6
_LABEL_TOL = 1e-9  # a vertex within this (x size) of a plane lies on it
_GRID = 1 << 12  # weight samples per full turn (at least 257 a piece)
_MIN_REFERENCE = 16  # segments a piece has in the reference polyhedron the measures use
_GL_X, _GL_W = np.polynomial.legendre.leggauss(20)
_TRIANGLE, _QUAD = np.array([[0, 1, 2]]), np.array([[0, 1, 2], [0, 2, 3]])


def _sin_eval(c, t):
    return c[0] * np.cos(t) + c[1] * np.sin(t) + c[2]


def _sin_deriv(c, t):
    return -c[0] * np.sin(t) + c[1] * np.cos(t)


def _sin_roots(c, scale) -> list[float]:
    """Roots in [0, 2 pi) of c1 cos t + c2 sin t + c0 (none if it is (nearly) constant)."""
    r = math.hypot(c[0], c[1])
    if r <= 1e-13 * scale or abs(c[2]) > r:
        return []
    phi = math.atan2(c[1], c[0])
    half = math.acos(max(-1.0, min(1.0, -c[2] / r)))
    return [(phi + half) % (2 * math.pi), (phi - half) % (2 * math.pi)]


def _product(c, d):
    """c * d for sinusoids of which one is constant."""
    if c[0] == 0.0 and c[1] == 0.0:
        return tuple(c[2] * x for x in d)
    if d[0] == 0.0 and d[1] == 0.0:
        return tuple(d[2] * x for x in c)
    raise ValueError("neither sinusoid is constant")


def _cross(u, v):
    """u x v over the last axis (np.cross's arithmetic, without its axis bookkeeping,
    which cost more than the products on the short arrays a body's build passes)."""
    u, v = np.asarray(u, float), np.asarray(v, float)
    out = np.empty(np.broadcast_shapes(u.shape, v.shape))
    out[..., 0] = u[..., 1] * v[..., 2] - u[..., 2] * v[..., 1]
    out[..., 1] = u[..., 2] * v[..., 0] - u[..., 0] * v[..., 2]
    out[..., 2] = u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]
    return out


def _sinusoid_max(c1, c2, c0, t0, t1):
    """max over [t0, t1] of c1 cos t + c2 sin t + c0 (arrays), closed form."""
    r = np.hypot(c1, c2)
    phi = np.arctan2(c2, c1)
    t_star = t0 + np.mod(phi - t0, 2.0 * math.pi)
    ends = np.maximum(c1 * np.cos(t0) + c2 * np.sin(t0), c1 * np.cos(t1) + c2 * np.sin(t1))
    return np.where(t_star <= t1, r, ends) + c0


@dataclass(frozen=True)
class Piece:
    """An arc of generatrices [t0, t1] whose interval is bounded below by plane L and
    above by plane H (APEX: the nappe's end); empty where nothing of K is on them."""

    t0: float
    t1: float
    lo: int
    hi: int
    empty: bool


@dataclass
class _Build:
    """What a placement of rim angles makes: the mesh's parts before the Mesh."""

    positions: list
    labels: list  # per geometric vertex: the planes it lies on (set)
    side_polys: list  # (ids, t_mid, s-weights per id position, t per id position)
    rim_segments: list  # (plane, t0, t1, piece) for every rim chord
    angles: list


class ConvexBody:
    """The body. ``quadric`` an EllipticCone, EllipticCylinder or None; ``planes`` (m, 4)
    rows [A, B, C, D] each keeping A x + B y + C z + D <= 0. ``kind`` and ``words`` name
    it as the scene does. Raises SceneError when nothing or a sliver is left, or when the
    body is unbounded."""

    def __init__(self, quadric, planes, kind: str = "body", words: str = ""):
        self.quadric = quadric
        self.kind = kind
        self.words = words or kind
        p = np.asarray(planes, dtype=float).reshape(-1, 4)
        norm = np.linalg.norm(p[:, :3], axis=1)
        if np.any(norm == 0.0):
            raise SceneError("body.planes: a plane with A = B = C = 0 has no side to keep")
        self.planes = p / norm[:, None]
        self.size = float(quadric.size) if quadric is not None else self._polyhedron_size()
        self._tol = _LABEL_TOL * self.size
        if getattr(quadric, "doubly_curved", False):
            self._init_doubly_curved()
            return
        self.pieces = self._pieces() if quadric is not None else []
        self._corners = self._plane_corners()
        if quadric is not None and all(pc.empty for pc in self.pieces) and not self._corners_inside():
            raise SceneError(f"body ({self.words}): nothing is left: the planes cut away all of the {quadric.name}")
        self._reference = self._assemble(self._reference_angles(_MIN_REFERENCE))
        self._measures = self._exact_measures()
        self._check_thickness()

    def _check_thickness(self) -> None:
        """Refuses what is left when it is nothing or a sliver: its thickness 2 V / A under
        MIN_THICKNESS of the body's size (measured, never a division that can fail)."""
        volume, area = self._measures
        thickness = 2.0 * volume / area if area > 0 else 0.0
        if not thickness > MIN_THICKNESS * self.size:
            what = "nothing is left" if volume <= 0 else f"a sliver is left, {thickness:.3g} thick (2V/A)"
            raise SceneError(f"body ({self.words}): {what}, under {MIN_THICKNESS:g} of its size {self.size:.6g}")

    # ---- the doubly curved case (ellipsoid.py) --------------------------------------------
    _REFERENCE_EPS = 1.2e-2  # sphere-space facet tolerance of the polyhedron the measures use

    def _init_doubly_curved(self):
        self.pieces = []
        self._sphere = self.quadric.sphere_space(self.planes, self.words)
        # A small patch of a large quadric can leave too few points at the reference facet
        # size for a volume (all on one plane: a real body refused as a sliver, which
        # check_bodies found): refine, and refuse only when the finest still has none.
        self._reference_eps = self._REFERENCE_EPS
        while True:
            try:
                verts, labs, curved, polygons, chords = self._sphere.hull(self._reference_eps)
                break
            except SceneError:
                if self._reference_eps < self._REFERENCE_EPS / 60:
                    raise
                self._reference_eps *= 0.5
        self._reference_hull = self._sphere.to_real(verts)
        self._measures = self._sphere.measures(verts, curved, polygons, chords)
        self._check_thickness()

    def _doubly_curved_mesh(self, tolerance, segments) -> Mesh:
        q, sph = self.quadric, self._sphere
        sigma = sph.scale_bound()
        eps = (1.0 - math.cos(math.pi / segments)) if segments is not None else tolerance / sigma
        best, last = None, None
        # The facet size follows the certified bound both ways (the bound is nearly
        # proportional to eps): refine while over the tolerance, coarsen while well under,
        # keep the coarsest certified one.
        for _ in range(12):
            try:
                verts, labs, curved, polygons, chords = sph.hull(eps)
            except SceneError:
                # Facets coarser than the body (a small body at a coarse tolerance) leave
                # too few points for a volume; the body itself was built finer: refine.
                if eps <= self._reference_eps:
                    raise
                eps = max(0.5 * eps, self._reference_eps)
                continue
            bounds = sph.facet_bounds(verts, curved) if len(curved) else np.zeros(1)
            worst = float(np.max(bounds))
            if segments is not None:
                best = (verts, curved, polygons, worst)
                break
            if worst <= tolerance and (best is None or len(curved) < len(best[1])):
                best = (verts, curved, polygons, worst)
            if best is not None and (0.9 * tolerance <= worst <= tolerance or worst <= 0.0):
                break  # (a bound of 0: every curved facet lies on the body's boundary)
            if worst > tolerance and worst == last:
                eps *= 0.8  # the same hull again: a few facets change only in steps (check_bodies found it)
            else:
                eps *= 0.97 * (tolerance / worst) if worst > tolerance or best is None else 0.985 * tolerance / worst
            last = worst
            if 4 * math.pi / (2.6 * eps) > 4 * MAX_SEGMENTS:
                raise SceneError(f"tessellation.tolerance = {tolerance!r}: needs more than "
                                 f"{4 * MAX_SEGMENTS:,} facets (use a larger tolerance)")
        if best is None:
            raise SceneError(f"tessellation.tolerance = {tolerance!r}: could not be certified for this body")
        verts, curved, polygons, worst = best
        real = sph.to_real(verts)
        positions, normals, vertex_ids, polys = [], [], [], []
        smooth = q.normal_at(real)
        # Per pixel, the curved vertices' gradients are interpolated (Mesh.interpolation_normals):
        # the gradient is affine in the point, so over a triangle its interpolation is the
        # gradient at the seen point itself, the normal of the level-set quadric through it;
        # the unit normals' interpolation is not (unequal lengths): on the hyperboloid preset
        # at 1e-2 (300 triangles) it was 1.2 degrees off, 2.4 levels at the highlight
        # (tests/test_curved_shading.py). One scale for all, so that the lengths are about 1.
        gradient = q.gradient(real)
        gradient = gradient / np.linalg.norm(gradient, axis=1).max()
        # Curved facets share their vertices (one smooth normal each); plane faces copy theirs.
        positions.append(real)
        normals.append(smooth)
        vertex_ids.append(np.arange(len(real)))
        polys.extend(list(curved))
        count = len(real)
        for i, ids in polygons:
            positions.append(real[ids])
            normals.append(np.broadcast_to(self.planes[sph.real_index[i], :3], (len(ids), 3)))
            vertex_ids.append(ids)
            polys.append(count + np.arange(len(ids)))
            count += len(ids)
        if hasattr(sph, "orientation") and sph.orientation() < 0:
            polys = [np.asarray(poly)[::-1] for poly in polys]  # the map turned the sphere's winding
        tris, tri_poly = [], []
        for k, poly in enumerate(polys):
            poly = np.asarray(poly)
            corner = balanced_triangulation(len(poly)) if len(poly) > 3 else np.array([[0, 1, 2]])
            tris.append(poly[corner])
            tri_poly.append(np.full(len(corner), k))
        offsets = np.concatenate([[0], np.cumsum([len(p) for p in polys])])
        positions = np.concatenate(positions)
        normals = np.ascontiguousarray(np.concatenate(normals))
        interpolated = normals.copy()  # plane faces: their unit normals
        interpolated[:len(real)] = gradient
        return Mesh(positions=positions, normals=normals, triangles=np.concatenate(tris).astype(np.int64),
                    triangle_polygon=np.concatenate(tri_poly).astype(np.int64),
                    polygon_indices=np.concatenate([np.asarray(p) for p in polys]).astype(np.int64),
                    polygon_offsets=offsets.astype(np.int64), vertex_ids=np.concatenate(vertex_ids).astype(np.int64),
                    angles=np.zeros(0), max_deviation=worst, tolerance=tolerance, body=self,
                    interpolation_normals=interpolated)

    # ---- the structure --------------------------------------------------------------
    def _constraints(self):
        return [self.quadric.constraint(pl[:3], pl[3]) for pl in self.planes]

    def _pieces(self) -> list[Piece]:
        q = self.quadric
        cons = self._constraints()
        cands = set()
        for k, e in cons:
            cands.update(_sin_roots(k, max(abs(x) for x in k) or 1.0))
            cands.update(_sin_roots(e, max(abs(x) for x in e) or 1.0))
        for (ki, ei), (kj, ej) in combinations(cons, 2):
            a, b = _product(ei, kj), _product(ej, ki)
            c = tuple(x - y for x, y in zip(a, b))
            cands.update(_sin_roots(c, max(max(abs(x) for x in a), max(abs(x) for x in b), 1e-300)))
        ts = sorted(cands)
        merged = []
        for t in ts:
            if not merged or t - merged[-1] > 1e-12:
                merged.append(t)
        if len(merged) > 1 and merged[0] + 2 * math.pi - merged[-1] <= 1e-12:
            merged.pop()
        if not merged:
            bounds = [0.0, 2 * math.pi]
        else:
            bounds = merged + [merged[0] + 2 * math.pi]
        pieces = []
        for t0, t1 in zip(bounds[:-1], bounds[1:]):
            lo, hi, L, H = self._interval(np.array([0.5 * (t0 + t1)]), cons)
            lo, hi = float(lo[0]), float(hi[0])
            unbounded = hi > lo and (math.isinf(lo) or math.isinf(hi))
            empty = not unbounded and not (hi - lo > 1e-12 * (1.0 + abs(lo) + abs(hi)))
            if unbounded:
                raise SceneError(f"body ({self.words}): is unbounded along the {q.name}'s axis: "
                                 "add planes (body.planes) that close it")
            pieces.append(Piece(t0, t1, int(L[0]), int(H[0]), empty))
        # Neighbours with the same bounds are one piece (a breakpoint where nothing changes).
        out = []
        for pc in pieces:
            if out and out[-1].lo == pc.lo and out[-1].hi == pc.hi and out[-1].empty == pc.empty:
                out[-1] = Piece(out[-1].t0, pc.t1, pc.lo, pc.hi, pc.empty)
            else:
                out.append(pc)
        if len(out) > 1 and out[0].lo == out[-1].lo and out[0].hi == out[-1].hi and out[0].empty == out[-1].empty:
            last = out.pop()
            out[0] = Piece(last.t0 - 2 * math.pi, out[0].t1, last.lo, last.hi, last.empty)
        return out

    def _interval(self, t, cons=None):
        """lo, hi (arrays over t) and the planes giving them (APEX for the nappe's end)."""
        q = self.quadric
        cons = cons if cons is not None else self._constraints()
        lo = np.full(t.shape, q.s_min)
        hi = np.full(t.shape, q.s_max)
        L = np.full(t.shape, APEX)
        H = np.full(t.shape, APEX)
        for i, (k, e) in enumerate(cons):
            kv, ev = _sin_eval(k, t), _sin_eval(e, t)
            kscale = max(abs(x) for x in k)
            zero = np.abs(kv) <= 1e-12 * kscale
            with np.errstate(divide="ignore", invalid="ignore"):
                s = ev / np.where(zero, 1.0, kv)
            upper = (kv > 0) & ~zero & (s < hi)
            lower = (kv < 0) & ~zero & (s > lo)
            hi, H = np.where(upper, s, hi), np.where(upper, i, H)
            lo, L = np.where(lower, s, lo), np.where(lower, i, L)
            infeasible = zero & (ev < 0)
            hi = np.where(infeasible, -np.inf, hi)
        return lo, hi, L, H

    def s_on(self, plane: int, t):
        """s(t) and ds/dt of the rim on ``plane`` (APEX: s_min)."""
        t = np.asarray(t, dtype=float)
        if plane == APEX:
            return np.full(t.shape, self.quadric.s_min), np.zeros(t.shape)
        return self._s_ds(plane, np.cos(t), np.sin(t))

    def _s_ds(self, plane: int, cos_t, sin_t, deriv: bool = True):
        """s and ds/dt of the rim on ``plane`` (not APEX) from cos t and sin t: one pair of
        trig evaluations for the sinusoids k, e and their derivatives (a body's build
        evaluates them some hundred times)."""
        k, e = self._plane_constraint(plane)
        kv = k[0] * cos_t + k[1] * sin_t + k[2]
        ev = e[0] * cos_t + e[1] * sin_t + e[2]
        s = ev / kv
        if not deriv:
            return s, None
        de = -e[0] * sin_t + e[1] * cos_t
        dk = -k[0] * sin_t + k[1] * cos_t
        return s, (de * kv - ev * dk) / (kv * kv)

    def _plane_constraint(self, plane: int):
        cons = self.__dict__.get("_cons")
        if cons is None:
            cons = self._cons = self._constraints()
        return cons[plane]

    def rim_curve(self, plane: int, t):
        """The rim on ``plane`` (not APEX) at angles t: its points and dX/dt, (..., 3) each."""
        t = np.asarray(t, dtype=float)
        c, sn = np.cos(t), np.sin(t)
        s, ds = self._s_ds(plane, c, sn)
        return self.quadric.curve(c, sn, s, ds)

    def _s_only(self, plane: int, t):
        """s(t) of the rim on ``plane`` (APEX: s_min), without its derivative."""
        t = np.asarray(t, dtype=float)
        if plane == APEX:
            return np.full(t.shape, self.quadric.s_min)
        return self._s_ds(plane, np.cos(t), np.sin(t), deriv=False)[0]

    def rim_point(self, plane: int, t):
        if plane == APEX:
            s, _ = self.s_on(plane, t)
            return self.quadric.points(t, s)
        return self.rim_curve(plane, t)[0]

    def rim_tangent(self, plane: int, t):
        if plane == APEX:
            s, ds = self.s_on(plane, t)
            return self.quadric.tangent(t, s, ds)
        return self.rim_curve(plane, t)[1]

    def _plane_corners(self) -> np.ndarray:
        """Points where three planes meet inside every half-space and Q."""
        q = self.quadric
        return plane_corners(self.planes, self._tol, None if q is None else (lambda x: q.inside(x, self._tol)))

    def _corners_inside(self) -> bool:
        return len(self._corners) >= 4

    def _polyhedron_size(self) -> float:
        from scipy.optimize import linprog

        p = self.planes
        extent = []
        for axis in range(3):
            for sign in (1.0, -1.0):
                c = np.zeros(3)
                c[axis] = -sign
                r = linprog(c, A_ub=p[:, :3], b_ub=-p[:, 3], bounds=[(None, None)] * 3, method="highs")
                if r.status == 3:
                    raise SceneError(f"body ({self.words}): the planes do not close a bounded polyhedron")
                if r.status != 0:
                    raise SceneError(f"body ({self.words}): nothing is left: the planes' half-spaces have no "
                                     "common point")
                extent.append(sign * -r.fun)
        ext = np.array(extent).reshape(3, 2)
        size = float(np.max(ext[:, 0] - ext[:, 1]))
        if not size > 0:
            raise SceneError(f"body ({self.words}): nothing is left: the planes' half-spaces meet in a point")
        return size

    # ---- where the rim vertices go ----------------------------------------------------
    def _live(self):
        return [pc for pc in self.pieces if not pc.empty]

    def _reference_angles(self, per_piece: int):
        return [np.linspace(pc.t0, pc.t1, per_piece + 1) for pc in self._live()]

    def _weight(self, pc: Piece, t):
        """sqrt(kappa |X'|^2) of the piece's two rims, whichever is larger (tessellate.py)."""
        w = np.zeros_like(t)
        step = 1e-6
        for plane in (pc.lo, pc.hi):
            if plane == APEX:
                continue
            d1 = self.rim_tangent(plane, t)
            d2 = (self.rim_tangent(plane, t + step) - self.rim_tangent(plane, t - step)) / (2 * step)
            speed = np.maximum(np.linalg.norm(d1, axis=-1), 1e-300)
            w = np.maximum(w, np.sqrt(np.linalg.norm(_cross(d1, d2), axis=-1) / speed))
        return w

    def weight_integrals(self):
        """Per live piece: (t grid, cumulative integral of the weight)."""
        out = []
        for pc in self._live():
            m = max(257, int(_GRID * (pc.t1 - pc.t0) / (2 * math.pi)) | 1)
            t = np.linspace(pc.t0, pc.t1, m)
            w = self._weight(pc, t)
            out.append((t, np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(t))])))
        return out

    def _placement(self, tolerance: float | None, segments: int | None, estimate_only=False):
        live = self._live()
        if not live:
            return []
        closed = len(live) == len(self.pieces)
        if segments is not None:
            step = 2 * math.pi / segments
            uniform = np.arange(-segments, 2 * segments) * step
            out = []
            for pc in live:
                inner = uniform[(uniform > pc.t0 + 1e-9) & (uniform < pc.t1 - 1e-9)]
                if len(inner) == 0 and self._pinched(pc):
                    inner = np.array([0.5 * (pc.t0 + pc.t1)])
                out.append(np.concatenate([[pc.t0], inner, [pc.t1]]))
            return out
        grids = self.weight_integrals()
        total = sum(g[1][-1] for g in grids)
        estimate = total / math.sqrt(8.0 * tolerance)
        if not math.isfinite(estimate):
            raise SceneError(f"tessellation.tolerance = {tolerance!r}: cannot be certified for this body "
                             "(its sizes overflow double precision)")
        if estimate > MAX_SEGMENTS:
            shown = f"{int(math.ceil(estimate)):,}" if estimate < 1e12 else f"{estimate:.3g}"
            raise SceneError(f"tessellation.tolerance = {tolerance!r}: would need about {shown} "
                             f"segments; at most {MAX_SEGMENTS:,} are allowed (use a larger tolerance)")
        if estimate_only:
            return None
        minimum = 3 if closed and len(live) == 1 else 1
        # A piece whose two rims meet at both ends is a lens: one segment would leave it flat.
        least = [max(minimum, 2 if self._pinched(pc) else 1) for pc in live]
        counts = [max(m, math.ceil(g[1][-1] / math.sqrt(8.0 * tolerance))) for m, g in zip(least, grids)]
        for _ in range(60):
            angles = [np.interp(np.arange(n + 1) * (g[1][-1] / n), g[1], g[0]) for n, g in zip(counts, grids)]
            for a, pc in zip(angles, live):
                a[0], a[-1] = pc.t0, pc.t1
            worst = [self.segment_bounds(pc, a).max() for pc, a in zip(live, angles)]
            if max(worst) <= tolerance:
                return angles
            counts = [n if w <= tolerance else max(n + 1, math.ceil(n * math.sqrt(w / tolerance)))
                      for n, w in zip(counts, worst)]
            if sum(counts) > MAX_SEGMENTS:
                raise SceneError(f"tessellation.tolerance = {tolerance!r}: needs more than {MAX_SEGMENTS:,} "
                                 "segments (use a larger tolerance)")
        raise SceneError(f"tessellation.tolerance = {tolerance!r}: could not be certified for this body")

    def _pinched(self, pc: Piece) -> bool:
        """Do the piece's lower and upper rims meet at both of its ends?"""
        ends = np.array([pc.t0, pc.t1])
        lo, hi = self.s_on(pc.lo, ends)[0], self.s_on(pc.hi, ends)[0]
        x_lo, x_hi = self.quadric.points(ends, lo), self.quadric.points(ends, hi)
        return bool(np.all(np.linalg.norm(x_lo - x_hi, axis=1) <= self._tol))

    # ---- the certificate: rim chords ----------------------------------------------------
    def segment_bounds(self, pc: Piece, t) -> np.ndarray:
        """Certified bounds, per segment t[i]..t[i+1] of piece ``pc``, on the distance of its
        rims' arcs from their chords (the larger of the two rims)."""
        q = self.quadric
        t0, t1 = np.asarray(t[:-1], float), np.asarray(t[1:], float)
        u0, u1 = q.unit(t0), q.unit(t1)
        chord = u1 - u0
        length = np.maximum(np.linalg.norm(chord[:, :2], axis=1), 1e-300)
        nu = np.stack([chord[:, 1], -chord[:, 0]], axis=1) / length[:, None]
        c = np.einsum("ij,ij->i", u0[:, :2], nu)
        d_unit = np.maximum(np.abs(_sinusoid_max(q.a * nu[:, 0], q.b * nu[:, 1], -c, t0, t1)), 0.0)
        n_side = q.ruling_plane_normal(u0, u1)
        n_side = n_side / np.maximum(np.linalg.norm(n_side, axis=1, keepdims=True), 1e-300)
        sin_unit = np.linalg.norm(_cross(n_side, [0.0, 0.0, 1.0]), axis=1)
        out = np.zeros(len(t0))
        for plane in (pc.lo, pc.hi):
            if plane == APEX:
                continue
            k, e = q.constraint(self.planes[plane, :3], self.planes[plane, 3])
            # The largest s on the segment, where s is not constant: s = e / k, e constant.
            if k[0] == 0.0 and k[1] == 0.0:
                s_max = np.ones_like(t0)
            elif e[2] > 0:
                s_max = e[2] / -_sinusoid_max(-k[0], -k[1], -k[2], t0, t1)
            else:
                s_max = e[2] / _sinusoid_max(k[0], k[1], k[2], t0, t1)
            sin_rim = np.linalg.norm(_cross(n_side, self.planes[plane, :3]), axis=1)
            bound = q.scale_max(s_max) * d_unit * sin_unit / np.maximum(sin_rim, 1e-300)
            bad = ~self._projects_inside(plane, t0, t1)
            if bad.any():
                bound[bad] = self._subdivided_bound(plane, pc, t0[bad], t1[bad])
            out = np.maximum(out, bound)
        return out

    def _projects_inside(self, plane, t0, t1):
        """True where the arc projects inside its chord: both end tangents point along the
        chord, the arc turns the short way (the cross of the end tangents against its bulge),
        and it spans under a quarter turn of t. A convex planar arc so placed has a monotone
        projection on its chord, so its distance to the chord line is that to the chord."""
        x0, x1 = self.rim_point(plane, t0), self.rim_point(plane, t1)
        xm = self.rim_point(plane, 0.5 * (t0 + t1))
        tan0, tan1 = self.rim_tangent(plane, t0), self.rim_tangent(plane, t1)
        chord = x1 - x0
        n = self.planes[plane, :3]
        forward = (np.einsum("ij,ij->i", tan0, chord) > 0) & (np.einsum("ij,ij->i", tan1, chord) > 0)
        turn = _cross(tan0, tan1) @ n
        bulge = _cross(chord, xm - x0) @ n
        return forward & (turn * bulge < 0) & (t1 - t0 < 0.5 * math.pi)

    def _subdivided_bound(self, plane, pc, t0, t1, parts: int = 64):
        """For coarse segments: split each into ``parts`` sub-arcs; the distance of a point
        to the chord is at most its distance to its sub-chord plus the larger distance of
        that sub-chord's ends to the chord (distance to a segment is convex)."""
        out = np.empty(len(t0))
        for i, (a, b) in enumerate(zip(t0, t1)):
            ts = np.linspace(a, b, parts + 1)
            sub = self.segment_bounds(Piece(a, b, plane if plane == pc.lo else APEX,
                                            plane if plane == pc.hi else APEX, False), ts)
            pts = self.rim_point(plane, ts)
            d = _point_segment_distance(pts, pts[0], pts[-1])
            out[i] = float(np.max(sub + np.maximum(d[:-1], d[1:])))
        return out

    # ---- the polyhedron -------------------------------------------------------------------
    def _assemble(self, angles) -> _Build:
        q = self.quadric
        positions, labels = [], []
        special = []  # ids of vertices that may coincide (merged by distance)

        def add(x, label=None):
            if label is None:
                x = np.asarray(x, float)
                for vid in special:
                    if np.linalg.norm(positions[vid] - x) <= self._tol:
                        return vid
                on = set(np.nonzero(np.abs(self.planes[:, :3] @ x + self.planes[:, 3]) <= self._tol)[0].tolist())
                positions.append(x)
                labels.append(on)
                special.append(len(positions) - 1)
                return len(positions) - 1
            positions.append(np.asarray(x, float))
            labels.append(label)
            return len(positions) - 1

        build = _Build(positions, labels, [], [], [])
        live = self._live()
        closed = bool(live) and len(live) == len(self.pieces)
        apex = getattr(q, "apex", None)
        # Runs: consecutive live pieces (the whole turn where all are live).
        order = list(range(len(self.pieces)))
        if not closed and self.pieces:
            first_empty = next(i for i, pc in enumerate(self.pieces) if pc.empty)
            order = order[first_empty:] + order[:first_empty]
        live_index = {id(pc): i for i, pc in enumerate(live)}
        runs, current = [], []
        for i in order:
            pc = self.pieces[i]
            if pc.empty:
                if current:
                    runs.append(current)
                current = []
            else:
                current.append(pc)
        if current:
            runs.append(current)
        for run in runs:
            ts, seg_piece, boundary = [], [], []
            for pc in run:
                a = np.array(angles[live_index[id(pc)]], float)
                seg_piece.extend([pc] * (len(a) - 1))
                if ts:
                    a = a + round((ts[-1] - a[0]) / (2 * math.pi)) * 2 * math.pi
                    a = a[1:]
                else:
                    boundary.append(0)
                ts.extend(a.tolist())
                boundary.append(len(ts) - 1)
            ts = np.array(ts)
            if closed:
                ts = ts[:-1]  # the last sample is the first, a turn later
            n = len(ts)
            is_boundary = np.zeros(n, bool)
            is_boundary[[b % n for b in boundary]] = True
            lo_id, hi_id = np.zeros(n, int), np.zeros(n, int)
            # Each sample's two rims are those of the piece of the segment ending at it;
            # their s and points for all samples at once, per plane (the loop below only
            # numbers the vertices).
            owner = [seg_piece[k - 1] if k > 0 else (seg_piece[-1] if closed else seg_piece[0]) for k in range(n)]
            rims = (np.array([pc.lo for pc in owner]), np.array([pc.hi for pc in owner]))
            ss, xs = (np.empty(n), np.empty(n)), (np.empty((n, 3)), np.empty((n, 3)))
            for side in (0, 1):
                for plane in np.unique(rims[side]).tolist():
                    at = rims[side] == plane
                    ss[side][at] = self._s_only(plane, ts[at])
                    xs[side][at] = apex if plane == APEX else q.points(ts[at], ss[side][at])
            lo_s, hi_s = ss
            for k in range(n):
                ids = []
                for side in (0, 1):
                    plane = int(rims[side][k])
                    if plane == APEX:
                        ids.append(add(apex))
                    else:
                        x = xs[side][k]
                        ids.append(add(x) if is_boundary[k] else add(x, {plane}))
                if ids[0] != ids[1] and np.linalg.norm(positions[ids[0]] - positions[ids[1]]) <= self._tol:
                    ids[1] = ids[0]
                lo_id[k], hi_id[k] = ids
            for k in range(n if closed else n - 1):
                k1 = (k + 1) % n
                t0, t1 = ts[k], ts[k1] + (2 * math.pi if k1 < k else 0.0)
                pc = seg_piece[k]
                ring = [(hi_id[k], ts[k], hi_s[k], pc.hi == APEX), (hi_id[k1], ts[k1], hi_s[k1], pc.hi == APEX),
                        (lo_id[k1], ts[k1], lo_s[k1], pc.lo == APEX), (lo_id[k], ts[k], lo_s[k], pc.lo == APEX)]
                ring = [r for i, r in enumerate(ring) if r[0] != ring[i - 1][0]]
                if len(ring) >= 3:
                    build.side_polys.append((ring, 0.5 * (t0 + t1)))
                for plane in (pc.lo, pc.hi):
                    if plane != APEX:
                        build.rim_segments.append((plane, t0, t1))
            build.angles.extend(ts.tolist())
        for x in self._corners:
            add(x)
        return build

    def _faces(self, build: _Build):
        """Plane faces: (plane, ordered geometric ids) with at least three corners."""
        pos = np.array(build.positions)
        faces = []
        for i, pl in enumerate(self.planes):
            ids = [v for v, lab in enumerate(build.labels) if i in lab]
            if len(ids) < 3:
                continue
            n = pl[:3]
            u = _cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
            u /= np.linalg.norm(u)
            v = _cross(n, u)
            x = pos[ids]
            c = x.mean(axis=0)
            ang = np.arctan2((x - c) @ v, (x - c) @ u)
            ids = [ids[j] for j in np.argsort(ang, kind="stable")]
            poly = pos[ids]
            newell = _cross(poly, np.roll(poly, -1, axis=0)).sum(axis=0) @ n  # twice its area
            extent = float(np.max(np.linalg.norm(poly - poly[0], axis=1)))
            if newell <= 2.0 * self._tol * extent:
                # The plane only touches K (an edge or a point): its corners lie within the
                # labels' tolerance of one line. Measured against the face's own extent, not
                # the body's size: a real face of 1e-9 x size^2 (check_bodies' polyhedron 708,
                # a triangle with edges of 4e-5 and 6e-5) was dropped, leaving a hole.
                continue
            faces.append((i, ids))
        return faces

    def mesh(self, build: _Build, max_deviation: float, tolerance: float | None) -> Mesh:
        q = self.quadric
        pos_geo = np.array(build.positions).reshape(-1, 3)
        positions, normals, interp, vertex_ids = [], [], [], []
        polygons, tris, tri_poly = [], [], []

        def render(gid, normal, weight):
            positions.append(pos_geo[gid])
            normals.append(normal)
            interp.append(normal * weight)
            vertex_ids.append(gid)
            return len(positions) - 1

        side_cache = {}
        side = build.side_polys
        # The side's normals, weights and windings for every polygon at once (per vertex
        # they were some 20,000 numpy calls at a fine tolerance); the loop only numbers them.
        if side:  # (a polyhedron has none)
            n_mid_all = q.normal(np.array([t_mid for _, t_mid in side], float))
            ring_ts = np.array([t for ring, _ in side for _, t, _, is_apex in ring if not is_apex], float)
            ring_ss = np.array([s for ring, _ in side for _, _, s, is_apex in ring if not is_apex], float)
            n_ring, w_ring = q.normal(ring_ts), q.interpolation_weight(ring_ss).tolist()
        flip = np.zeros(len(side), bool)
        sizes = np.array([len(ring) for ring, _ in side], int)
        for size in np.unique(sizes).tolist():
            which = np.nonzero(sizes == size)[0]
            p = pos_geo[np.array([[r[0] for r in side[i][0]] for i in which.tolist()], int).reshape(-1, size)]
            newell = _cross(p, np.roll(p, -1, axis=1)).sum(axis=1)
            flip[which] = np.einsum("ij,ij->i", newell, n_mid_all[which]) < 0
        j = 0
        for i, (ring, _) in enumerate(side):
            n_mid = n_mid_all[i]
            ids = []
            for gid, t, _, is_apex in ring:
                if is_apex:  # one copy per triangle: its normal there is weighted to 0
                    ids.append(render(gid, n_mid, 0.0))
                    continue
                key = (gid, t)
                if key not in side_cache:
                    side_cache[key] = render(gid, n_ring[j], float(w_ring[j]))
                j += 1
                ids.append(side_cache[key])
            polygons.append(ids[::-1] if flip[i] else ids)
        for plane, ring in self._faces(build):
            n = self.planes[plane, :3]
            polygons.append([render(g, n, 1.0) for g in ring])
        for k, poly in enumerate(polygons):
            poly = np.array(poly)
            corner = balanced_triangulation(len(poly)) if len(poly) > 4 else (_QUAD if len(poly) == 4 else _TRIANGLE)
            tris.append(poly[corner])
            tri_poly.append(np.full(len(corner), k))
        offsets = np.concatenate([[0], np.cumsum([len(p) for p in polygons])])
        return Mesh(positions=np.array(positions, float), normals=np.array(normals, float),
                    triangles=np.concatenate(tris).astype(np.int64),
                    triangle_polygon=np.concatenate(tri_poly).astype(np.int64),
                    polygon_indices=np.concatenate([np.array(p) for p in polygons]).astype(np.int64),
                    polygon_offsets=offsets.astype(np.int64), vertex_ids=np.array(vertex_ids, np.int64),
                    angles=np.array(build.angles, float), max_deviation=float(max_deviation),
                    tolerance=tolerance, body=self, interpolation_normals=np.array(interp, float))

    # ---- public ---------------------------------------------------------------------------
    def check_tolerance(self, tolerance: float) -> None:
        _check_tolerance_value(tolerance)
        if getattr(self.quadric, "doubly_curved", False):
            eps = tolerance / self._sphere.scale_bound()
            if 4 * math.pi / (2.6 * eps) > 4 * MAX_SEGMENTS:
                raise SceneError(f"tessellation.tolerance = {tolerance!r}: would need about "
                                 f"{int(4 * math.pi / (2.6 * eps)):,} facets; at most {4 * MAX_SEGMENTS:,} "
                                 "are allowed (use a larger tolerance)")
        elif self.quadric is not None:
            self._placement(tolerance, None, estimate_only=True)

    def tessellate(self, tolerance: float | None = None, segments: int | None = None) -> Mesh:
        if (tolerance is None) == (segments is None):
            raise SceneError("tessellation: give exactly one of tolerance or segments")
        if segments is not None:
            if isinstance(segments, bool) or not isinstance(segments, (int, np.integer)) or segments < 3:
                raise SceneError(f"tessellation.segments = {segments!r}: must be an integer >= 3")
            if segments > MAX_SEGMENTS:
                raise SceneError(f"tessellation.segments = {segments!r}: must be an integer <= {MAX_SEGMENTS}")
            segments = int(segments)
        else:
            _check_tolerance_value(tolerance)
        if getattr(self.quadric, "doubly_curved", False):
            return self._doubly_curved_mesh(tolerance, segments)
        angles = self._placement(tolerance, segments) if self.quadric is not None else []
        worst = max([self.segment_bounds(pc, a).max() for pc, a in zip(self._live(), angles)], default=0.0)
        return self.mesh(self._assemble(angles), worst, tolerance)

    # ---- exact measures ---------------------------------------------------------------------
    def _exact_measures(self):
        """(volume, area) of the true body. Each plane face: the reference polyhedron's
        polygon plus, for each rim chord on it, the area between arc and chord,
        1/2 |integral of ((X - X(t0)) x X') . n dt| (composite 20-point Gauss-Legendre,
        halved until two estimates agree to 1e-13). The side: the quadric's area density
        integrated the same way. Volume by the divergence theorem about the quadric's
        reference point (the cone's apex, where the side adds nothing)."""
        build = self._reference
        pos = np.array(build.positions).reshape(-1, 3)
        face_area = np.zeros(len(self.planes))
        for plane, ring in self._faces(build):
            p = pos[ring] - pos[ring[0]]  # about a corner: no cancellation for a face far from 0
            face_area[plane] += 0.5 * _cross(p, np.roll(p, -1, axis=0)).sum(axis=0) @ self.planes[plane, :3]
        lateral_area = lateral_volume = 0.0
        if self.quadric is not None:
            segs = np.array([(plane, t0, t1) for plane, t0, t1 in build.rim_segments]).reshape(-1, 3)
            for plane in np.unique(segs[:, 0]).astype(int):
                mine = segs[segs[:, 0] == plane]
                n = self.planes[plane, :3]
                x0 = self.rim_point(plane, mine[:, 1])

                def fan(t, plane=plane, n=n, x0=x0):  # t: (segments, nodes)
                    x, dx = self.rim_curve(plane, t)
                    return 0.5 * _cross(x - x0[:, None], dx) @ n

                face_area[plane] += np.abs(_integrate(fan, mine[:, 1], mine[:, 2], atol=1e-16 * self.size ** 2)).sum()
            q = self.quadric
            for pc in self._live():
                def lo_hi(t, pc=pc):
                    return self._s_only(pc.lo, t), self._s_only(pc.hi, t)

                lateral_area += _integrate(lambda t: q.lateral_area_density(t, *lo_hi(t)), pc.t0, pc.t1,
                                           atol=1e-16 * self.size ** 2)
                if not getattr(q, "lateral_volume_vanishes", False):  # (the cone's is 0 about its apex)
                    lateral_volume += _integrate(lambda t: q.lateral_volume_density(t, *lo_hi(t)), pc.t0, pc.t1,
                                                 atol=1e-16 * self.size ** 3)
        if self.quadric is not None and self._live():
            ref = self.quadric.volume_reference()
        else:  # no side: about the body's own middle (far from it, h . A cancels: a small body lost digits)
            ref = pos.mean(axis=0) if len(pos) else np.zeros(3)
        heights = -(self.planes[:, :3] @ ref + self.planes[:, 3])
        volume = (float(heights @ face_area) + lateral_volume) / 3.0
        area = float(face_area.sum()) + lateral_area
        self.face_areas = face_area
        self.lateral_area = lateral_area
        return volume, area

    def volume(self) -> float:
        return self._measures[0]

    def area(self) -> float:
        return self._measures[1]

    def centre(self) -> np.ndarray:
        """The point the object turns about: the middle of the body's bounding box (its
        rims sampled at 720 a turn, and its corners)."""
        if getattr(self.quadric, "doubly_curved", False):
            pos = self._reference_hull
            return 0.5 * (pos.min(axis=0) + pos.max(axis=0))
        pts = [np.array(self._reference.positions).reshape(-1, 3)]
        for pc in self._live():
            t = np.linspace(pc.t0, pc.t1, max(2, int(720 * (pc.t1 - pc.t0) / (2 * math.pi)) + 2))
            for plane in (pc.lo, pc.hi):
                pts.append(self.quadric.points(t, self.s_on(plane, t)[0]))
        pos = np.concatenate(pts)
        return 0.5 * (pos.min(axis=0) + pos.max(axis=0))

    def __repr__(self) -> str:
        return f"ConvexBody({self.words}; {len(self.planes)} planes)"


def _check_tolerance_value(tolerance) -> None:
    if isinstance(tolerance, bool) or not isinstance(tolerance, (int, float)) \
            or not math.isfinite(tolerance) or tolerance <= 0:
        raise SceneError(f"tessellation.tolerance = {tolerance!r}: must be a finite number > 0")


def _integrate(f, t0, t1, rtol=1e-13, atol=0.0):
    """Integrals of f over each [t0[i], t1[i]] (scalars or arrays; f takes an array of t
    shaped (intervals, nodes)): composite 20-point Gauss-Legendre, every interval's panels
    halved until two estimates agree to rtol (relative) + atol."""
    scalar = np.ndim(t0) == 0
    t0, t1 = np.atleast_1d(np.asarray(t0, float)), np.atleast_1d(np.asarray(t1, float))
    panels, prev = 2, None
    while True:
        frac = np.linspace(0.0, 1.0, panels + 1)
        edges = t0[:, None] + (t1 - t0)[:, None] * frac[None, :]
        mid, half = 0.5 * (edges[:, 1:] + edges[:, :-1]), 0.5 * np.diff(edges, axis=1)
        t = (mid[..., None] + half[..., None] * _GL_X).reshape(len(t0), -1)
        value = (f(t).reshape(len(t0), panels, -1) * _GL_W * half[..., None]).sum(axis=(1, 2))
        if prev is not None and np.all(np.abs(value - prev) <= rtol * np.abs(value) + atol) or panels >= 1 << 10:
            return float(value[0]) if scalar else value
        prev, panels = value, panels * 2


def _point_segment_distance(p, s0, s1):
    d = s1 - s0
    w = p - s0
    u = np.clip((w @ d) / max(float(d @ d), 1e-300), 0.0, 1.0)
    return np.linalg.norm(w - u[:, None] * d, axis=-1)
