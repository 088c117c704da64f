"""The ruled convex quadrics a general body may be cut from: their generatrices, normals
and the terms a cutting plane takes along them.

Model space for both: the unit curve is the ellipse U(t) = (a cos t, b sin t, 0) in the
base plane z = 0, t the parametric angle. A generatrix is the line

    cone      X(t, s) = P + s (U(t) - P),   P = (0, 0, h) the apex, s >= 0 (one nappe)
    cylinder  X(t, s) = U(t) + s e_z,        s = z, any real

so s is the generatrix's own coordinate (s = 1 on the base plane for the cone). A plane
with outward normal n and offset D keeps n . X + D <= 0; along generatrix t it reads

    k(t) s <= e(t),   k, e sinusoids c1 cos t + c2 sin t + c0,

with one of them constant (the cone's e, the cylinder's k): this is what makes every
breakpoint of the body (where the plane bounding a generatrix changes) the root of one
sinusoid, in closed form (convex_body.py).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..linalg.vectors import normalized

__all__ = ["EllipticCone", "EllipticCylinder"]


def _unit(a, b, t):
    # Filled in place rather than np.stack'ed: a body's construction calls these some
    # hundred times on short arrays, where stack's bookkeeping cost more than the trig.
    t = np.asarray(t, dtype=float)
    out = np.empty(t.shape + (3,))
    np.multiply(a, np.cos(t), out=out[..., 0])
    np.multiply(b, np.sin(t), out=out[..., 1])
    out[..., 2] = 0.0
    return out


def _unit_d1(a, b, t):
    t = np.asarray(t, dtype=float)
    out = np.empty(t.shape + (3,))
    np.multiply(-a, np.sin(t), out=out[..., 0])
    np.multiply(b, np.cos(t), out=out[..., 1])
    out[..., 2] = 0.0
    return out


@dataclass(frozen=True)
class EllipticCone:
    """(x/a)^2 + (y/b)^2 <= (1 - z/h)^2, z <= h: the solid nappe below the apex."""

    a: float
    b: float
    h: float

    s_min = 0.0
    s_max = math.inf
    name = "elliptic cone"

    @property
    def apex(self) -> np.ndarray:
        return np.array([0.0, 0.0, self.h])

    @property
    def size(self) -> float:
        return max(self.a, self.b, self.h)

    def unit(self, t):
        return _unit(self.a, self.b, t)

    def points(self, t, s):
        """(..., 3) X(t, s)."""
        s = np.asarray(s, dtype=float)[..., None]
        return self.apex + s * (self.unit(t) - self.apex)

    def tangent(self, t, s, ds):
        """dX/dt along a curve s(t) on the surface, given s and ds/dt."""
        ds = np.asarray(ds, dtype=float)[..., None]
        s = np.asarray(s, dtype=float)[..., None]
        return ds * (self.unit(t) - self.apex) + s * _unit_d1(self.a, self.b, t)

    def curve(self, cos_t, sin_t, s, ds):
        """X(t, s(t)) and dX/dt along a curve s(t) on the surface, (..., 3) each, from
        cos t and sin t (computed once by the caller for s, ds and both of these)."""
        a, b, h = self.a, self.b, self.h
        x = np.empty(np.shape(s) + (3,))
        x[..., 0] = s * (a * cos_t)
        x[..., 1] = s * (b * sin_t)
        x[..., 2] = h - s * h
        d = np.empty_like(x)
        d[..., 0] = ds * (a * cos_t) - s * (a * sin_t)
        d[..., 1] = ds * (b * sin_t) + s * (b * cos_t)
        d[..., 2] = -ds * h
        return x, d

    def constraint(self, n, d):
        """(k, e) sinusoid coefficients (c1, c2, c0) of plane n . X + d <= 0 along generatrices."""
        k = (n[0] * self.a, n[1] * self.b, -n[2] * self.h)
        e = (0.0, 0.0, -(n[2] * self.h + d))
        return k, e

    def normal(self, t):
        """(..., 3) unit outward normals along generatrix t: grad of the implicit form is
        proportional to (cos t / a, sin t / b, 1 / h) all along it."""
        t = np.asarray(t, dtype=float)
        m = min(self.a, self.b, self.h)
        return normalized(np.stack([np.cos(t) * (m / self.a), np.sin(t) * (m / self.b),
                                    np.full_like(t, m / self.h)], axis=-1))

    def interpolation_weight(self, s):
        """Side normals are interpolated along the generatrices when a vertex's normal is
        weighted by s (= |X - P| / |U - P|): see tessellate.py's proof for the cone."""
        return np.asarray(s, dtype=float)

    def ruling_plane_normal(self, u0, u1):
        """Normals of the planes through the apex and the unit chord u0-u1 (side quads lie in them)."""
        return np.cross(u0 - self.apex, u1 - self.apex)

    def scale_max(self, s_hi_of_segment):
        """Distances in a side plane scale from the unit curve by s (central projection from P)."""
        return s_hi_of_segment

    def inside(self, x, tol):
        """Is x (..., 3) in the solid nappe, to within tol (model units)?"""
        r = np.hypot(x[..., 0] / self.a, x[..., 1] / self.b) * min(self.a, self.b)
        return (r <= (1.0 - x[..., 2] / self.h) * min(self.a, self.b) + tol) & (x[..., 2] <= self.h + tol)

    # ---- exact measures: densities along t of the side between s = lo and s = hi ----------
    def lateral_area_density(self, t, lo, hi):
        """dA = s |(U - P) x U'| ds dt, integrated over s; (U - P) x U' = (h b cos t,
        h a sin t, a b)."""
        a, b, h = self.a, self.b, self.h
        cross = np.hypot(np.hypot((h * b) * np.cos(t), (h * a) * np.sin(t)), a * b)
        return 0.5 * cross * (hi * hi - lo * lo)

    def volume_reference(self) -> np.ndarray:
        """The point the divergence theorem is taken about: the apex, where the side's
        X . N term vanishes (every generatrix passes through it)."""
        return self.apex

    # The side adds nothing to the volume about the apex (every generatrix passes through
    # it): convex_body.py skips integrating this zero.
    lateral_volume_vanishes = True

    def lateral_volume_density(self, t, lo, hi):
        return np.zeros_like(np.asarray(t, dtype=float))


