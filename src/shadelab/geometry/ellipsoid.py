"""The ellipsoid (sphere included) cut by planes: the doubly curved case of the general body.

Sphere space: X = A u with A = diag(a, b, c) maps the unit sphere onto the ellipsoid and
every plane onto a plane, so the body is the image of K' = unit ball ∩ half-spaces.

The polyhedron: points of the unit sphere (a Fibonacci lattice strictly inside every kept
half-space, each plane's rim circle sampled along its arcs, and the corners where three
planes meet inside the ball), their convex hull (qhull), mapped by A. Hull triangles
whose corners all lie on one plane make that plane's polygon; the others are curved facets.

The certificate: let c' be a point inside the hull. A point y of the true surface lies
on the ray from c' through a point x of a curved facet tau (every ray from c' leaves the
hull through one, and a ray through a plane polygon leaves the ball on the cut-away side
of that plane). y lies in the cap the facet's plane cuts off the ball, whose height over
the plane is s = 1 - delta0 (delta0 the plane's distance from the sphere's centre; the
closed form r - sqrt(r^2 - R^2) for R the facet's circumradius). Along the ray,
|y - x| <= s |x - c'| / delta_c (delta_c the distance of c' from the facet's plane), and
in the body's own space |A (y - x)| <= s |A (x - c')| / delta_c <= s max_k |A (v_k - c')| /
delta_c over the facet's corners v_k (a norm is convex). When c' is the sphere's centre
the ray is a radius: |A (y - x)| = (1 - |x|) |A y| <= s r for a sphere of radius r, and
s max_k |A v_k| / delta0 for an ellipsoid. The largest over the curved facets bounds the
distance of every point of the true surface (extreme points included) from the polyhedron,
hence the two-sided distance (deviation.py's argument).

Exact measures (sphere space, then mapped): the patch of the sphere kept has area
2 pi chi - sum D_i dphi_i - sum eps_j (Gauss-Bonnet: the rim circle of plane i, at signed
offset D_i, has geodesic curvature D_i / rho_i; eps_j the turning angles at the corners;
chi the patch's Euler characteristic, counted on the polyhedron's curved facets). Each
plane face: its polygon plus, per rim chord, the circular segment rho^2 (dphi - sin dphi) / 2.
Volume = abc (sum over faces of offset x area + patch area) / 3. Area: a sphere's patch
scales by r^2; an ellipsoid's patch area has no closed form: its curved facets, each cut
into 8 x 8 and 16 x 16 triangles projected onto the surface from c', Richardson-extrapolated.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import SceneError
from .corners import plane_corners

__all__ = ["Ellipsoid", "SphereSpaceBody"]

_GOLDEN = math.pi * (3.0 - math.sqrt(5.0))


@dataclass(frozen=True)
class Ellipsoid:
    a: float
    b: float
    c: float

    name = "ellipsoid"
    doubly_curved = True

    @property
    def size(self) -> float:
        return 2.0 * max(self.a, self.b, self.c)

    @property
    def axes(self) -> np.ndarray:
        return np.array([self.a, self.b, self.c])

    @property
    def is_sphere(self) -> bool:
        return self.a == self.b == self.c

    def gradient(self, x):
        """The outward gradient of the implicit function at x, up to a constant factor:
        affine in x, so its linear interpolation over a triangle is its value at the
        interpolated point (what per-pixel shading interpolates: convex_body.py)."""
        return x / self.axes ** 2 * min(self.a, self.b, self.c) ** 2

    def normal_at(self, x):
        g = self.gradient(x)
        return g / np.linalg.norm(g, axis=-1, keepdims=True)

    def inside(self, x, tol):
        r = np.linalg.norm(x / self.axes, axis=-1)
        return r <= 1.0 + tol / min(self.a, self.b, self.c)

    def sphere_space(self, planes, words):
        return SphereSpaceBody(self, planes, words)


def _fibonacci(n: int) -> np.ndarray:
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    r = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    phi = k * _GOLDEN
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def _sin_roots(c1, c2, c0):
    r = math.hypot(c1, c2)
    if r <= 1e-14 or abs(c0) > r:
        return []
    phi = math.atan2(c2, c1)
    half = math.acos(max(-1.0, min(1.0, -c0 / r)))
    return [(phi + half) % (2 * math.pi), (phi - half) % (2 * math.pi)]


class SphereSpaceBody:
    """K' = unit ball ∩ {n_i . u + D_i <= 0}: rims, corners, hull, certificate, measures."""

    def __init__(self, quadric: Ellipsoid, planes_real: np.ndarray, words: str):
        self.q = quadric
        planes = self.sphere_planes(np.asarray(planes_real, float).reshape(-1, 4))
        if np.any(planes[:, 3] >= 1.0 - 1e-12):
            raise SceneError(f"body ({words}): nothing is left: a plane keeps a side the {quadric.name} "
                             "does not reach")
        keep = planes[:, 3] > -1.0 + 1e-12  # planes that miss the ball cut nothing
        self.planes = planes[keep]
        self.real_index = np.nonzero(keep)[0]
        self.words = words
        self.arcs = self._arcs()  # per plane: list of (phi0, phi1)
        self.corners = self._corners()

    def sphere_planes(self, p):
        """The planes in sphere space (unit normals), row for row."""
        n = p[:, :3] * self.q.axes
        norm = np.linalg.norm(n, axis=1)
        return np.concatenate([n / norm[:, None], (p[:, 3] / norm)[:, None]], axis=1)

    def to_real(self, w):
        return w * self.q.axes

    def scale_bound(self) -> float:
        """How much the map to the body's space stretches a length, at most."""
        return float(self.q.axes.max())

    # ---- rims ----------------------------------------------------------------------------
    def frame(self, i):
        n, d = self.planes[i, :3], self.planes[i, 3]
        e1 = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(n, e1)
        return -d * n, math.sqrt(max(0.0, 1.0 - d * d)), e1, e2

    def circle(self, i, phi):
        m, rho, e1, e2 = self.frame(i)
        phi = np.asarray(phi, float)[..., None]
        return m + rho * (np.cos(phi) * e1 + np.sin(phi) * e2)

    def _arcs(self):
        out = []
        for i in range(len(self.planes)):
            m, rho, e1, e2 = self.frame(i)
            cons = []
            for j in range(len(self.planes)):
                if j == i:
                    continue
                nj, dj = self.planes[j, :3], self.planes[j, 3]
                cons.append((rho * nj @ e1, rho * nj @ e2, nj @ m + dj))
            roots = sorted({r for c in cons for r in _sin_roots(*c)})
            bounds = roots + [roots[0] + 2 * math.pi] if roots else [0.0, 2 * math.pi]
            arcs = []
            for p0, p1 in zip(bounds[:-1], bounds[1:]):
                mid = 0.5 * (p0 + p1)
                if all(c[0] * math.cos(mid) + c[1] * math.sin(mid) + c[2] <= 0 for c in cons) and p1 - p0 > 1e-12:
                    if arcs and abs(arcs[-1][1] - p0) < 1e-15:
                        arcs[-1] = (arcs[-1][0], p1)
                    else:
                        arcs.append((p0, p1))
            if len(arcs) > 1 and abs(arcs[-1][1] - (arcs[0][0] + 2 * math.pi)) < 1e-12:
                last = arcs.pop()
                arcs[0] = (last[0] - 2 * math.pi, arcs[0][1])
            out.append(arcs)
        return out

    def _corners(self):
        return plane_corners(self.planes, 1e-12, lambda x: x @ x <= 1.0 + 1e-12)

    # ---- points and hull -------------------------------------------------------------------
    def points(self, eps: float):
        """Sphere-space points for a facet size of about sqrt(2 eps): (points, labels, rim
        chords as (plane, index0, index1, dphi))."""
        radius = math.sqrt(2.0 * eps)
        n_lattice = max(12, math.ceil(4 * math.pi / (1.299 * radius * radius) * 1.15))
        lattice = _fibonacci(n_lattice)
        spacing = math.sqrt(4 * math.pi / n_lattice) * 1.1
        if len(self.planes):
            margin = lattice @ self.planes[:, :3].T + self.planes[:, 3]
            lattice = lattice[np.all(margin <= -0.45 * spacing, axis=1)]
        pts = [lattice]
        labels = [set() for _ in range(len(lattice))]
        chords = []
        count = len(lattice)
        for i, arcs in enumerate(self.arcs):
            _, rho, _, _ = self.frame(i)
            for p0, p1 in arcs:
                k = max(1, math.ceil(rho * (p1 - p0) / spacing))
                closed = abs((p1 - p0) - 2 * math.pi) < 1e-12
                phis = np.linspace(p0, p1, k + 1)[:-1] if closed else np.linspace(p0, p1, k + 1)
                pts.append(self.circle(i, phis))
                for j in range(len(phis)):
                    lab = {i}
                    if not closed and j in (0, len(phis) - 1):
                        x = self.circle(i, phis[j])
                        lab = set(np.nonzero(np.abs(self.planes[:, :3] @ x + self.planes[:, 3]) <= 1e-9)[0].tolist())
                    labels.append(lab)
                ids = count + np.arange(len(phis))
                nxt = np.roll(ids, -1) if closed else ids[1:]
                for a, b in zip(ids if closed else ids[:-1], nxt):
                    chords.append((i, a, b, (p1 - p0) / k))
                count += len(phis)
        for x in self.corners:
            pts.append(x[None])
            labels.append(set(np.nonzero(np.abs(self.planes[:, :3] @ x + self.planes[:, 3]) <= 1e-9)[0].tolist()))
            count += 1
        return np.concatenate(pts), labels, chords

    def hull(self, eps: float):
        """(vertices (V, 3) sphere space, labels, curved triangles (T, 3), plane polygons
        [(plane, ids)], rim chords) of the polyhedron for facet tolerance eps."""
        from scipy.spatial import ConvexHull

        pts, labels, chords = self.points(eps)
        # Exact duplicates (a corner that is also an arc's end) are merged first.
        rounded = np.round(pts, 12)
        _, first, inverse = np.unique(rounded, axis=0, return_index=True, return_inverse=True)
        inverse = inverse.ravel()
        keep_pts = pts[first]
        keep_labels = [set() for _ in first]
        for k, lab in enumerate(labels):
            keep_labels[inverse[k]] |= lab
        chords = [(i, inverse[a], inverse[b], d) for i, a, b, d in chords if inverse[a] != inverse[b]]
        if len(keep_pts) < 4:
            raise SceneError(f"body ({self.words}): nothing is left: the planes cut away all of the "
                             f"{self.q.name}")
        try:
            h = ConvexHull(keep_pts)
        except Exception:  # qhull: the points span no volume
            raise SceneError(f"body ({self.words}): what is left is a sliver, too thin to have a volume") from None
        used = np.unique(h.simplices)
        remap = -np.ones(len(keep_pts), np.int64)
        remap[used] = np.arange(len(used))
        verts = keep_pts[used]
        labs = [keep_labels[u] for u in used]
        tris = remap[h.simplices]
        # Outward winding: the facet's plane normal from qhull.
        x = verts[tris]
        normal = np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0])
        flip = np.einsum("ij,ij->i", normal, h.equations[:, :3]) < 0
        tris[flip] = tris[flip][:, [0, 2, 1]]
        chords = [(i, remap[a], remap[b], d) for i, a, b, d in chords if remap[a] >= 0 and remap[b] >= 0]
        on_plane = -np.ones(len(tris), np.int64)
        for t, tri in enumerate(tris):
            common = labs[tri[0]] & labs[tri[1]] & labs[tri[2]]
            if common:
                on_plane[t] = min(common)
        polygons = []
        for i in range(len(self.planes)):
            mine = tris[on_plane == i]
            if len(mine) == 0:
                continue
            ids = np.unique(mine)
            n = self.planes[i, :3]
            e1 = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
            e1 /= np.linalg.norm(e1)
            e2 = np.cross(n, e1)
            c = verts[ids].mean(axis=0)
            ang = np.arctan2((verts[ids] - c) @ e2, (verts[ids] - c) @ e1)
            polygons.append((i, ids[np.argsort(ang)]))
        return verts, labs, tris[on_plane < 0], polygons, chords

    # ---- certificate ------------------------------------------------------------------------
    def facet_bounds(self, verts, curved) -> np.ndarray:
        """Per curved facet, the bound of the module docstring, in the body's own units."""
        A = self.q.axes
        x = verts[curved]
        normal = np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0])
        normal /= np.linalg.norm(normal, axis=1, keepdims=True)
        delta0 = np.einsum("ij,ij->i", normal, x[:, 0])  # distance of the centre from the facet's plane
        s = 1.0 - delta0
        centre_inside = len(self.planes) == 0 or bool(np.all(self.planes[:, 3] < 0))
        if centre_inside and np.all(delta0 > 0):
            if self.q.is_sphere:
                return s * self.q.a
            return s * np.linalg.norm(x * A, axis=-1).max(axis=1) / delta0
        c = verts.mean(axis=0)
        delta_c = np.einsum("ij,ij->i", normal, x[:, 0] - c)
        return s * np.linalg.norm((x - c) * A, axis=-1).max(axis=1) / np.maximum(delta_c, 1e-300)

    # ---- exact measures --------------------------------------------------------------------
    def measures(self, verts, curved, polygons, chords):
        """(volume, area) of the true body (see the module docstring)."""
        A = self.q.axes
        det = float(np.prod(A))
        face = np.zeros(len(self.planes))
        for i, ids in polygons:
            p = verts[ids]
            face[i] += 0.5 * np.cross(p, np.roll(p, -1, axis=0)).sum(axis=0) @ self.planes[i, :3]
        for i, a, b, dphi in chords:
            _, rho, _, _ = self.frame(i)
            face[i] += 0.5 * rho * rho * (dphi - math.sin(dphi))
        # Euler characteristic of the kept patch, on the curved facets.
        edges = np.sort(np.concatenate([curved[:, [0, 1]], curved[:, [1, 2]], curved[:, [2, 0]]]), axis=1)
        n_edges = len(np.unique(edges, axis=0))
        chi = len(np.unique(curved)) - n_edges + len(curved) if len(curved) else 0
        turning = 0.0
        for i, arcs in enumerate(self.arcs):
            for p0, p1 in arcs:
                turning += self.planes[i, 3] * (p1 - p0)
                if abs((p1 - p0) - 2 * math.pi) < 1e-12:
                    continue
                # The corner at the arc's end: the angle between the two planes' normals
                # projected on the sphere's tangent plane there.
                x = self.circle(i, p1)
                j = self._other_plane_at(x, i)
                g1 = self.planes[i, :3] - (self.planes[i, :3] @ x) * x
                g2 = self.planes[j, :3] - (self.planes[j, :3] @ x) * x
                cosang = g1 @ g2 / (np.linalg.norm(g1) * np.linalg.norm(g2))
                turning += math.acos(max(-1.0, min(1.0, cosang)))
        patch = 2 * math.pi * chi - turning if len(curved) else 0.0
        volume_sphere = (float(-self.planes[:, 3] @ face) + patch) / 3.0
        volume = det * volume_sphere
        # Face areas in the body's space: the plane's area scale under X = A u.
        scale = det * np.linalg.norm(self.planes[:, :3] / A, axis=1)
        area = float(scale @ face)
        if self.q.is_sphere:
            area += self.q.a ** 2 * patch
        else:
            area += self._curved_area(verts, curved)
        return volume, area

    def _other_plane_at(self, x, i):
        d = np.abs(self.planes[:, :3] @ x + self.planes[:, 3])
        d[i] = np.inf
        return int(np.argmin(d))

    def _curved_area(self, verts, curved):
        """Richardson-extrapolated area of the curved facets projected onto the ellipsoid."""
        A = self.q.axes
        c = verts.mean(axis=0)

        def projected(k):
            bary, small = small_triangles(k)
            total = 0.0
            for chunk in np.array_split(np.arange(len(curved)), max(1, len(curved) // 2000)):
                x = np.einsum("pk,tkj->tpj", bary, verts[curved[chunk]])  # (T, P, 3)
                d = x - c
                # the sphere point on the ray from c through x: |c + t d| = 1, t > 0
                bq = np.einsum("tpj,j->tp", d, c)
                aq = np.einsum("tpj,tpj->tp", d, d)
                t = (-bq + np.sqrt(bq * bq - aq * (c @ c - 1.0))) / aq
                y = (c + t[..., None] * d) * A
                p = y[:, small]  # (T, S, 3, 3)
                total += 0.5 * np.linalg.norm(np.cross(p[..., 1, :] - p[..., 0, :], p[..., 2, :] - p[..., 0, :]),
                                              axis=-1).sum()
            return total

        s8, s16 = projected(8), projected(16)
        return (4.0 * s16 - s8) / 3.0


def small_triangles(k: int) -> tuple[np.ndarray, np.ndarray]:
    """A triangle cut into k x k small ones: the barycentric weights of the (k+1)(k+2)/2
    points, and the small triangles as triples of point indices (the quadratures' grid)."""
    i, j = np.meshgrid(np.arange(k + 1), np.arange(k + 1), indexing="ij")
    keep = i + j <= k
    bary = np.stack([k - i[keep] - j[keep], i[keep], j[keep]], axis=1) / k
    index = -np.ones((k + 1, k + 1), np.int64)
    index[i[keep], j[keep]] = np.arange(keep.sum())
    small = []
    for a in range(k):
        for b in range(k - a):
            small.append((index[a, b], index[a + 1, b], index[a, b + 1]))
            if a + b < k - 1:
                small.append((index[a + 1, b], index[a + 1, b + 1], index[a, b + 1]))
    return bary, np.array(small)
