"""The convex hull of a torus (major radius R, tube radius r, axis z): two discs of radius
R at z = +-r and the outer half of the torus, a tube of circles. Its own case: a surface of
revolution tessellated on a grid of meridians (angle theta about the axis) and tube angles
phi in [-pi/2, pi/2], cut by any planes (``planes``: rows [A, B, C, D], each keeping
A x + B y + C z + D <= 0) that leave a solid.

The polyhedron: vertices X(theta_i, phi_j) = ((R + r cos phi) cos theta, (...) sin theta,
r sin phi). Each grid cell is an isosceles trapezoid (planar: symmetric about its middle
meridian plane); the discs are the n-gons of the rims phi = +-pi/2.

The certificate, a proven bound with a stated margin: a point X(theta, phi) of a cell is
at most r (1 - cos(dphi / 2)) from the meridian chord at theta (the tube circle's sagitta),
and a point M of that chord is at most rho_M (1 - cos(dtheta / 2)) <= (R + r)(1 - cos(dtheta/2))
from the trapezoid (the trapezoid's section at M's height is the chord of M's parallel
circle); the sum bounds every point of the true surface, so (deviation.py) the two-sided
distance.

Cut by planes (H the intersection of their half-spaces, K = T n H the body, T the hull):
the polyhedron is P = P_T n H, the grid's polyhedron P_T clipped by the planes
(polyhedron_clip.py), so P is inside K. Its bound, proven with a stated margin: take X in
K. The grid's bound b gives Y in P_T with |X - Y| <= b, so Y is outside each plane by at
most b (f_i(Y) <= f_i(X) + b <= b, f_i(x) = n_i . x + D_i, |n_i| = 1). Let c be a point of
P (the mean of its vertices, or the point farthest from the nearest plane, whichever gives
the smaller bound) and rho = min_i -f_i(c) > 0 its clearance from the planes. Then
Z = (1 - t) Y + t c with t = b / (b + rho) is in P_T (convex) and f_i(Z) <= (1 - t) b -
t rho = 0 for every i, so Z is in P, and
    |X - Z| <= b + t |Y - c| <= b (1 + D_c / (b + rho)),
(per plane: Y is outside plane i by at most beta_i = min(b, h_T(n_i) + D_i)^+, h_T(n) =
R |n_xy| + r the hull's support function, and c clears it by rho_i, so t = max_i beta_i /
(beta_i + rho_i) will do: a plane that leaves T whole costs nothing).

The same argument cell by cell is usually far tighter (both are proven; max_deviation is
the smaller). K's extreme points are points of the tube (each on a grid cell C, whose
trapezoid holds a Y within b) and points where three planes meet (the discs' z = +-r
counted). On a cell whose four corners are kept the trapezoid is in P: b. On a cut cell,
Y is outside plane i by at most beta_i = min(b, max over C's corners of f_i)^+ (f_i is
linear on the trapezoid), and any c in P (checked against P_T's faces and the planes) near
C gives b + t max_v |v - c| (v C's corners, t as above with c's clearances); c is tried
along the planes' and the tube's inward normals, towards the body's centres, and halfway
between, at a few distances. A cell whose corners are all more than b outside one plane
holds no point of K (its patch is within b of its trapezoid). A meeting point of three
planes is in P when it is in P_T (distance 0); if one lies in K but outside P_T only the
global bound is used.
D_c the largest distance from c of a vertex of P_T clipped by the planes moved out by b
(which holds every such Y). So that is max_deviation, and the grid is refined (b down by
the factor 1 + D_c / (b + rho), about the body's diameter over its clearance) until it is
within the tolerance. The margin is that factor: a cut body needs about that many times
the cells of the uncut hull at the same tolerance. Where the refinement's step lands
below half the tolerance (the bound grows faster than the grid's on a thin cut), the grid
is coarsened back by bisection between the last grid refused and the one certified.

Exact measures, uncut (Pappus): volume 2 pi (r R^2 + pi r^2 R / 2 + 2 r^3 / 3), area
2 pi R^2 + 2 pi^2 r R + 4 pi r^2. Cut: by horizontal sections (torus_sections.py: an
adaptive quadrature of closed-form sections, its error estimate stated).
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import SceneError
from .mesh import Mesh
from .normal_field import TorusTube
from .polyhedron_clip import Polyhedron, clip
from .tessellate import MAX_SEGMENTS, balanced_triangulation
from .torus_sections import SectionMeasures

__all__ = ["TorusHull"]

# A certified grid whose bound is at or above this share of the tolerance is kept as it
# is; below it, up to _COARSEN_STEPS bisections (each a clip and a bound, a few ms to tens)
# look for a coarser one, until one is within _CLOSE_ENOUGH of the tolerance.
_COARSE_ENOUGH = 0.5
_CLOSE_ENOUGH = 0.8
_COARSEN_STEPS = 6


class TorusHull:
    kind = "torus_hull"

    def __init__(self, major: float, minor: float, planes=()):
        if not minor < major:
            raise SceneError(f"body.b = {minor!r}: the tube radius must be less than the major radius "
                             f"body.a = {major!r} (else the torus has no hole and is not this body)")
        self.R, self.r = float(major), float(minor)
        self.words = f"convex hull of the torus R = {major:g}, r = {minor:g}"
        self.size = 2 * (self.R + self.r)
        self.planes = _unit_planes(planes)
        self._eps = 1e-12 * self.size
        self._measures = None
        if len(self.planes):
            self.words += f", cut by {len(self.planes)} plane{'s' if len(self.planes) > 1 else ''}"
            self._measure_cut()

    # ---- the grid ----------------------------------------------------------------------
    def bound(self, n_theta: int, n_phi: int) -> float:
        return (self.r * (1 - math.cos(math.pi / (2 * n_phi))) +
                (self.R + self.r) * (1 - math.cos(math.pi / n_theta)))

    def counts(self, tolerance: float) -> tuple[int, int]:
        """The grid with the fewest cells within ``tolerance``: each term's share chosen
        in proportion that minimises n_theta x n_phi (equal shares of the error)."""
        best = None
        for share in np.linspace(0.2, 0.8, 25):
            e1, e2 = share * tolerance, (1 - share) * tolerance
            n_phi = math.ceil(math.pi / (2 * math.acos(max(-1.0, 1 - e1 / self.r))))
            n_theta = max(3, math.ceil(math.pi / math.acos(max(-1.0, 1 - e2 / (self.R + self.r)))))
            if self.bound(n_theta, n_phi) <= tolerance and (best is None or n_theta * n_phi < best[0] * best[1]):
                best = (n_theta, n_phi)
        return best

    def _grid(self, n_theta, n_phi) -> Polyhedron:
        """P_T: the grid's vertices and faces (tags: "tube", or the disc's normal z). The
        last one is kept: a certification step asks for it three times."""
        cached = getattr(self, "_last_grid", None)
        if cached is not None and cached[0] == (n_theta, n_phi):
            return cached[1]
        theta = 2 * math.pi * np.arange(n_theta) / n_theta
        phi = -0.5 * math.pi + math.pi * np.arange(n_phi + 1) / n_phi
        th, ph = np.meshgrid(theta, phi, indexing="ij")  # (n_theta, n_phi + 1)
        rho = self.R + self.r * np.cos(ph)
        grid = np.stack([rho * np.cos(th), rho * np.sin(th), self.r * np.sin(ph)], axis=-1)
        grid[:, 0, 2], grid[:, -1, 2] = -self.r, self.r  # the rims exactly in the disc planes
        gid = np.arange(n_theta * (n_phi + 1)).reshape(n_theta, n_phi + 1)
        ii, jj = np.meshgrid(np.arange(n_theta), np.arange(n_phi), indexing="ij")
        i1 = (ii + 1) % n_theta
        # Counter-clockwise seen from outside: phi grows upwards, theta to the right.
        quads = np.stack([gid[ii, jj], gid[i1, jj], gid[i1, jj + 1], gid[ii, jj + 1]], axis=-1).reshape(-1, 4)
        discs = [gid[::-1, 0], gid[:, n_phi]]
        sizes = np.r_[np.full(len(quads), 4), n_theta, n_theta]
        starts = np.r_[0, np.cumsum(sizes[:-1])]
        flat = (np.concatenate([quads.ravel()] + discs), starts, sizes)
        poly = Polyhedron(grid.reshape(-1, 3), list(quads) + discs, ["tube"] * len(quads) + [-1.0, 1.0], flat)
        self._last_grid = ((n_theta, n_phi), poly, quads)
        return poly

    def _grid_planes(self, n_theta, n_phi):
        """_face_planes of the grid P_T, from its arrays (kept with the grid)."""
        cached = self._last_grid
        if cached[0] != (n_theta, n_phi):
            self._grid(n_theta, n_phi)
            cached = self._last_grid
        if len(cached) < 4:
            # Column 0's trapezoids by Newell's normal; column i's are those turned by
            # theta_i about the axis (the grid is invariant under that turn), at the same offsets.
            poly, quads = cached[1], cached[2]
            p = poly.points[quads[:n_phi]]  # (n_phi, 4, 3)
            n0 = np.cross(p, np.roll(p, -1, axis=1)).sum(axis=1)
            n0 /= np.linalg.norm(n0, axis=1, keepdims=True)
            off0 = np.einsum("qvd,qd->qv", p, n0).max(axis=1)
            theta = 2 * math.pi * np.arange(n_theta) / n_theta
            c, s_ = np.cos(theta)[:, None], np.sin(theta)[:, None]
            n = np.stack([c * n0[:, 0] - s_ * n0[:, 1], s_ * n0[:, 0] + c * n0[:, 1],
                          np.broadcast_to(n0[:, 2], (n_theta, n_phi))], axis=-1).reshape(-1, 3)
            normals = np.vstack([n, [[0.0, 0.0, -1.0], [0.0, 0.0, 1.0]]])
            offsets = np.r_[np.tile(off0, n_theta), self.r, self.r]
            self._last_grid = cached = (*cached, (normals, offsets))
        return cached[3]

    def _clipped(self, n_theta, n_phi, offset=0.0) -> Polyhedron:
        poly = self._grid(n_theta, n_phi)
        for k, pl in enumerate(self.planes):
            poly = clip(poly, (*pl[:3], pl[3] - offset), k, self._eps)
            if not poly.faces:
                break
        return poly

    def _cut_bound(self, n_theta, n_phi, poly) -> float:
        """max_deviation of P = P_T n H (the proof in the module's docstring): the local
        bound over the cut cells, and the global one where a corner of the planes lies
        outside P_T (or the local one finds no centre for some cell); inf where P has no
        interior point clear of the planes."""
        b = self.bound(n_theta, n_phi)
        if not len(self.planes):
            return b
        if len(poly.points) < 4:
            return math.inf
        grid = self._grid(n_theta, n_phi)
        quads = self._last_grid[2]  # (the grid's trapezoids as rows of point ids)
        normals, offsets = self._grid_planes(n_theta, n_phi)
        centres = [c for c in (poly.points.mean(axis=0), _deepest_point(poly, self.planes)) if c is not None]
        whole = self._global_bound(n_theta, n_phi, poly, b, centres)
        if self._corner_outside(normals, offsets):
            return whole
        return min(whole, self._local_bound(grid.points[quads], n_theta, normals, offsets, b, centres))  # both proven

    def _local_bound(self, corners, n_theta, normals, offsets, b, centres) -> float:
        """max over the tube's cells of the bound for the points of K on the cell: b where
        all four corners are kept (the trapezoid is in P); on a cut cell C,
        b + t max_v |v - c| for a centre c in P near C (tried along the planes' inward
        normals, the tube's inward normal and towards the body's centres, at a few
        distances), t = max_i beta_i / (beta_i + rho_i), beta_i = min(b, max_v f_i(v))^+
        (how far a point of C's trapezoid can be outside plane i), rho_i = -f_i(c)."""
        pl = self.planes
        # corners: (F, 4, 3), every trapezoid's
        f = corners @ pl[:, :3].T + pl[:, 3]  # (F, 4, m)
        fmax, fmin = f.max(axis=1), f.min(axis=1)
        # Cut: a corner outside some plane; and not wholly outside one (the cell's surface
        # patch is within b of its trapezoid, so f >= min_v f_v - b on it).
        cut = (fmax > 0.0).any(axis=1) & ~(fmin > b).any(axis=1)
        if not cut.any():
            return b
        corners, beta = corners[cut], np.clip(np.minimum(fmax[cut], b), 0.0, None)  # (K, 4, 3), (K, m)
        mid = corners.mean(axis=1)
        size = np.linalg.norm(corners - mid[:, None], axis=2).max(axis=1)
        inward = -self.surface_normals(mid)
        towards = [(c0 - mid) / np.maximum(np.linalg.norm(c0 - mid, axis=1, keepdims=True), 1e-300) for c0 in centres]
        directions = [inward] + towards
        for n in pl[:, :3]:
            for other in [np.zeros_like(mid), inward] + towards:  # the plane's inward normal, and halfway
                d = other - n
                directions.append(d / np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-300))
        strict = 1e-9 * self.size
        best = np.full(len(mid), math.inf)
        for d in directions:
            for step in (0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0):
                c = mid + (step * size)[:, None] * d
                rho = -(c @ pl[:, :3].T + pl[:, 3])  # (K, m)
                inside = np.all(rho > strict, axis=1) & self._in_grid(c, normals, offsets, strict, n_theta)
                with np.errstate(divide="ignore", invalid="ignore"):
                    t = np.max(np.where(beta > 0, beta / (beta + np.maximum(rho, strict)), 0.0), axis=1)
                reach = np.linalg.norm(corners - c[:, None], axis=2).max(axis=1)
                best = np.minimum(best, np.where(inside, b + t * reach, math.inf))
        return float(max(b, best.max()))

    def _in_grid(self, c, normals, offsets, strict, n_theta) -> np.ndarray:
        """Whether the points c (K, 3) are inside P_T by at least ``strict``: against the discs
        and the trapezoids of the column of meridians holding c's azimuth (within that wedge
        P_T is exactly what lies under the column's trapezoids: each spans the wedge, its
        two meridian edges on the wedge's sides)."""
        n_cells = len(normals) - 2
        n_phi = n_cells // n_theta
        col = np.floor(np.arctan2(c[:, 1], c[:, 0]) % (2 * math.pi) / (2 * math.pi / n_theta)).astype(int) % n_theta
        qn = normals[:n_cells].reshape(n_theta, n_phi, 3)[col]  # (K, n_phi, 3)
        qo = offsets[:n_cells].reshape(n_theta, n_phi)[col]
        ok = np.all(np.einsum("kjd,kd->kj", qn, c) - qo <= -strict, axis=1)
        ok &= np.abs(c[:, 2]) <= self.r - strict
        ok &= np.hypot(c[:, 0], c[:, 1]) > strict  # (the wedge of an axis point is any)
        return ok

    def _corner_outside(self, normals, offsets) -> bool:
        """Whether a point of K where three planes meet (the cutting planes and the discs'
        z = +-r) lies outside P_T: such a point is on no cell, and only the global bound
        covers it."""
        pl = np.vstack([self.planes, [[0.0, 0.0, 1.0, -self.r], [0.0, 0.0, -1.0, -self.r]]])
        from itertools import combinations

        for i, j, k in combinations(range(len(pl)), 3):
            a = pl[[i, j, k], :3]
            if abs(np.linalg.det(a)) < 1e-12:
                continue
            q = np.linalg.solve(a, -pl[[i, j, k], 3])
            rho = math.hypot(q[0], q[1])
            in_t = abs(q[2]) <= self.r + self._eps and rho <= self.R + math.sqrt(max(0.0, self.r ** 2 - q[2] ** 2)) + self._eps
            if not in_t or np.any(pl[:, :3] @ q + pl[:, 3] > self._eps):
                continue  # not a point of K
            if np.any(normals @ q - offsets > self._eps):
                return True
        return False

    def _global_bound(self, n_theta, n_phi, poly, b, centres) -> float:
        """b + t D_c with one centre for all of K (the module's docstring)."""
        # How far Y can be outside plane i: at most b, and at most how far T reaches past
        # it (T's support function R |n_xy| + r |n|): a plane that leaves T whole adds nothing.
        reach = self.R * np.hypot(self.planes[:, 0], self.planes[:, 1]) + self.r + self.planes[:, 3]
        beyond = np.clip(reach, 0.0, b)
        if not beyond.any():
            return b
        wide = None
        best = math.inf
        for c in centres:
            clearance = -(self.planes[:, :3] @ c + self.planes[:, 3])
            if not np.all(clearance > 0):
                continue
            t = float(np.max(beyond / (beyond + clearance)))
            wide = wide if wide is not None else self._clipped(n_theta, n_phi, offset=b)
            d_c = float(np.linalg.norm(wide.points - c, axis=1).max())
            best = min(best, b + t * d_c)
        return best

    def _certified(self, tolerance):
        """(n_theta, n_phi, P, bound) with bound <= tolerance, the grid refined by the
        cut's factor (a SceneError where that needs too many cells). The last one is kept:
        a scene's check of its tolerance and its tessellation ask for the same."""
        cached = getattr(self, "_last_certified", None)
        if cached is not None and cached[0] == tolerance:
            return cached[1]
        result = self._certify(tolerance)
        self._last_certified = (tolerance, result)
        return result

    def _certify(self, tolerance):
        # A body thinner than the tolerance needs cells finer than its thickness (2V/A) to
        # have a vertex inside it at all: start there rather than find it by halving.
        target = tolerance
        if len(self.planes):
            target = min(tolerance, 2.0 * self.volume() / self.area())
        # The last target whose grid was not within the tolerance; at first the tolerance
        # itself where the thickness capped the target (a grid up to it may do).
        refused = tolerance if target < tolerance else None
        for _ in range(12):
            n_theta, n_phi = self.counts(target)
            if n_theta > MAX_SEGMENTS or n_theta * n_phi > 4 * MAX_SEGMENTS:
                raise SceneError(f"tessellation.tolerance = {tolerance!r}: would need {n_theta * n_phi:,} cells; "
                                 f"at most {4 * MAX_SEGMENTS:,} are allowed (use a larger tolerance)")
            tried = self._tried(n_theta, n_phi)
            worst = tried[3]
            if worst <= tolerance:
                return self._coarsest(tolerance, (target, refused), tried)
            refused = target
            # The bound is about proportional to the grid's: scale the grid's target by the excess.
            target = min(0.98 * target, 0.98 * target * tolerance / worst) if math.isfinite(worst) else 0.25 * target
        raise SceneError(f"tessellation.tolerance = {tolerance!r}: could not be certified for this cut "
                         "(use a larger tolerance)")

    def _coarsest(self, tolerance, targets, found):
        """The coarsest grid certified between the target that was (``found``) and the last
        one refused before it (or the tolerance), by bisection of the target on a log scale.
        The step by the excess lands well below the tolerance where the bound grows faster
        than the grid's: on a thin cut, as about target^1.5, so a first try 26 times over
        gave a mesh at a quarter of the tolerance, finer than a smaller tolerance's (found
        by hypothesis: a slab 0.1 r thick, 113 segments at tolerance 0.0275, 107 at 0.00825)."""
        low, high = targets
        if found[3] >= _COARSE_ENOUGH * tolerance:
            return found
        for _ in range(_COARSEN_STEPS):
            if high is None or found[3] >= _CLOSE_ENOUGH * tolerance:
                break
            mid = math.sqrt(low * high)
            n_theta, n_phi = self.counts(mid)
            if n_theta * n_phi >= found[0] * found[1]:  # no coarser grid there
                low = mid
                continue
            tried = self._tried(n_theta, n_phi)
            if tried[3] <= tolerance:
                low, found = mid, tried
            else:
                high = mid
        return found

    def _tried(self, n_theta, n_phi):
        """(n_theta, n_phi, P, its bound): the grid clipped by the planes, and what it certifies."""
        poly = self._clipped(n_theta, n_phi)
        return n_theta, n_phi, poly, self._cut_bound(n_theta, n_phi, poly)

    def check_tolerance(self, tolerance) -> None:
        n_theta, n_phi = self.counts(tolerance)
        if n_theta > MAX_SEGMENTS or n_theta * n_phi > 4 * MAX_SEGMENTS:
            raise SceneError(f"tessellation.tolerance = {tolerance!r}: would need {n_theta * n_phi:,} cells; "
                             f"at most {4 * MAX_SEGMENTS:,} are allowed (use a larger tolerance)")
        if len(self.planes):
            self._certified(tolerance)

    def tessellate(self, tolerance=None, segments=None) -> Mesh:
        if segments is not None:
            n_theta, n_phi, poly, worst = self._tried(int(segments), max(2, int(segments) // 4))
            if not poly.faces:
                raise SceneError(f"tessellation.segments = {segments!r}: too coarse for this cut, nothing of its "
                                 "polyhedron is left (use more segments or a tolerance)")
        else:
            n_theta, n_phi, poly, worst = self._certified(tolerance)
        return self._mesh(poly, n_theta, worst, tolerance)

    def surface_normals(self, x) -> np.ndarray:
        """Unit normals of the outer half-torus at the points x (N, 3) carried onto it
        along the tube circle's radius (exact at points of the surface)."""
        x = np.asarray(x, float)
        rho = np.linalg.norm(x[:, :2], axis=1, keepdims=True)
        # (A point on the axis, a corner of two cuts there, is on no tube face: any finite
        # direction does for it.)
        e = np.where(rho > 0, x[:, :2] / np.where(rho > 0, rho, 1.0), [1.0, 0.0])
        d = np.c_[x[:, :2] - self.R * e, x[:, 2]]
        length = np.linalg.norm(d, axis=1, keepdims=True)
        return np.where(length > 0, d / np.where(length > 0, length, 1.0), [0.0, 0.0, 1.0])

    def _mesh(self, poly: Polyhedron, n_theta, worst, tolerance) -> Mesh:
        """Tube faces share their vertices (one smooth normal each); a disc or cut face
        copies its corners with its plane's normal. The tube's triangles carry the torus's
        normal field (normal_field.TorusTube): per pixel it is evaluated at the seen point,
        since no interpolation of vertex attributes follows it (docs/bodies.md)."""
        pts = poly.points
        positions, normals, vertex_ids, polys = [pts], [self.surface_normals(pts)], [np.arange(len(pts))], []
        count = len(pts)
        for face, tag in zip(poly.faces, poly.tags):
            if tag == "tube":
                polys.append(np.asarray(face))
                continue
            n = np.array([0.0, 0.0, tag]) if isinstance(tag, float) else self.planes[tag, :3]
            positions.append(pts[face])
            normals.append(np.broadcast_to(n, (len(face), 3)))
            vertex_ids.append(np.asarray(face))
            polys.append(count + np.arange(len(face)))
            count += len(face)
        tris, tri_poly = [], []
        tube = np.array([tag == "tube" for tag in poly.tags], bool)  # per polygon, as polys
        for k, ring in enumerate(polys):
            corner = np.array([[0, 1, 2], [0, 2, 3]]) if len(ring) == 4 else balanced_triangulation(len(ring))
            tris.append(ring[corner])
            tri_poly.append(np.full(len(corner), k))
        offsets = np.concatenate([[0], np.cumsum([len(p) for p in polys])])
        theta = 2 * math.pi * np.arange(n_theta) / n_theta
        triangle_polygon = np.concatenate(tri_poly).astype(np.int64)
        field = TorusTube(np.zeros(3), np.array([0.0, 0.0, 1.0]), self.R, tube[triangle_polygon])
        return Mesh(positions=np.concatenate(positions), normals=np.ascontiguousarray(np.concatenate(normals)),
                    triangles=np.concatenate(tris).astype(np.int64),
                    triangle_polygon=triangle_polygon,
                    polygon_indices=np.concatenate(polys).astype(np.int64), polygon_offsets=offsets.astype(np.int64),
                    vertex_ids=np.concatenate(vertex_ids).astype(np.int64), angles=theta,
                    max_deviation=float(worst), tolerance=tolerance, body=self, normal_field=field)

    # ---- measures ------------------------------------------------------------------------
    def _measure_cut(self) -> None:
        """The cut body's measures by sections; refuses nothing or a sliver."""
        from .convex_body import MIN_THICKNESS

        breaks = [-self.r, self.r]
        for tol in (1e-3, 1e-4):
            poly = self._reference = self._clipped(*self.counts(tol * self.size))
            if poly.faces:
                breaks += [float(poly.points[:, 2].min()), float(poly.points[:, 2].max())]
                for k in range(len(self.planes)):
                    on = [v for f, t in zip(poly.faces, poly.tags) if t == k for v in f]
                    if on:
                        breaks += [float(poly.points[on, 2].min()), float(poly.points[on, 2].max())]
                break
        volume, area, faces, tube, discs, v_err, a_err = SectionMeasures(self.R, self.r, self.planes).measures(breaks)
        self._measures = (volume, area)
        self.measure_errors = (v_err, a_err)
        self.face_areas, self.tube_area, self.disc_areas = faces, tube, discs
        thickness = 2.0 * volume / area if area > 0 else 0.0
        if not thickness > MIN_THICKNESS * self.size:
            what = "nothing is left" if volume <= 1e-12 * self.size ** 3 else f"a sliver is left, {thickness:.3g} thick (2V/A)"
            raise SceneError(f"body ({self.words}): {what}, under {MIN_THICKNESS:g} of its size {self.size:.6g}")

    def volume(self) -> float:
        if self._measures is not None:
            return self._measures[0]
        R, r = self.R, self.r
        return 2 * math.pi * (r * R * R + math.pi * r * r * R / 2 + 2 * r ** 3 / 3)

    def area(self) -> float:
        if self._measures is not None:
            return self._measures[1]
        R, r = self.R, self.r
        return 2 * math.pi * R * R + 2 * math.pi ** 2 * r * R + 4 * math.pi * r * r

    def centre(self) -> np.ndarray:
        """The middle of the bounding box (of the fine polyhedron where cut)."""
        if not len(self.planes):
            return np.zeros(3)
        poly = self._reference
        pos = poly.points if len(poly.points) else np.zeros((1, 3))
        return 0.5 * (pos.min(axis=0) + pos.max(axis=0))

    def __repr__(self) -> str:
        return f"TorusHull(R={self.R!r}, r={self.r!r}, {len(self.planes)} planes)"


def _deepest_point(poly: Polyhedron, planes) -> np.ndarray | None:
    """The point of the polyhedron farthest from its nearest cutting plane (a linear
    programme over its faces' planes; scipy's HiGHS), or None if that fails. Any point of
    P will do for the bound; this one makes its clearance the largest."""
    from scipy.optimize import linprog

    # Every face's plane at once: Newell's normal (the sum of p_i x p_i+1 around the face)
    # and the face's mean, by sums over the faces' runs of the flat index array.
    flat, starts, sizes = poly.flattened()
    p = poly.points[flat]
    following = np.arange(1, len(flat) + 1)
    following[starts + sizes - 1] = starts
    n = np.add.reduceat(np.cross(p, p[following]), starts)
    mean = np.add.reduceat(p, starts) / sizes[:, None]
    length = np.linalg.norm(n, axis=1)
    n, mean = n[length > 0] / length[length > 0, None], mean[length > 0]
    faces_a, faces_b = np.c_[n, np.zeros(len(n))], np.einsum("fd,fd->f", n, mean)  # n . c <= n . p0
    rows = np.vstack([faces_a, np.c_[planes[:, :3], np.ones(len(planes))]])  # n . c + D + rho <= 0
    rhs = np.r_[faces_b, -planes[:, 3]]
    try:
        res = linprog([0.0, 0.0, 0.0, -1.0], A_ub=rows, b_ub=rhs,
                      bounds=[(None, None)] * 3 + [(0.0, None)], method="highs")
    except ValueError:
        return None
    if res.status != 0:
        return None
    c = res.x[:3]
    # Back inside P by the solver's own slack: a point a hair outside a face would not do.
    return c if np.all(faces_a[:, :3] @ c <= faces_b + 1e-12) else None


def _unit_planes(planes) -> np.ndarray:
    """The planes as unit-normal rows, exact duplicates dropped."""
    p = np.asarray(planes, dtype=float).reshape(-1, 4)
    norm = np.linalg.norm(p[:, :3], axis=1)
    if np.any(norm == 0.0):
        raise SceneError("body.planes: a plane with A = B = C = 0 has no side to keep")
    p = p / norm[:, None]
    keep = []
    for row in p:
        if not any(np.allclose(row, q, rtol=0, atol=1e-14) for q in keep):
            keep.append(row)
    return np.array(keep).reshape(-1, 4)
