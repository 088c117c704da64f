"""Volume and area of the torus hull cut by planes, by its horizontal sections.

At height z = r sin(phi), phi in [-pi/2, pi/2], the torus hull's section is the disc of
radius rho = R + r cos(phi) about the axis, and each plane A x + B y + C z + D <= 0 keeps
the half-plane A x + B y + (C z + D) <= 0 of it. So, with closed forms per section:

* A(phi): the area of the disc cut by the half-planes (a convex polygon clipped from a
  square; its intersection with the disc summed edge by edge: triangle or sector),
* Theta(phi): the angle of the section circle the half-planes keep (its crossings with the
  polygon's edges, each arc's midpoint tested),
* l_i(phi): the length of plane i's line in the cut disc (the line's chord of the circle,
  clipped by the other half-planes; integrated only over the heights the plane reaches
  within radius R + r, a thin band for a nearly horizontal plane),

the measures are one-dimensional integrals over phi (dz = r cos(phi) dphi):

    volume            = int A(phi) r cos(phi) dphi
    area of the tube  = int Theta(phi) rho(phi) r dphi        (dA = rho dtheta r dphi)
    area of face i    = int l_i(phi) r cos(phi) dphi / sqrt(A_i^2 + B_i^2)
                        (a horizontal plane, and the discs z = +-r: A at its height)

The integrals are QUADPACK's adaptive Gauss-Kronrod (scipy.integrate.quad) with break
points at the heights where the faces begin and end (from a reference polyhedron),
asked for 1e-10 relative; the integrands are continuous and piecewise smooth (kinks where a
polygon corner crosses the circle), and the error quad reports is returned with them (an
estimate, not a proof).
"""
from __future__ import annotations

import math
import warnings

import numpy as np
from scipy import integrate

__all__ = ["SectionMeasures"]

_FLAT = 1e-12  # a plane whose horizontal part is under this is horizontal


def _clip_polygon(poly, a, b, e):
    """Sutherland-Hodgman: the convex polygon ``poly`` (k, 2) kept by a x + b y + e <= 0."""
    if len(poly) == 0:
        return poly
    f = poly @ np.array([a, b]) + e
    out = []
    k = len(poly)
    for i in range(k):
        p, q, fp, fq = poly[i], poly[(i + 1) % k], f[i], f[(i + 1) % k]
        if fp <= 0:
            out.append(p)
        if (fp < 0 < fq) or (fq < 0 < fp):
            out.append(p + (fp / (fp - fq)) * (q - p))
    return np.array(out).reshape(-1, 2)


def _circle_crossings(p, q, rho):
    """Parameters t in (0, 1) where the segment p + t (q - p) crosses the circle |x| = rho."""
    d = q - p
    A, B, C = d @ d, 2 * p @ d, p @ p - rho * rho
    disc = B * B - 4 * A * C
    if A <= 0 or disc <= 0:
        return []
    s = math.sqrt(disc)
    return sorted(t for t in ((-B - s) / (2 * A), (-B + s) / (2 * A)) if 0 < t < 1)


def _misses_disc(poly, rho) -> bool:
    """Whether the convex polygon (counter-clockwise) lies wholly outside the open disc
    |x| < rho: the origin outside it and no edge nearer than rho. (The edge-by-edge sum
    below would give float64's rounding, about 1e-17, for such a polygon, not 0: a volume
    of rounding that a thickness 2V/A of rounding over rounding then took for a body.)"""
    k = len(poly)
    inside = True
    for i in range(k):
        p, q = poly[i], poly[(i + 1) % k]
        d = q - p
        if d[0] * (-p[1]) - d[1] * (-p[0]) < 0:
            inside = False
        t = min(1.0, max(0.0, float(-p @ d) / max(float(d @ d), 1e-300)))
        if math.hypot(*(p + t * d)) < rho:
            return False
    return not inside


def _disc_polygon_area(poly, rho):
    """Area of the disc |x| <= rho within the convex polygon (counter-clockwise); exactly 0
    where they do not meet."""
    if _misses_disc(poly, rho):
        return 0.0
    total = 0.0
    k = len(poly)
    for i in range(k):
        p, q = poly[i], poly[(i + 1) % k]
        ts = [0.0] + _circle_crossings(p, q, rho) + [1.0]
        for t0, t1 in zip(ts[:-1], ts[1:]):
            u, v = p + t0 * (q - p), p + t1 * (q - p)
            m = 0.5 * (u + v)
            cross = u[0] * v[1] - u[1] * v[0]
            if m @ m <= rho * rho:
                total += 0.5 * cross
            else:
                total += 0.5 * rho * rho * math.atan2(cross, u @ v)
    return total


