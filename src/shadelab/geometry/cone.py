"""A right elliptic cone cut by a plane: the body, its rims and its exact measures.

Model space: base ellipse (x/a)^2 + (y/b)^2 <= 1 in z = 0, apex P = (0, 0, h).
A generatrix joins the base point B(t) = (a cos t, b sin t, 0) to P; the cut
plane f(X) = A x + B y + C z + D = 0 must cross every generatrix strictly
between B(t) and P, and the part holding the base is kept.

We work with g = sign(f(P)) * f, so that g(P) > 0 > g(B(t)) for every t:
    g(B(t)) = alpha cos t + beta sin t + delta,
and the generatrix meets the plane at T(t) = P + mu(t) (B(t) - P) with
    mu(t) = g(P) / (g(P) - g(B(t)))  in (0, 1).
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import SceneError
from ..limits import LENGTH_MAX, LENGTH_MIN, MIN_THICKNESS, fmt, proportion_excess
from ..linalg.vectors import normalized
from ..values import finite_number, show
from .tessellate import segments_for_tolerance, tessellate

__all__ = ["TruncatedEllipticCone"]

# Plane values this close to zero (relative to the terms summed) count as touching:
# below it, mu would round to 0 or 1 and the caps would degenerate.
_TOUCH = 1e-9


def _check_size(name: str, value) -> float:
    """The size as the scene's schema takes it (numpy numbers too), in its length range."""
    x = finite_number(value)
    if x is None or not LENGTH_MIN <= x <= LENGTH_MAX:
        raise SceneError(f"body.{name} = {show(value)}: must be a finite number >= {fmt(LENGTH_MIN)} "
                         f"and <= {fmt(LENGTH_MAX)}")
    return x


def _check_plane(plane) -> tuple[float, ...]:
    coeffs = None
    if isinstance(plane, (list, tuple)) or (isinstance(plane, np.ndarray) and plane.ndim == 1):
        coeffs = tuple(finite_number(c) for c in plane)
    if coeffs is None or len(coeffs) != 4 or None in coeffs:
        raise SceneError(f"body.plane = {show(plane)}: must be a list of 4 finite numbers")
    return coeffs


