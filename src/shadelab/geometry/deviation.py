"""A certified bound on the distance between the polyhedron and the true body.

Why the rims are all we need
----------------------------
Let K be the true body and K_n the polyhedron. Every vertex of K_n lies on the
surface of K and K is convex, so K_n (their convex hull) is inside K.

* A point y on the surface of K is at distance dist(y, K_n) from the polyhedron
  (its nearest point of K_n is on the polyhedron's surface, or y is on it).
* A point x on the surface of K_n has a supporting plane with outer unit normal
  u; walking from x along u we leave K within h_K(u) - h_Kn(u) (the difference of
  the support functions), so x is that close to the surface of K.
* Both are bounded by max_y dist(y, K_n) over y in K, which equals the Hausdorff
  distance of the two bodies and is attained at an extreme point of K, because
  dist(., K_n) is convex.

The extreme points of the truncated cone are its two rim ellipses. So the
two-sided surface distance is at most
    max over rim points y of dist(y, K_n) <= dist(y, rim chord of y's segment),
and that is what we compute, segment by segment, never under-stating it.

Base rim: the signed distance of B(t) from the chord line B_i B_(i+1) is
    d(t) = a cos t nu_x + b sin t nu_y - c,
a sinusoid in t, so its maximum over the segment is closed-form. (At the base
this bound is also the true distance: the dihedral angle at the rim is acute.)

Top rim: T(t) = P + mu(t) (B(t) - P). Let Pi be the plane through P, B_i and
B_(i+1) (the side face's plane); it meets the cut plane in the top chord. A plane
through P scales distances by mu, so
    dist(T(t), top chord line) = mu(t) d(t) sin(Pi, base) / sin(Pi, cut plane),
and mu(t) d(t) <= max mu * max d over the segment, both closed-form.

Chord line or chord segment: the distance to the line equals the distance to
the segment when the arc's projection onto the chord stays inside it, which
holds for a convex arc whose end tangents both point along the chord and turn
by less than pi. Where that check fails (only very coarse segments), the bound
falls back to dense sampling plus the curve's Lipschitz constant:
    max_t dist <= max over samples + max|curve'| * (sample step) / 2.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["segment_deviations"]

_FALLBACK_SAMPLES = 256


def _sinusoid_max(c1, c2, c0, t0, t1):
    """max over [t0, t1] of c1 cos t + c2 sin t + c0 (arrays), closed form."""
    r = np.hypot(c1, c2)
    phi = np.arctan2(c2, c1)
    t_star = t0 + np.mod(phi - t0, 2.0 * math.pi)
    inside = t_star <= t1
    ends = np.maximum(c1 * np.cos(t0) + c2 * np.sin(t0), c1 * np.cos(t1) + c2 * np.sin(t1))
    return np.where(inside, r, ends) + c0


def _projects_inside(tan0, tan1, chord):
    """True where the arc projects inside its chord (see the module docstring)."""
    forward = (np.einsum("ij,ij->i", tan0, chord) >= 0) & (np.einsum("ij,ij->i", tan1, chord) >= 0)
    turns_less_than_pi = (tan0[:, 0] * tan1[:, 1] - tan0[:, 1] * tan1[:, 0]) > 0
    return forward & turns_less_than_pi


def _point_segment_distance(p, s0, s1):
    """(m, k) distances from points p (m, k, 3) to segments s0-s1 (m, 3)."""
    d = (s1 - s0)[:, None, :]
    w = p - s0[:, None, :]
    u = np.clip(np.einsum("mkj,mkj->mk", w, d) / np.maximum(np.einsum("mkj,mkj->mk", d, d), 1e-300), 0.0, 1.0)
    return np.linalg.norm(w - u[..., None] * d, axis=-1)


def _sampled_bound(curve, t0, t1, s0, s1, lipschitz):
    """Certified max distance from curve(t), t in [t0, t1], to segments s0-s1."""
    k = _FALLBACK_SAMPLES
    frac = (np.arange(k) + 0.5) / k
    ts = t0[:, None] + (t1 - t0)[:, None] * frac[None, :]
    dist = _point_segment_distance(curve(ts), s0, s1)
    return dist.max(axis=1) + lipschitz * (t1 - t0) / (2 * k)


def segment_deviations(body, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Certified upper bounds on the rim deviation of each segment.

    t: (n,) increasing parametric angles in [0, 2 pi); segment i spans t[i]..t[i+1]
    (the last wraps to t[0] + 2 pi). Returns (base, top), each (n,) in model units."""
    t0 = np.asarray(t, dtype=float)
    t1 = np.roll(t0, -1)
    t1[-1] += 2.0 * math.pi
    a, b, h = body.a, body.b, body.height
    apex = np.array([0.0, 0.0, h])

    # Base: outward normal of chord i in the base plane (rims run counter-clockwise).
    b0, b1 = body.base_point(t0), body.base_point(t1)
    chord = b1 - b0
    length = np.linalg.norm(chord, axis=1)
    nu = np.stack([chord[:, 1], -chord[:, 0]], axis=1) / length[:, None]
    c = np.einsum("ij,ij->i", b0[:, :2], nu)
    d_base = np.maximum(_sinusoid_max(a * nu[:, 0], b * nu[:, 1], -c, t0, t1), 0.0)

    # Top: mu(t) d(t) scaled by the ratio of the sines of the side plane's angles.
    g_apex, (alpha, beta, delta) = body.g_apex, body.rim_coefficients
    mu_max = g_apex / (g_apex - _sinusoid_max(alpha, beta, delta, t0, t1))
    n_side = np.cross(b0 - apex, b1 - apex)
    n_side /= np.linalg.norm(n_side, axis=1, keepdims=True)
    sin_base = np.linalg.norm(np.cross(n_side, [0.0, 0.0, 1.0]), axis=1)
    sin_cut = np.linalg.norm(np.cross(n_side, body.cap_normal), axis=1)
    d_top = mu_max * d_base * sin_base / sin_cut

    # Where an arc may project outside its chord, fall back to the sampled bound.
    ok_base = _projects_inside(body.base_tangent(t0), body.base_tangent(t1), chord)
    tp0, tp1 = body.top_point(t0), body.top_point(t1)
    ok_top = _projects_inside(body.top_tangent(t0), body.top_tangent(t1), tp1 - tp0)
    if not ok_base.all():
        i = ~ok_base
        d_base[i] = _sampled_bound(body.base_point, t0[i], t1[i], b0[i], b1[i], max(a, b))
    if not ok_top.all():
        i = ~ok_top
        lip = _top_speed_bound(body)
        d_top[i] = _sampled_bound(body.top_point, t0[i], t1[i], tp0[i], tp1[i], lip)
    return d_base, d_top


def _top_speed_bound(body) -> float:
    """An upper bound on |dT/dt| = |mu' (B - P) + mu B'| over all t."""
    (alpha, beta, delta), g_apex = body.rim_coefficients, body.g_apex
    r = math.hypot(alpha, beta)
    g_max = delta + r
    dmu = g_apex * r / (g_apex - g_max) ** 2
    mu_max = g_apex / (g_apex - g_max)
    reach = math.hypot(max(body.a, body.b), body.height)
    return dmu * reach + mu_max * max(body.a, body.b)