class SectionMeasures:
    """The horizontal sections of the torus hull (R, r) cut by ``planes`` (m, 4), unit
    normals, each keeping A x + B y + C z + D <= 0."""

    def __init__(self, R, r, planes):
        self.R, self.r = float(R), float(r)
        self.planes = np.asarray(planes, float).reshape(-1, 4)

    def _section(self, phi):
        """(polygon of the half-planes at this height or None when a horizontal plane
        removes it, its half-plane rows (a, b, e), rho)."""
        z = self.r * math.sin(phi)
        rho = self.R + self.r * math.cos(phi)
        big = 2.0 * rho + 1.0
        poly = np.array([[-big, -big], [big, -big], [big, big], [-big, big]])
        rows = []
        for A, B, C, D in self.planes:
            e = C * z + D
            if math.hypot(A, B) <= _FLAT:
                if e > 0:
                    return None, rows, rho
                rows.append(None)
                continue
            rows.append((A, B, e))
            poly = _clip_polygon(poly, A, B, e)
            if len(poly) < 3:
                return None, rows, rho
        return poly, rows, rho

    def area_at(self, phi) -> float:
        poly, _, rho = self._section(phi)
        return 0.0 if poly is None else _disc_polygon_area(poly, rho)

    def angle_at(self, phi) -> float:
        poly, _, rho = self._section(phi)
        if poly is None:
            return 0.0
        angles = []
        k = len(poly)
        for i in range(k):
            p, q = poly[i], poly[(i + 1) % k]
            for t in _circle_crossings(p, q, rho):
                x = p + t * (q - p)
                angles.append(math.atan2(x[1], x[0]) % (2 * math.pi))
        if not angles:
            return 2 * math.pi if self._inside(poly, np.array([rho, 0.0])) else 0.0
        angles.sort()
        total = 0.0
        for i, a in enumerate(angles):
            b = angles[(i + 1) % len(angles)] + (2 * math.pi if i == len(angles) - 1 else 0.0)
            mid = 0.5 * (a + b)
            if self._inside(poly, rho * np.array([math.cos(mid), math.sin(mid)])):
                total += b - a
        return total

    @staticmethod
    def _inside(poly, x):
        k = len(poly)
        for i in range(k):
            p, q = poly[i], poly[(i + 1) % k]
            if (q[0] - p[0]) * (x[1] - p[1]) - (q[1] - p[1]) * (x[0] - p[0]) < 0:
                return False
        return True

    def chord_at(self, i, phi) -> float:
        """Length of plane i's line in the cut section (plane i not horizontal)."""
        poly, rows, rho = self._section(phi)
        if poly is None:
            return 0.0
        a, b, e = rows[i]
        h2 = a * a + b * b
        p0 = -e * np.array([a, b]) / h2
        u = np.array([-b, a]) / math.sqrt(h2)
        half2 = rho * rho - p0 @ p0
        if half2 <= 0:
            return 0.0
        lo, hi = -math.sqrt(half2), math.sqrt(half2)
        for j, row in enumerate(rows):
            if j == i or row is None:
                continue
            aj, bj, ej = row
            k = aj * u[0] + bj * u[1]
            c = aj * p0[0] + bj * p0[1] + ej
            if abs(k) <= 1e-15:
                if c > 0:
                    return 0.0
                continue
            s = -c / k
            if k > 0:
                hi = min(hi, s)
            else:
                lo = max(lo, s)
        return max(0.0, hi - lo)

    def measures(self, breaks=()):
        """(volume, area, face areas (m,), tube area, disc areas (2,), error estimate of
        the volume, of the area); ``breaks`` heights z where something starts or ends."""
        r = self.r
        pts = sorted({max(-1.0, min(1.0, z / r)) for z in breaks})
        pts = [math.asin(s) for s in pts if -1 < s < 1]

        scale = self.R + r

        def quad(f, power=2, lo=-math.pi / 2, hi=math.pi / 2):
            # Asked for 1e-10 relative; where float64 cannot give that (quad warns of
            # roundoff) the estimate it returns says what it reached: never a warning line.
            inner = [p for p in pts if lo < p < hi]
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", integrate.IntegrationWarning)
                return integrate.quad(f, lo, hi, points=inner or None, limit=400,
                                      epsabs=1e-14 * scale ** power, epsrel=1e-10)

        volume, v_err = quad(lambda p: self.area_at(p) * r * math.cos(p), 3)
        tube, a_err = quad(lambda p: self.angle_at(p) * (self.R + r * math.cos(p)) * r)
        discs = np.array([self.area_at(-math.pi / 2), self.area_at(math.pi / 2)])
        faces = np.zeros(len(self.planes))
        for i, (A, B, C, D) in enumerate(self.planes):
            h = math.hypot(A, B)
            if h <= _FLAT:
                z0 = -D / C
                if -r < z0 < r:
                    faces[i] = self.area_at(math.asin(z0 / r))
                continue
            # Only the heights the plane reaches within the hull's radius R + r: a nearly
            # horizontal plane's face lies in a thin band of heights, which an integral over
            # all of [-r, r] could step over.
            lo, hi = -r, r
            if abs(C) * 2 * r > h * scale:  # (else the band is wider than the hull: all heights)
                z0, dz = -D / C, h * scale / abs(C)
                lo, hi = max(-r, z0 - dz), min(r, z0 + dz)
            if not lo < hi:
                continue
            value, err = quad(lambda p, i=i: self.chord_at(i, p) * r * math.cos(p), 2,
                              math.asin(max(-1.0, lo / r)), math.asin(min(1.0, hi / r)))
            faces[i] = value / h
            a_err += err / h
        area = tube + discs.sum() + faces.sum()
        return volume, area, faces, tube, discs, v_err, a_err