class TruncatedEllipticCone:
    """The body. ``plane`` is (A, B, C, D); a plane that does not cut every
    generatrix strictly between base and apex raises SceneError saying why."""

    kind = "truncated_elliptic_cone"

    def __init__(self, a: float, b: float, height: float, plane):
        self.a = _check_size("a", a)
        self.b = _check_size("b", b)
        self.height = _check_size("height", height)
        why = proportion_excess(self.a, self.b, self.height)
        if why:
            raise SceneError(why)
        coeffs = _check_plane(plane)
        self.plane = coeffs  # as given
        # The plane's scale is meaningless: everything below uses it divided by its largest
        # coefficient, so [0, 3e299, 1e300, -1.2e300] and [0, 3e-301, 1e-300, -1.2e-300]
        # are the default plane, neither overflowing nor underflowing.
        largest = max(abs(c) for c in coeffs)
        self._unit_plane = tuple(c / largest for c in coeffs) if largest > 0.0 else coeffs
        self._classify_plane()

    # ---- the plane ---------------------------------------------------------
    def _classify_plane(self) -> None:
        A, B, C, D = self._unit_plane
        a, b, h = self.a, self.b, self.height
        norm = math.sqrt(A * A + B * B + C * C)
        shown = "[" + ", ".join(repr(c) for c in self.plane) + "]"
        if norm == 0.0:
            raise SceneError(f"body.plane = {shown}: is degenerate (A = B = C = 0); "
                             "the plane must cross every generatrix strictly between the base and the apex")
        f_apex = C * h + D
        rim = math.hypot(A * a, B * b)  # f on the base rim ranges over D -/+ rim
        # "Zero" is relative to the size of the terms that are summed, where rounding lives.
        apex_zero = _TOUCH * (abs(C * h) + abs(D))
        rim_zero = _TOUCH * (rim + abs(D))
        why = None
        if abs(f_apex) <= apex_zero:
            why = "passes through (or touches the cone at) the apex"
        else:
            s = 1.0 if f_apex > 0 else -1.0
            g_rim_max, g_rim_min = s * D + rim, s * D - rim
            if g_rim_min > rim_zero:
                z_axis = -D / C if C != 0 else math.nan
                if z_axis < 0:
                    why = "misses the cone: it lies below the base"
                elif z_axis > h:
                    why = "misses the cone: it lies above the apex"
                else:
                    why = "misses the cone"
            elif abs(g_rim_min) <= rim_zero and abs(g_rim_max) <= rim_zero:
                why = "lies in the base plane"
            elif abs(g_rim_min) <= rim_zero or abs(g_rim_max) <= rim_zero:
                why = "touches the base rim"
            elif g_rim_max > 0:
                why = "crosses the base"
        if why:
            raise SceneError(f"body.plane = {shown}: {why}; "
                             "the plane must cross every generatrix strictly between the base and the apex")
        self._sign = 1.0 if f_apex > 0 else -1.0
        self._g_apex = abs(f_apex)
        self._alpha = self._sign * A * a
        self._beta = self._sign * B * b
        self._delta = self._sign * D
        n = self._sign * np.array([A, B, C]) / norm
        self.cap_normal = n  # outward normal of the cut cap (points to the apex side)
        self._check_thickness(shown, g_rim_max)

    def _check_thickness(self, shown: str, g_rim_max: float) -> None:
        """Refuse a cut that leaves a sliver: along the generatrix the cut comes nearest the
        base (where g(B(t)) is largest, g_rim_max < 0), the kept part is the fraction
        1 - mu = -g_B / (g(P) - g_B) of it; under MIN_THICKNESS the caps all but coincide
        (volume 0). Measured by what is left, with no division that can fail."""
        thinnest = -g_rim_max / (self._g_apex - g_rim_max)  # g(P) > 0 > g_rim_max: no 0 / 0
        if thinnest < MIN_THICKNESS:
            raise SceneError(f"body.plane = {shown}: leaves a sliver (its thinnest part is {thinnest:.3g} of the "
                             f"generatrix; at least {fmt(MIN_THICKNESS)} is needed): move the cut away from the base")

    # ---- the plane in the body's terms (see the module docstring) ----------------
    @property
    def g_apex(self) -> float:
        """g(P) > 0, the signed plane value at the apex."""
        return self._g_apex

    @property
    def rim_coefficients(self) -> tuple[float, float, float]:
        """(alpha, beta, delta) of g(B(t)) = alpha cos t + beta sin t + delta < 0."""
        return self._alpha, self._beta, self._delta

    # ---- rims and their derivatives (t may be an array) ---------------------
    def g_base(self, t):
        return self._alpha * np.cos(t) + self._beta * np.sin(t) + self._delta

    def mu(self, t):
        return self._g_apex / (self._g_apex - self.g_base(t))

    def base_point(self, t) -> np.ndarray:
        """(..., 3) points B(t) on the base rim."""
        t = np.asarray(t, dtype=float)
        return np.stack([self.a * np.cos(t), self.b * np.sin(t), np.zeros_like(t)], axis=-1)

    def top_point(self, t) -> np.ndarray:
        """(..., 3) points T(t) where the generatrix through B(t) meets the plane.

        Computed as P + mu (B - P), the exact intersection of the line with the plane."""
        t = np.asarray(t, dtype=float)
        mu = self.mu(t)
        return np.stack([mu * self.a * np.cos(t), mu * self.b * np.sin(t), self.height * (1.0 - mu)], axis=-1)

    def base_tangent(self, t) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        return np.stack([-self.a * np.sin(t), self.b * np.cos(t), np.zeros_like(t)], axis=-1)

    def top_tangent(self, t) -> np.ndarray:
        """dT/dt = mu' (B - P) + mu B'."""
        t = np.asarray(t, dtype=float)
        gb = self.g_base(t)
        dgb = -self._alpha * np.sin(t) + self._beta * np.cos(t)
        gap = self._g_apex - gb
        mu = self._g_apex / gap
        dmu = mu * (dgb / gap)  # g(P) g_B' / gap^2, without overflowing gap^2
        b_minus_p = self.base_point(t) - np.array([0.0, 0.0, self.height])
        return dmu[..., None] * b_minus_p + mu[..., None] * self.base_tangent(t)

    def lateral_normal(self, t) -> np.ndarray:
        """(..., 3) unit outward normals of the lateral surface along generatrix t.

        grad((x/a)^2 + (y/b)^2 - (1 - z/h)^2) is proportional to
        (cos t / a, sin t / b, 1 / h) all along the generatrix."""
        t = np.asarray(t, dtype=float)
        # Times the smallest size: no component overflows when a size is tiny, and
        # normalized() scales before squaring, so none underflows either.
        m = min(self.a, self.b, self.height)
        n = np.stack([np.cos(t) * (m / self.a), np.sin(t) * (m / self.b), np.full_like(t, m / self.height)], axis=-1)
        return normalized(n)

    # ---- exact measures of the true body --------------------------------------
    def _mu_squared_integral(self) -> float:
        """Integral of mu(t)^2 over [0, 2 pi], closed form:
        g(P) - g(B(t)) = p - r cos(t - phi) with p = g(P) - delta, r = |(alpha, beta)|,
        and the integral of (p - r cos u)^-2 is 2 pi p / (p^2 - r^2)^(3/2)."""
        p = self._g_apex - self._delta
        r = math.hypot(self._alpha, self._beta)
        return self._g_apex ** 2 * 2.0 * math.pi * p / (p * p - r * r) ** 1.5

    def top_cap_area(self) -> float:
        """The cut ellipse's area: its xy-projection is the base ellipse scaled radially by
        mu(t), whose area is (ab / 2) * integral of mu^2; divide by |cos| of the plane's tilt."""
        projected = 0.5 * self.a * self.b * self._mu_squared_integral()
        return projected / abs(self.cap_normal[2])

    def volume(self) -> float:
        """Exact: divergence theorem about the apex. The lateral surface contains P and
        adds nothing; V = (h * area(base) - dist(P, plane) * area(top)) / 3."""
        dist_apex = self._g_apex / math.sqrt(sum(c * c for c in self._unit_plane[:3]))
        return (self.height * math.pi * self.a * self.b - dist_apex * self.top_cap_area()) / 3.0

    def lateral_area(self, rtol: float = 1e-13) -> float:
        """Lateral area between base and cut: integral of |(B - P) x B'| (1 - mu^2) / 2 dt.

        The integrand is smooth and 2 pi-periodic, so the trapezoidal rule converges
        geometrically; points are doubled until two estimates agree to ``rtol``."""
        apex = np.array([0.0, 0.0, self.height])
        n, prev = 64, None
        while True:
            t = np.arange(n) * (2.0 * math.pi / n)
            cross = np.cross(self.base_point(t) - apex, self.base_tangent(t))
            value = float(np.sum(0.5 * np.linalg.norm(cross, axis=-1) * (1.0 - self.mu(t) ** 2)) * 2 * math.pi / n)
            if prev is not None and abs(value - prev) <= rtol * abs(value) or n > 1 << 22:
                return value
            prev, n = value, n * 2

    def area(self) -> float:
        return math.pi * self.a * self.b + self.top_cap_area() + self.lateral_area()

    def centre(self) -> np.ndarray:
        """The point the object turns about: the middle of the body's bounding box."""
        t = np.linspace(0.0, 2.0 * math.pi, 721)
        pts = np.concatenate([self.base_point(t), self.top_point(t)])
        return 0.5 * (pts.min(axis=0) + pts.max(axis=0))

    # ---- accuracy --------------------------------------------------------------
    def check_tolerance(self, tolerance: float) -> None:
        """Raise SceneError if ``tolerance`` needs more than MAX_SEGMENTS segments."""
        segments_for_tolerance(self, tolerance, estimate_only=True)

    def tessellate(self, tolerance: float | None = None, segments: int | None = None):
        """The certified polyhedron (a Mesh). Exactly one of tolerance / segments."""
        return tessellate(self, tolerance=tolerance, segments=segments)

    def __repr__(self) -> str:
        return (f"TruncatedEllipticCone(a={self.a!r}, b={self.b!r}, height={self.height!r}, "
                f"plane={list(self.plane)!r})")