@dataclass(frozen=True)
class EllipticCylinder:
    """(x/a)^2 + (y/b)^2 <= 1, axis z, unbounded along it (planes bound it)."""

    a: float
    b: float

    s_min = -math.inf
    s_max = math.inf
    name = "elliptic cylinder"

    @property
    def size(self) -> float:
        return max(self.a, self.b)

    def unit(self, t):
        return _unit(self.a, self.b, t)

    def points(self, t, s):
        x = self.unit(t)
        x[..., 2] = s
        return x

    def tangent(self, t, s, ds):
        x = _unit_d1(self.a, self.b, t)
        x[..., 2] = ds
        return x

    def curve(self, cos_t, sin_t, s, ds):
        """X(t, s(t)) and dX/dt (the cone's, above)."""
        x = np.empty(np.shape(s) + (3,))
        x[..., 0] = self.a * cos_t
        x[..., 1] = self.b * sin_t
        x[..., 2] = s
        d = np.empty_like(x)
        d[..., 0] = -self.a * sin_t
        d[..., 1] = self.b * cos_t
        d[..., 2] = ds
        return x, d

    def constraint(self, n, d):
        return (0.0, 0.0, n[2]), (-n[0] * self.a, -n[1] * self.b, -d)

    def normal(self, t):
        t = np.asarray(t, dtype=float)
        m = min(self.a, self.b)
        return normalized(np.stack([np.cos(t) * (m / self.a), np.sin(t) * (m / self.b), np.zeros_like(t)], axis=-1))

    def interpolation_weight(self, s):
        """A side quad between generatrices t0, t1 is X = U0 + l (U1 - U0) + s e_z: the
        chord parameter l is affine in X, so unit normals interpolate along generatrices."""
        return np.ones_like(np.asarray(s, dtype=float))

    def ruling_plane_normal(self, u0, u1):
        return np.cross(u1 - u0, [0.0, 0.0, 1.0])

    def scale_max(self, s_hi_of_segment):
        return np.ones_like(s_hi_of_segment)  # parallel projection: distances unchanged

    def inside(self, x, tol):
        r = np.hypot(x[..., 0] / self.a, x[..., 1] / self.b) * min(self.a, self.b)
        return r <= min(self.a, self.b) + tol

    def lateral_area_density(self, t, lo, hi):
        return np.linalg.norm(_unit_d1(self.a, self.b, t), axis=-1) * (hi - lo)

    def volume_reference(self) -> np.ndarray:
        return np.zeros(3)

    lateral_volume_vanishes = False

    def lateral_volume_density(self, t, lo, hi):
        """X . (X_t x X_s) = a b: the side's divergence term about the origin."""
        return self.a * self.b * (hi - lo)
