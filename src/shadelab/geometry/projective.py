"""The elliptic paraboloid and one sheet of a two-sheet hyperboloid, as projective images of
the unit sphere: the rest of the doubly curved case of the general body.

A projective map X = P(w) = (L w + l) / (k . w + k0) sends planes to planes, and, where its
denominator keeps one sign, convex sets to convex sets and the convex hull of points to the
convex hull of their images. With

    paraboloid   z >= (x/a)^2 + (y/b)^2:            P(w) = (a u, b v, 1 + w3) / (1 - w3)
    hyperboloid  (z/c)^2 - (x/a)^2 - (y/b)^2 >= 1,  z > 0:  P(w) = (a u, b v, c) / w3

the unit ball (w3 < 1, resp. w3 > 0) maps onto the solid. So the body is P(K'), K' the ball
cut by the planes' preimages, and the polyhedron is P of ellipsoid.py's sphere-space hull:
its vertices on the true surface, its hull the image's hull (watertight, convex).

The certificate: the polyhedron P (inscribed: its vertices lie on the body's boundary, so
P is inside the convex body K) and K are two nested convex bodies, and for those the
two-sided distance of their boundaries is the Hausdorff distance of the solids,
d = max over unit u of h_K(u) - h_P(u) (h the support functions; a point x of P's boundary
with outward normal u is at most h_K(u) - u . x from K's boundary along u, and a point of
K's boundary outside P is its distance from P). Three proven upper bounds of d; the
certificate is the least of the three (each one a whole, never mixed facet by facet: two
of them pair surface points with facets along different rays):

* The normal-cone bound (the tight one). Every unit u lies in the normal cone of some
  vertex v of P, where h_P(u) = u . v; that cone is spanned by the outward unit normals n_i
  of the faces at v (curved facets and plane faces), u = sum mu_i n_i, mu_i >= 0. The
  function g(u) = h_K(u) - u . v is sublinear (a support function minus a linear one), so
  g(u) <= sum mu_i g(n_i), and g(n_i) = h_K(n_i) - h_P(n_i) = H_i, the height of the cap
  of K beyond face i's plane: 0 for a plane face (it lies on K's plane), in closed form for
  a curved facet (below). With a unit m such that m . n_i >= gamma_v > 0 for the curved
  facets at v and m . p_j >= 0 for the planes at v, 1 = |u| >= u . m >= gamma_v sum over
  the curved mu_i, so g(u) <= max over curved facets at v of H_i / gamma_v. Hence
  d <= max over curved facets tau of H_tau / min over tau's corners of gamma_v. m is the
  mean of the curved normals at v (at a rim vertex turned into the planes' half-spaces,
  projected onto a plane's or two planes' common tangent); gamma_v = cos of the angle
  between neighbouring facet normals, about 1 - 0.01 at tolerance 1e-2: the margin over the
  cap height, which is itself what a facet's deviation is (r - sqrt(r^2 - R^2) on a sphere).
  At a rim vertex where the surface meets a plane at angle phi that margin grows to
  1 / sin phi (the plane face's own H is 0): 2.8 on a flat hyperboloid's rim. There the
  cone is cut into small ones instead (_rim_vertex_bounds): its generators projected onto
  the plane m . x = 1 (m from C towards v, so m . u > 0 on the cone), their polygon fanned
  into triangles, each cut into 12 x 12; a small cone of unit corners w_k has
  g <= max_k g(w_k) / gamma_s (the same sublinearity, gamma_s = min_k w_k . their mean,
  about 0.99), and g(w) = h_K(w) - w . v from the same upper bound of h_K as H (below).
  The least of the two per vertex (both bound the same maximum of g over v's cone).
  Since H_tau = h_K(n_tau) - h_P(n_tau) is itself one value of h_K - h_P, max H_tau is a
  lower bound of d: the certificate is at most max 1 / gamma times the true distance.
* The cap bound (the first version's). Let C be the mean of the real vertices. A point y
  of the true surface lies on a ray from C that leaves the hull at a point x of some face;
  on a plane face y = x; on a curved facet tau, |y - x| <= H_tau max_k |X_k - C| / delta_C
  (delta_C the distance of C from tau's plane; a norm is convex). Its margin is the ray's
  slant: several times H on a flat hyperboloid near its vertex.
* The stretch bound: in sphere space, a point y' of the true surface and the point x' of
  a curved facet on the ray from c' (ellipsoid.py) are at most b' = s max_k |v_k - c'| /
  delta_c apart, both in the cap the facet's plane cuts off, which lies in the ball B(q, R)
  about the facet's circumcentre q (radius R, its circumradius). P maps that ray to a ray,
  and |P(y') - P(x')| <= max over B(q, R) of ||DP|| x b', where DP = (L - P(w) k^T) /
  (k . w + k0) gives ||DP|| <= ||L|| / d + (|L q + l| + ||L|| R) |k| / d^2 with
  d = k . q + k0 - |k| R > 0. (It stays finite where a facet's cap is unbounded.)

H_tau, the cap height: max over K of n . X, minus the facet plane's offset o (n pointing
away from C). max over K of n . X: at the quadric's support point (the surface point whose
outward normal is n: closed form) where that point is in K; else the maximum lies on a
plane face's boundary: at a corner, or on a kept rim arc, the image of a sphere-space
circle arc on which n . P(w) is linear-fractional: its maximum at an arc's end or at one
of two angles in closed form (rim_maxima).

Measures by stated quadrature: the plane faces are their polygons plus, per rim chord, the
area between chord and rim (the rim is P of a circle arc: composite Gauss-Legendre of the
fan integral); the curved patch's area and its divergence term by its curved facets, each
cut into 8 x 8 and 16 x 16 triangles projected onto the surface, Richardson-extrapolated.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import SceneError
from .ellipsoid import SphereSpaceBody, small_triangles

__all__ = ["Paraboloid", "HyperboloidSheet"]

_GL_X, _GL_W = np.polynomial.legendre.leggauss(20)


@dataclass(frozen=True)
class Paraboloid:
    """z >= (x/a)^2 + (y/b)^2: opens towards +z, vertex at the origin."""

    a: float
    b: float
    name = "elliptic paraboloid"
    doubly_curved = True
    is_sphere = False

    @property
    def size(self) -> float:
        return max(self.a, self.b)

    def projective(self):
        L = np.diag([self.a, self.b, 1.0])
        return L, np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.0, -1.0]), 1.0

    def gradient(self, x):
        """The outward gradient of the implicit function at x (affine in x: Ellipsoid.gradient)."""
        return np.stack([2 * x[..., 0] / self.a ** 2, 2 * x[..., 1] / self.b ** 2, -np.ones(x.shape[:-1])], axis=-1)

    def normal_at(self, x):
        g = self.gradient(x)
        return g / np.linalg.norm(g, axis=-1, keepdims=True)

    def inside(self, x, tol):
        return (x[..., 0] / self.a) ** 2 + (x[..., 1] / self.b) ** 2 <= x[..., 2] + tol

    def support_point(self, n):
        """Per unit row n, the point of the surface whose outward normal is n, where n . X
        is largest over the solid: (-a^2 n_x, -b^2 n_y, (a^2 n_x^2 + b^2 n_y^2) / (2 n_z)) / (2 n_z),
        n_z < 0 (elsewhere n . X is unbounded: nan)."""
        n = np.asarray(n, float)
        nz = np.where(n[..., 2] < 0, n[..., 2], np.nan)
        x, y = -self.a ** 2 * n[..., 0] / (2 * nz), -self.b ** 2 * n[..., 1] / (2 * nz)
        return np.stack([x, y, (x / self.a) ** 2 + (y / self.b) ** 2], axis=-1)

    def sphere_space(self, planes, words):
        return ProjectiveBody(self, planes, words)


@dataclass(frozen=True)
class HyperboloidSheet:
    """(z/c)^2 - (x/a)^2 - (y/b)^2 >= 1, z > 0: the upper sheet's convex inside, vertex (0, 0, c)."""

    a: float
    b: float
    c: float
    name = "hyperboloid sheet"
    doubly_curved = True
    is_sphere = False

    @property
    def size(self) -> float:
        return max(self.a, self.b, self.c)

    def projective(self):
        L = np.diag([self.a, self.b, 0.0])
        return L, np.array([0.0, 0.0, self.c]), np.array([0.0, 0.0, 1.0]), 0.0

    def gradient(self, x):
        """The outward gradient of the implicit function at x (affine in x: Ellipsoid.gradient)."""
        return np.stack([x[..., 0] / self.a ** 2, x[..., 1] / self.b ** 2, -x[..., 2] / self.c ** 2], axis=-1)

    def normal_at(self, x):
        g = self.gradient(x)
        return g / np.linalg.norm(g, axis=-1, keepdims=True)

    def inside(self, x, tol):
        return ((x[..., 2] / self.c) ** 2 - (x[..., 0] / self.a) ** 2 - (x[..., 1] / self.b) ** 2 >= 1 - tol / self.c) \
            & (x[..., 2] > 0)

    def support_point(self, n):
        """Per unit row n, the point of the surface whose outward normal is n, where n . X
        is largest over the solid: (a^2 n_x, b^2 n_y, -c^2 n_z) / sqrt(c^2 n_z^2 - a^2 n_x^2 -
        b^2 n_y^2), for n_z < 0 inside the asymptotic cone's dual (elsewhere unbounded: nan)."""
        n = np.asarray(n, float)
        disc = (self.c * n[..., 2]) ** 2 - (self.a * n[..., 0]) ** 2 - (self.b * n[..., 1]) ** 2
        root = np.where((n[..., 2] < 0) & (disc > 0), np.sqrt(np.maximum(disc, 0.0)), np.nan)
        return np.stack([self.a ** 2 * n[..., 0], self.b ** 2 * n[..., 1], -self.c ** 2 * n[..., 2]], axis=-1) \
            / root[..., None]

    def sphere_space(self, planes, words):
        return ProjectiveBody(self, planes, words)


class ProjectiveBody(SphereSpaceBody):
    """SphereSpaceBody whose body is the image under a projective map (module docstring)."""

    def __init__(self, quadric, planes_real, words):
        self.L, self.l, self.k, self.k0 = quadric.projective()
        super().__init__(quadric, planes_real, words)
        p = np.asarray(planes_real, float).reshape(-1, 4)[self.real_index]
        self.real_planes = p / np.linalg.norm(p[:, :3], axis=1, keepdims=True)
        # The solid must stay clear of where the map is singular (the paraboloid's pole,
        # the hyperboloid's equator): there the body would be unbounded.
        if self._reaches_infinity():
            raise SceneError(f"body ({words}): is unbounded: add planes (body.planes) that close the "
                             f"{quadric.name}")

    def sphere_planes(self, p):
        n, d = p[:, :3], p[:, 3]
        n2 = n @ self.L + d[:, None] * self.k[None, :]
        d2 = n @ self.l + d * self.k0
        norm = np.linalg.norm(n2, axis=1)
        if np.any(norm == 0):
            raise SceneError("body.planes: a plane that is the map's own plane at infinity cuts nothing")
        return np.concatenate([n2 / norm[:, None], (d2 / norm)[:, None]], axis=1)

    def _reaches_infinity(self) -> bool:
        """Does K' meet the singular plane k . w + k0 = 0 (within the ball)?"""
        kn = np.linalg.norm(self.k)
        n0, d0 = self.k / kn, self.k0 / kn  # singular plane: n0 . w + d0 = 0
        # Sample the disc where that plane meets the ball; a point of K' there means unbounded.
        m = -d0 * n0
        rho = math.sqrt(max(0.0, 1 - d0 * d0))
        e1 = np.cross(n0, [1.0, 0.0, 0.0] if abs(n0[0]) < 0.9 else [0.0, 1.0, 0.0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(n0, e1)
        r, t = np.meshgrid(np.linspace(0, 1, 64), np.linspace(0, 2 * math.pi, 256, endpoint=False))
        pts = m + rho * (r.ravel()[:, None] * (np.cos(t.ravel())[:, None] * e1 + np.sin(t.ravel())[:, None] * e2))
        if len(self.planes) == 0:
            return True
        return bool(np.any(np.all(pts @ self.planes[:, :3].T + self.planes[:, 3] <= 0, axis=1)))

    def to_real(self, w):
        w = np.asarray(w, float)
        return (w @ self.L.T + self.l) / (w @ self.k + self.k0)[..., None]

    def _jacobian(self, w, dw):
        """DP(w) dw."""
        den = (w @ self.k + self.k0)[..., None]
        x = (w @ self.L.T + self.l) / den
        return (dw @ self.L.T - x * (dw @ self.k)[..., None]) / den

    def scale_bound(self) -> float:
        """A rough stretch for the first facet size; the certificate does not rely on it."""
        pts = self.to_real(self.corners) if len(self.corners) else np.zeros((1, 3))
        return max(1.0, float(np.abs(pts).max()))

    def facet_bounds(self, verts, curved) -> np.ndarray:
        """Per curved facet, the terms of the least of the three proven bounds of the module
        docstring (normal-cone, cap, stretch): its maximum bounds the two-sided distance.
        One bound's terms whole, never a facet-by-facet minimum of two (the cap and the
        stretch bound pair a surface point with a facet along different rays)."""
        candidates = [self._cone_bounds(verts, curved), self._cap_bounds(verts, curved),
                      self._stretch_bounds(verts, curved)]
        return min(candidates, key=lambda b: float(np.max(b)) if len(b) else 0.0)

    def _outward_facets(self, verts, curved):
        """The curved facets in the body's space: (corners (T, 3, 3), outward unit normals,
        plane offsets o = n . X, delta_C) with C the mean of the real vertices."""
        real = self.to_real(verts)
        centre = real.mean(axis=0)  # inside the hull of the real vertices
        x = real[curved]
        normal = np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0])
        normal /= np.linalg.norm(normal, axis=1, keepdims=True)
        offset = np.einsum("ij,ij->i", normal, x[:, 0])
        delta_c = offset - normal @ centre
        sign = np.where(delta_c < 0, -1.0, 1.0)  # the outward normal points away from C
        return x, normal * sign[:, None], offset * sign, delta_c * sign, centre

    def _cone_bounds(self, verts, curved) -> np.ndarray:
        """Per curved facet, the largest over its corners v of the normal-cone bound of the
        max of g_v over v's normal cone (module docstring): H_v / gamma_v with H_v the
        largest cap height of v's curved facets; at a vertex on a plane also the cone
        cut into small ones (_rim_vertex_bounds), the smaller of the two."""
        x, normal, offset, delta_c, centre = self._outward_facets(verts, curved)
        height = np.maximum(self._largest(normal) - offset, 0.0)
        if not (np.all(delta_c > 0) and np.all(np.isfinite(height))):
            return np.full(len(curved), np.inf)
        flat_ids = curved.ravel()
        flat_normals = np.repeat(normal, 3, axis=0)
        mean = np.zeros((len(verts), 3))
        np.add.at(mean, flat_ids, flat_normals)
        mean /= np.maximum(np.linalg.norm(mean, axis=1, keepdims=True), 1e-300)
        gamma = np.full(len(verts), np.inf)
        np.minimum.at(gamma, flat_ids, np.einsum("ij,ij->i", flat_normals, mean[flat_ids]))
        top = np.zeros(len(verts))
        np.maximum.at(top, flat_ids, np.repeat(height, 3))
        touched = np.isfinite(gamma)
        on = np.abs(verts @ self.planes[:, :3].T + self.planes[:, 3]) <= 1e-9 if len(self.planes) \
            else np.zeros((len(verts), 0), bool)
        rim = np.nonzero(on.any(axis=1) & touched)[0]
        # At a vertex on planes the mean of the curved normals must also lie in every
        # plane's half-space (m . p_j >= 0): else that simple bound is void there.
        bound = np.where(touched & (gamma > 0), top / np.where(gamma > 0, gamma, 1.0), np.inf)
        if len(rim):
            real = self.to_real(verts)
            simple = np.array([bound[v] if np.all(self.real_planes[on[v], :3] @ mean[v] >= 0) else np.inf
                               for v in rim])
            bound[rim] = np.minimum(simple, self._rim_vertex_bounds(rim, on, real, centre, curved, normal))
        return bound[curved].max(axis=1)

    _CONE_CUTS = 12  # each triangle of a rim vertex's normal cone cut into 12 x 12

    def _rim_vertex_bounds(self, rim, on, real, centre, curved, normal) -> np.ndarray:
        """max over v's normal cone of g_v(u) = h_K(u) - u . v, bounded by cutting the cone
        into small ones: the cone's generators (v's curved facets' normals and its planes'
        normals) projected onto the plane m . x = 1, m from C towards v (m . u > 0 on the
        whole cone: C is inside P), their convex polygon fanned into triangles, each cut
        into _CONE_CUTS^2; per small cone of unit corners w_k, g <= max_k g(w_k) / gamma
        with gamma = min_k w_k . (their normalised mean) (sublinearity, as for the whole
        cone); g(w) by _largest, an upper bound of h_K. inf where the polygon is degenerate."""
        from scipy.spatial import ConvexHull

        bary, small = small_triangles(self._CONE_CUTS)
        order = np.argsort(curved.ravel(), kind="stable")
        ids_sorted = curved.ravel()[order]
        start = np.searchsorted(ids_sorted, rim)
        stop = np.searchsorted(ids_sorted, rim, side="right")
        directions, owners, n_small = [], [], []
        for k, v in enumerate(rim):
            gens = np.concatenate([normal[order[start[k]:stop[k]] // 3], self.real_planes[on[v], :3]])
            m = real[v] - centre
            m /= np.linalg.norm(m)
            slope = gens @ m
            if np.any(slope <= 1e-12):
                directions.append(np.full((0, 3), np.nan)), owners.append(np.full(0, k)), n_small.append(-1)
                continue
            e1 = np.cross(m, [1.0, 0.0, 0.0] if abs(m[0]) < 0.9 else [0.0, 1.0, 0.0])
            e1 /= np.linalg.norm(e1)
            e2 = np.cross(m, e1)
            flat = gens / slope[:, None]
            q = np.stack([flat @ e1, flat @ e2], axis=1)
            try:
                hull = ConvexHull(q).vertices
            except Exception:  # qhull: the generators span no polygon
                directions.append(np.full((0, 3), np.nan)), owners.append(np.full(0, k)), n_small.append(-1)
                continue
            fan = np.stack([np.zeros(len(hull) - 2, np.int64), np.arange(1, len(hull) - 1),
                            np.arange(2, len(hull))], axis=1)
            corners = q[hull][fan]  # (triangles, 3, 2)
            pts2 = np.einsum("pk,tkj->tpj", bary, corners).reshape(-1, 2)
            w = m + pts2[:, :1] * e1 + pts2[:, 1:] * e2
            directions.append(w / np.linalg.norm(w, axis=1, keepdims=True))
            owners.append(np.full(len(w), k))
            n_small.append(len(fan))
        out = np.full(len(rim), np.inf)
        if not any(n > 0 for n in n_small):
            return out
        w = np.concatenate(directions)
        owner = np.concatenate(owners)
        g = np.maximum(self._largest(w) - np.einsum("ij,ij->i", w, real[rim][owner]), 0.0)
        base = 0
        per = len(bary)
        for k, count in enumerate(n_small):
            if count <= 0:
                continue
            wk = w[base:base + count * per].reshape(count, per, 3)
            gk = g[base:base + count * per].reshape(count, per)
            base += count * per
            tri_w = wk[:, small]  # (triangles, small, 3 corners, 3)
            tri_g = gk[:, small].max(axis=-1)
            mid = tri_w.sum(axis=2)
            mid /= np.linalg.norm(mid, axis=-1, keepdims=True)
            gam = np.einsum("tsck,tsk->tsc", tri_w, mid).min(axis=-1)
            out[k] = float(np.max(tri_g / gam)) if np.all(np.isfinite(tri_g)) else np.inf
        return out

    def _cap_bounds(self, verts, curved) -> np.ndarray:
        x, normal, offset, delta_c, centre = self._outward_facets(verts, curved)
        height = self._largest(normal) - offset  # the height of K's cap beyond the facet's plane
        reach = np.linalg.norm(x - centre, axis=-1).max(axis=1)
        out = np.maximum(height, 0.0) * reach / np.maximum(delta_c, 1e-300)
        return np.where((delta_c > 0) & np.isfinite(out), out, np.inf)

    def _largest(self, n) -> np.ndarray:
        """Per unit row n, an upper bound on n . X over K (exact where it is attained on the
        curved surface or a rim): at the quadric's support point where that point is in K;
        elsewhere the maximum lies on a plane face's boundary: the largest over the kept rim
        arcs of the linear-fractional n . P(w), in closed form (rim_maxima), and over the
        corners (a face's straight edges end at arc ends or corners)."""
        point = self.q.support_point(n)
        value = np.einsum("ij,ij->i", n, point)
        inside = np.isfinite(value)
        if len(self.real_planes) and inside.any():
            inside[inside] = np.all(point[inside] @ self.real_planes[:, :3].T + self.real_planes[:, 3]
                                    <= 1e-12 * self.q.size, axis=1)
        if inside.all():
            return value
        rims = self.rim_maxima(n[~inside])
        if len(self.corners):  # a plane face's edges end at rim points or at corners
            rims = np.maximum(rims, (n[~inside] @ self.to_real(self.corners).T).max(axis=1))
        out = value.copy()
        out[~inside] = np.where(rims > -np.inf, rims, np.inf)  # no arc and no corner: no bound
        return out

    def rim_maxima(self, n) -> np.ndarray:
        """max over the kept rim arcs (self.arcs) of every plane, w = m + rho (cos t e1 +
        sin t e2), of n . P(w) = N / D = (A0 + A1 cos t + A2 sin t) / (B0 + B1 cos t + B2 sin t).
        D > 0 on the arcs (they lie in K', clear of the map's singular plane), so the
        maximum is at an arc's end or where (N / D)' = 0, i.e. N' D - N D' =
        (A0 B1 - A1 B0) sin t + (A2 B0 - A0 B2) cos t + (A2 B1 - A1 B2) = 0 (the cos t sin t
        and squared terms cancel): two angles in closed form. Only the arcs: a whole rim
        circle also runs outside K, where it may cross the singular plane."""
        best = np.full(len(n), -np.inf)
        nl = n @ self.L  # n . L w = (n L) . w
        for i, arcs in enumerate(self.arcs):
            if not arcs:
                continue
            m, rho, e1, e2 = self.frame(i)
            a0, a1, a2 = nl @ m + n @ self.l, rho * (nl @ e1), rho * (nl @ e2)
            b0, b1, b2 = self.k @ m + self.k0, rho * (self.k @ e1), rho * (self.k @ e2)

            def value(t):
                return (a0 + a1 * np.cos(t) + a2 * np.sin(t)) / (b0 + b1 * np.cos(t) + b2 * np.sin(t))

            c_sin, c_cos, c0 = a0 * b1 - a1 * b0, a2 * b0 - a0 * b2, a2 * b1 - a1 * b2
            amp = np.hypot(c_sin, c_cos)
            phase = np.arctan2(c_sin, c_cos)  # c_cos cos t + c_sin sin t = amp cos(t - phase)
            # Clipped: where no root exists (or rounding lost a double one) the angles are
            # still points of the circle, so their values never exceed the true maximum.
            half = np.arccos(np.clip(-c0 / np.where(amp > 0, amp, 1.0), -1.0, 1.0))
            roots = [phase + half, phase - half]
            for p0, p1 in arcs:
                best = np.maximum(best, np.maximum(value(np.full(len(n), p0)), value(np.full(len(n), p1))))
                for t in roots:
                    inside = np.mod(t - p0, 2 * math.pi) <= p1 - p0
                    best = np.where(inside, np.maximum(best, value(t)), best)
        return best

    def _stretch_bounds(self, verts, curved) -> np.ndarray:
        x = verts[curved]
        e1, e2 = x[:, 1] - x[:, 0], x[:, 2] - x[:, 0]
        normal = np.cross(e1, e2)
        normal /= np.linalg.norm(normal, axis=1, keepdims=True)
        delta0 = np.einsum("ij,ij->i", normal, x[:, 0])
        s = 1.0 - delta0
        c = verts.mean(axis=0)
        delta_c = np.einsum("ij,ij->i", normal, x[:, 0] - c)
        b_sphere = s * np.linalg.norm(x - c, axis=-1).max(axis=1) / np.maximum(delta_c, 1e-300)
        # Circumcentre q and radius R of each facet (in its plane).
        a2, b2 = np.einsum("ij,ij->i", e1, e1), np.einsum("ij,ij->i", e2, e2)
        cr = np.cross(e1, e2)
        cr2 = np.einsum("ij,ij->i", cr, cr)
        q = x[:, 0] + (np.cross(cr, e1) * b2[:, None] + np.cross(e2, cr) * a2[:, None]) / (2 * cr2[:, None])
        R = np.linalg.norm(q - x[:, 0], axis=1)
        norm_L = np.linalg.norm(self.L, 2)
        kn = np.linalg.norm(self.k)
        d = q @ self.k + self.k0 - kn * R
        top = np.linalg.norm(q @ self.L.T + self.l, axis=1) + norm_L * R
        jac = np.where(d > 0, norm_L / np.maximum(d, 1e-300) + top * kn / np.maximum(d, 1e-300) ** 2, np.inf)
        return b_sphere * jac

    def orientation(self) -> float:
        """+1 where the map keeps orientation, -1 where it turns it (the same everywhere
        its denominator keeps its sign): the sign of det DP at an inner point."""
        c = self.corners.mean(axis=0) if len(self.corners) else np.array([0.0, 0.0, 0.5])
        jac = np.stack([self._jacobian(c, e) for e in np.eye(3)], axis=1)
        return float(np.sign(np.linalg.det(jac)))

    def measures(self, verts, curved, polygons, chords):
        """(volume, area): each plane face exactly (its polygon plus, per rim chord, the
        fan integral of the rim arc by Gauss-Legendre); the curved patch by its curved
        facets cut into small triangles projected onto the sphere from an inner point,
        mapped (module docstring), the small triangles that cross a rim clipped there."""
        self._verts = verts
        real = self.to_real(verts)
        c = verts.mean(axis=0)
        ref = self.to_real(c)
        volume = area = 0.0
        for i, ids in polygons:
            p = real[ids]
            newell = np.cross(p, np.roll(p, -1, axis=0)).sum(axis=0)
            n = newell / np.linalg.norm(newell)
            if n @ (p[0] - ref) < 0:
                n = -n
            face = 0.5 * abs(newell @ n)
            face += sum(self._fan(i, a, b, n) for j, a, b, dphi in chords if j == i)
            area += face
            volume += (n @ (p[0] - ref)) * face / 3.0
        patch_area, patch_flux = patch_measures(self, verts, curved)
        return volume + self.orientation() * patch_flux / 3.0, area + patch_area

    def _fan(self, i, a, b, n):
        m, rho, e1, e2 = self.frame(i)
        va, vb = self._verts[a], self._verts[b]
        pa = math.atan2((va - m) @ e2, (va - m) @ e1)
        pb = math.atan2((vb - m) @ e2, (vb - m) @ e1)
        if pb < pa:
            pb += 2 * math.pi
        if pb - pa > math.pi:  # the chord runs the other way round
            pa, pb = pb, pa + 2 * math.pi
        x0 = self.to_real(va)
        total = 0.0
        panels = 4
        edges = np.linspace(pa, pb, panels + 1)
        for t0, t1 in zip(edges[:-1], edges[1:]):
            t = 0.5 * (t0 + t1) + 0.5 * (t1 - t0) * _GL_X
            w = m + rho * (np.cos(t)[:, None] * e1 + np.sin(t)[:, None] * e2)
            dw = rho * (-np.sin(t)[:, None] * e1 + np.cos(t)[:, None] * e2)
            x = self.to_real(w)
            dx = self._jacobian(w, dw)
            total += 0.5 * (t1 - t0) * float((np.cross(x - x0, dx) @ n) @ _GL_W) * 0.5
        return abs(total)

    def hull(self, eps):
        out = super().hull(eps)
        self._verts = out[0]
        return out


def patch_measures(body, verts, curved, levels=(8, 16)):
    """Area and flux (about the image of the hull's centroid c) of the true curved patch:
    the curved facets cut into k x k small triangles projected onto the unit sphere from c
    and mapped by body.to_real; Richardson over two levels. Small triangles that reach past
    a plane (near a rim the projection overshoots it) are clipped by the planes in sphere
    space (a projective map keeps planes and flat triangles flat)."""
    c = verts.mean(axis=0)
    ref = body.to_real(c)
    n, d = body.planes[:, :3], body.planes[:, 3]
    results = []
    for k in levels:
        bary, small = small_triangles(k)
        area = flux = 0.0
        for chunk in np.array_split(np.arange(len(curved)), max(1, len(curved) // 800)):
            x = np.einsum("pk,tkj->tpj", bary, verts[curved[chunk]])
            dx = x - c
            bq = np.einsum("tpj,j->tp", dx, c)
            aq = np.einsum("tpj,tpj->tp", dx, dx)
            t = (-bq + np.sqrt(np.maximum(bq * bq - aq * (c @ c - 1.0), 0.0))) / aq
            w = c + t[..., None] * dx
            tri_w = w[:, small].reshape(-1, 3, 3)  # (small triangles, corners, xyz) in sphere space
            if len(n):
                g = tri_w @ n.T + d  # (S, 3, planes)
                over = (g > 0).any(axis=1).any(axis=1)
            else:
                over = np.zeros(len(tri_w), bool)
            inside = tri_w[~over]
            y = body.to_real(inside)
            cr = np.cross(y[:, 1] - y[:, 0], y[:, 2] - y[:, 0])
            area += 0.5 * np.linalg.norm(cr, axis=-1).sum()
            flux += 0.5 * np.einsum("sj,sj->", cr, y.mean(axis=1) - ref)
            if over.any():
                g_over = g[over]
                single = (g_over > 0).any(axis=1).sum(axis=1) == 1
                a1, f1 = _clip_single(body, tri_w[over][single], g_over[single], ref)
                area += a1
                flux += f1
                rest = tri_w[over][~single]
            else:
                rest = tri_w[:0]
            for tri in rest:
                poly = list(tri)
                for nn, dd in zip(n, d):
                    poly = _clip(poly, nn, dd)
                    if len(poly) < 3:
                        break
                if len(poly) < 3:
                    continue
                yp = body.to_real(np.array(poly))
                for q1, q2 in zip(yp[1:-1], yp[2:]):
                    cr1 = np.cross(q1 - yp[0], q2 - yp[0])
                    area += 0.5 * np.linalg.norm(cr1)
                    flux += 0.5 * cr1 @ ((yp[0] + q1 + q2) / 3 - ref)
        results.append((area, flux))
    (a1, f1), (a2, f2) = results
    return (4 * a2 - a1) / 3, (4 * f2 - f1) / 3


def _clip_single(body, tri, g, ref):
    """Area and flux of the parts of sphere-space triangles (S, 3, 3) on the kept side of
    the one plane each crosses (g: (S, 3, planes) plane values at the corners)."""
    if len(tri) == 0:
        return 0.0, 0.0
    plane = np.argmax((g > 0).any(axis=1), axis=1)
    gv = g[np.arange(len(tri)), :, plane]  # (S, 3)
    out = gv > 0
    count = out.sum(axis=1)
    pieces = []
    for want, odd_is_out in ((1, True), (2, False)):
        sel = count == want
        if not sel.any():
            continue
        t, gg, oo = tri[sel], gv[sel], out[sel]
        odd = np.argmax(oo if odd_is_out else ~oo, axis=1)
        order = (odd[:, None] + np.arange(3)[None, :]) % 3
        t = np.take_along_axis(t, order[..., None], axis=1)
        gg = np.take_along_axis(gg, order, axis=1)
        a, b, c = t[:, 0], t[:, 1], t[:, 2]
        ga, gb, gc = gg[:, 0:1], gg[:, 1:2], gg[:, 2:3]
        ab = a + (b - a) * (ga / (ga - gb))
        ac = a + (c - a) * (ga / (ga - gc))
        if odd_is_out:  # a is out: the quad b, c, ac, ab
            pieces += [np.stack([b, c, ac], axis=1), np.stack([b, ac, ab], axis=1)]
        else:  # a alone is in: the triangle a, ab, ac
            pieces.append(np.stack([a, ab, ac], axis=1))
    if not pieces:
        return 0.0, 0.0
    y = body.to_real(np.concatenate(pieces))
    cr = np.cross(y[:, 1] - y[:, 0], y[:, 2] - y[:, 0])
    return 0.5 * float(np.linalg.norm(cr, axis=1).sum()), 0.5 * float(np.einsum("sj,sj->", cr, y.mean(axis=1) - ref))


def _clip(poly, n, d):
    """Sutherland-Hodgman: the part of a convex polygon with n . x + d <= 0."""
    out = []
    for i in range(len(poly)):
        p, q = poly[i], poly[(i + 1) % len(poly)]
        gp, gq = n @ p + d, n @ q + d
        if gp <= 0:
            out.append(p)
        if (gp <= 0) != (gq <= 0):
            out.append(p + (q - p) * (gp / (gp - gq)))
    return out
