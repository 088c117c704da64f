"""Directional albedo of the specular term: the white furnace, made visible.

    A(theta_v) = (1/pi) * integral over the hemisphere of S(l, v) d omega_l

with S the renderer's own factor (``factor._s``). Under a uniform white environment
(Is = 1 from every direction) the specular term then returns ks * A, so A <= 1 means it
never sends back more than it receives. For Lambert's kd (n.l) the same integral is kd.

Method (summarised in ``METHOD``). Two changes of variables put each lobe at a pole of
its coordinates and the horizon n.l = 0 on a closed-form curve, so every panel below
holds a smooth integrand and the domain is integrated exactly, at grazing angles too:

- Lambert, Blinn-Phong, Cook-Torrance: the half vector h replaces l (l = 2 (v.h) h - v,
  d omega_l = 4 (v.h) d omega_h), in polar coordinates (theta, phi) about n; D and
  (n.h)^shininess depend on theta alone. At fixed theta, n.l = A cos(phi) + B in closed
  form, so the horizon is phi_max(theta) exactly. theta: panels graded geometrically
  from a quarter of the lobe width (roughness m, or 1/sqrt(shininess)), with breaks
  where the horizon starts and stops cutting ((90 deg -/+ theta_v) / 2) and where G has
  a kink at phi = 0 or pi; phi: panels cut at the n.l levels of V-cavity's kinks and at
  geometric levels of n.l towards the horizon (the text form's 1 / (n.l)).
- Phong: polar coordinates (alpha, beta) about the mirror direction of v, where S =
  max(0, cos alpha)^n depends on alpha alone and the horizon is alpha <
  atan2(sin theta_v cos beta, cos theta_v) + 90 deg; alpha graded from the lobe width,
  broken at 90 deg; beta graded about 90 deg, where the horizon moves fast at grazing.

Every panel is Gauss-Legendre (24 nodes in theta or alpha, 12 in phi or beta) mapped by
the smoothstep u -> 3u^2 - 2u^3, which absorbs square-root behaviour at the breaks;
the plane of incidence is a mirror plane, so half of phi (beta) is integrated and
doubled. Accuracy: within 2.1e-5 absolute of scipy's adaptive quadrature (tolerance
1e-9, other coordinates, an independent S) for shininess 1..10000, roughness 0.01..1,
every D, G, F and normalisation, theta_v 0..89.5 deg (README; tests/test_albedo.py).
"""
from __future__ import annotations

import math
import threading

import numpy as np
from numba import njit

from .factor import _s, material_params

__all__ = ["albedo", "albedo_curves", "over_one", "OVER_ONE_MARGIN", "lobe_width", "theta_v_grid", "METHOD", "METHOD_SHORT"]

METHOD = ("Gauss-Legendre panels over the hemisphere in half-vector polar coordinates (Phong: about the "
          "mirror direction), graded from the lobe width, broken at the horizon and at G's kinks; "
          "within 2.1e-5 absolute of scipy adaptive quadrature")
METHOD_SHORT = "Gauss-Legendre panels in half-vector coordinates (Phong: about the mirror), horizon exact; error < 2.1e-5"

OVER_ONE_MARGIN = 1e-4  # five times the quadrature's error bound: above it, A > 1 for sure
_NODES_THETA = 24  # Gauss-Legendre nodes per theta panel
_NODES_PHI = 12  # Gauss-Legendre nodes per phi panel
_MAX_PANELS = 40


def theta_v_grid(step: float = 0.5) -> np.ndarray:
    """0, step, ..., 89.5 degrees. 90 itself is left out: there n.v = 0 and the renderer's
    Cook-Torrance S is 0 by definition, while the curve's limit is not."""
    return np.arange(0.0, 90.0 - 1e-9, step)


def lobe_width(material) -> float:
    """Angular width (radians) of the lobe about h = n: where the quadrature is graded
    (a model file's: estimated from its S, usermodel/analysis.py)."""
    if material.model == "user":
        from ..usermodel.analysis import user_lobe_width

        return user_lobe_width(material)
    if material.model == "cook_torrance":
        return max(float(material.roughness), 1e-3)
    return 1.0 / math.sqrt(max(float(material.exponent), 1.0))


@njit(cache=True, error_model="numpy")
def _sorted(values):
    """``values`` (a few dozen panel edges or levels, finite) sorted ascending in place and
    returned: the values np.sort returns. An insertion sort, because numba compiles
    np.sort's quicksort (five functions, 2-4 CPU-s) anew in every process that compiles a
    kernel calling it, and each model file's albedo kernel is such a kernel
    (usermodel/analysis.py); at these sizes it sorts as fast."""
    for i in range(1, values.size):
        x = values[i]
        j = i - 1
        while j >= 0 and values[j] > x:
            values[j + 1] = values[j]
            j -= 1
        values[j + 1] = x
    return values


@njit(cache=True, error_model="numpy", inline="always")
def _phi_panel(params, sv, cv, sth, cth, a, b, x_p, w_p):
    """Integral over phi in [a, b] of S * 4 (v.h), the half vector at polar angle th."""
    total = 0.0
    for j in range(x_p.size):
        uu = 0.5 * (x_p[j] + 1.0)
        phi = a + (b - a) * uu * uu * (3.0 - 2.0 * uu)
        wphi = 0.5 * w_p[j] * (b - a) * 6.0 * uu * (1.0 - uu)
        hx, hy, hz = sth * math.cos(phi), sth * math.sin(phi), cth
        vh = sv * hx + cv * hz
        lx, ly, lz = 2.0 * vh * hx - sv, 2.0 * vh * hy, 2.0 * vh * hz - cv
        total += wphi * _s(params, lx, ly, lz, sv, 0.0, cv) * 4.0 * vh
    return total


@njit(cache=True, error_model="numpy", inline="always")
def _phi_integral(params, sv, cv, th, floor, x_p, w_p):
    """Integral over phi in [0, phi_max] at half-vector polar angle th, where
    n.l = A cos(phi) + B (A = sin(theta_v) sin(2 th), B = cos(theta_v) cos(2 th)) is
    positive. The panels are cut where n.l takes given levels: V-cavity's G switches
    terms at n.l = n.v / (4 cos^2 th - 1), n.v and n.v (4 cos^2 th - 1) (kinks), and
    geometric levels from ``floor`` up follow the text form's 1 / (n.l)."""
    sth, cth = math.sin(th), math.cos(th)
    big_a, big_b = sv * math.sin(2.0 * th), cv * math.cos(2.0 * th)
    if big_a <= 1e-12:  # n.l does not depend on phi
        return _phi_panel(params, sv, cv, sth, cth, 0.0, math.pi, x_p, w_p) if big_b > 0.0 else 0.0
    nl_top, nl_bottom = big_a + big_b, big_b - big_a  # at phi = 0 and phi = pi
    if nl_top <= 0.0:
        return 0.0
    nl_floor = max(nl_bottom, 0.0)  # levels strictly inside the visible range only
    levels = np.empty(64)
    k = 0
    c = 4.0 * cth * cth - 1.0
    for level in (cv, cv * c, cv / c if c > 0.0 else -1.0):
        if nl_floor < level < nl_top:
            levels[k] = level
            k += 1
    level = floor
    while level < nl_top and k < 60:
        if level > nl_floor:
            levels[k] = level
            k += 1
        level *= 2.0
    levels = _sorted(levels[:k])[::-1]  # decreasing n.l = increasing phi
    total = 0.0
    lo = 0.0
    for q in range(levels.size + 1):
        if q < levels.size:
            hi = math.acos(min(1.0, max(-1.0, (levels[q] - big_b) / big_a)))
        else:
            hi = math.pi if nl_bottom >= 0.0 else math.acos(min(1.0, max(-1.0, -big_b / big_a)))
        if hi > lo:
            total += _phi_panel(params, sv, cv, sth, cth, lo, hi, x_p, w_p)
            lo = hi
    return total


@njit(cache=True, error_model="numpy", nogil=True)
def _albedo_kernel(params, theta_v, w0, kinks, x_t, w_t, x_p, w_p, out):
    width = 4.0 * w0
    for i in range(theta_v.size):
        tv = theta_v[i]
        sv, cv = math.sin(tv), math.cos(tv)
        t_start = 0.5 * (0.5 * math.pi - tv)  # horizon curve starts cutting phi
        t_top = 0.5 * (0.5 * math.pi + tv)  # and has cut everything
        floor = 0.125 * min(cv, width)  # lowest n.l level of the phi panels
        edges = np.empty(_MAX_PANELS + 3 + kinks.shape[1])
        k = 0
        edges[k] = 0.0
        k += 1
        b = w0
        while b < t_top and k < _MAX_PANELS:
            edges[k] = b
            k += 1
            b *= 2.0
        for j in range(kinks.shape[1]):
            if 0.0 < kinks[i, j] < t_top:
                edges[k] = kinks[i, j]
                k += 1
        edges[k] = t_start
        edges[k + 1] = t_top
        edges = _sorted(edges[:k + 2])
        total = 0.0
        for e in range(edges.size - 1):
            a, b = edges[e], edges[e + 1]
            if b - a <= 0.0 or a >= t_top:
                continue
            for q in range(x_t.size):
                u = 0.5 * (x_t[q] + 1.0)
                th = a + (b - a) * u * u * (3.0 - 2.0 * u)
                wth = 0.5 * w_t[q] * (b - a) * 6.0 * u * (1.0 - u)
                sth = math.sin(th)
                inner = _phi_integral(params, sv, cv, th, floor, x_p, w_p)
                total += wth * sth * inner
        out[i] = 2.0 * total / math.pi  # both halves of the circle, then the 1/pi


@njit(cache=True, error_model="numpy", inline="always")
def _alpha_integral(params, sv, cv, r, e1, cb, sb, a_max, w0, x_t, w_t):
    """Integral over alpha in [0, a_max] of S sin(alpha), l at angle alpha from the
    mirror direction r: panels graded from w0, a breakpoint at 90 deg (Phong's max(0, .))."""
    total = 0.0
    a = 0.0
    b = w0
    while a < a_max:
        hi = min(b, a_max)
        if a < 0.5 * math.pi < hi:
            hi = 0.5 * math.pi
        for q in range(x_t.size):
            u = 0.5 * (x_t[q] + 1.0)
            al = a + (hi - a) * u * u * (3.0 - 2.0 * u)
            wal = 0.5 * w_t[q] * (hi - a) * 6.0 * u * (1.0 - u)
            ca, sa = math.cos(al), math.sin(al)
            lx, ly, lz = ca * r[0] + sa * cb * e1[0], sa * sb, ca * r[2] + sa * cb * e1[2]
            total += wal * sa * _s(params, lx, ly, lz, sv, 0.0, cv)
        a = hi
        b = max(2.0 * b, hi)
    return total


@njit(cache=True, error_model="numpy", nogil=True)
def _albedo_mirror_kernel(params, theta_v, w0, x_t, w_t, x_p, w_p, out):
    """The same integral in polar coordinates (alpha, beta) about the mirror direction r
    of v, for Phong, whose S = max(0, cos alpha)^n depends on alpha alone. The horizon is
    alpha < atan2(sin(theta_v) cos(beta), cos(theta_v)) + 90 deg; in beta it moves fast
    near 90 deg at grazing angles, where the beta panels are graded on cot(theta_v)."""
    r = np.empty(3)
    e1 = np.empty(3)
    for i in range(theta_v.size):
        tv = theta_v[i]
        sv, cv = math.sin(tv), math.cos(tv)
        r[0], r[1], r[2] = -sv, 0.0, cv
        e1[0], e1[1], e1[2] = cv, 0.0, sv
        edges = np.empty(2 * _MAX_PANELS + 3)
        k = 0
        edges[k] = 0.0
        edges[k + 1] = math.pi
        edges[k + 2] = 0.5 * math.pi
        k += 3
        d = cv / max(sv, 1e-12)
        while d < 0.5 * math.pi and k < 2 * _MAX_PANELS:
            edges[k], edges[k + 1] = 0.5 * math.pi - d, 0.5 * math.pi + d
            k += 2
            d *= 2.0
        edges = _sorted(edges[:k])
        total = 0.0
        for e in range(edges.size - 1):
            a, b = edges[e], edges[e + 1]
            for q in range(x_p.size):
                u = 0.5 * (x_p[q] + 1.0)
                be = a + (b - a) * u * u * (3.0 - 2.0 * u)
                wbe = 0.5 * w_p[q] * (b - a) * 6.0 * u * (1.0 - u)
                cb, sb = math.cos(be), math.sin(be)
                a_max = math.atan2(sv * cb, cv) + 0.5 * math.pi
                total += wbe * _alpha_integral(params, sv, cv, r, e1, cb, sb, a_max, w0, x_t, w_t)
        out[i] = 2.0 * total / math.pi


def _theta_kinks(material, theta_v: np.ndarray) -> np.ndarray:
    """Half-vector polar angles where Cook-Torrance's G has a kink at the edge of the phi
    range (phi = 0 or pi, h in the plane of incidence), for each theta_v: there the inner
    integral's derivative jumps, so the theta panels must break there.

    With h at signed angle t in the plane, l is at 2t - theta_v: n.l = cos(2t - theta_v),
    n.h = cos t, v.h = cos(theta_v - t). V-cavity switches where 2 (n.h)(n.l) = v.h,
    2 (n.h)(n.v) = v.h or n.l = n.v; the Beckmann-Smith approximation where n.l reaches
    its a = 1.6 point. Roots by sign changes on a fine grid, refined by linear interpolation
    (misplacing a kink by ~1e-6 rad costs nothing visible)."""
    if material.model != "cook_torrance":
        return np.zeros((theta_v.size, 0))
    t = np.linspace(-0.5 * math.pi, 0.5 * math.pi, 4097)[None, :]
    tv = theta_v[:, None]
    nl, nh, vh, nv = np.cos(2 * t - tv), np.cos(t), np.cos(tv - t), np.cos(tv)
    conditions = []
    if material.geometry == "v_cavity":
        conditions += [2 * nh * nl - vh, 2 * nh * nv - vh, nl - nv]
    elif material.distribution == "beckmann":
        m = max(float(material.roughness), 1e-3)
        conditions += [nl - 1.6 * m / math.sqrt(1 + 2.56 * m * m)]
    roots = [np.zeros((theta_v.size, 0))]
    for g in conditions:
        g = np.where(nl > 0, g, np.nan)
        change = (np.sign(g[:, :-1]) * np.sign(g[:, 1:])) < 0
        frac = g[:, :-1] / np.where(change, g[:, :-1] - g[:, 1:], 1.0)
        root_t = np.where(change, t[:, :-1] + frac * (t[0, 1] - t[0, 0]), np.nan)
        roots.append(np.abs(root_t))
    out = np.concatenate(roots, axis=1)
    keep = np.any(np.isfinite(out), axis=0)
    return np.nan_to_num(out[:, keep], nan=-1.0)


# The curves last computed, by material and angles, most recent last: one curve over the
# default grid is 6 million evaluations of S (0.2-0.6 CPU-s), and the same ones are asked
# for again and again (the Plots dock when a material comes back or "all models" is
# toggled, a report's every model, each command of a session). A model file's curves are
# always computed: its S is the file's text, which can change under the same path.
_CURVES: dict[tuple, np.ndarray] = {}
_CURVES_KEPT = 64
_CURVES_LOCK = threading.Lock()


def albedo(material, theta_v_deg) -> np.ndarray:
    """A(theta_v) for the resolved material at each angle (degrees, in [0, 90))."""
    theta = np.radians(np.atleast_1d(np.asarray(theta_v_deg, dtype=np.float64)))
    if np.any(theta < 0) or np.any(theta >= 0.5 * math.pi):
        raise ValueError("theta_v must lie in [0, 90) degrees")
    key = None if material.model == "user" else (material, theta.tobytes())
    with _CURVES_LOCK:
        kept = _CURVES.pop(key, None)
        if kept is not None:
            _CURVES[key] = kept
            return kept.copy()
    out = _albedo(material, theta)
    if key is not None:
        with _CURVES_LOCK:
            _CURVES[key] = out.copy()
            while len(_CURVES) > _CURVES_KEPT:
                del _CURVES[next(iter(_CURVES))]
    return out


def _albedo(material, theta: np.ndarray) -> np.ndarray:
    """albedo's quadrature at theta (radians)."""
    x_t, w_t = np.polynomial.legendre.leggauss(_NODES_THETA)
    x_p, w_p = np.polynomial.legendre.leggauss(_NODES_PHI)
    out = np.empty(theta.size)
    params, w0 = material_params(material), 0.25 * lobe_width(material)
    if material.model == "phong":
        _albedo_mirror_kernel(params, theta, w0, x_t, w_t, x_p, w_p, out)
    else:
        kernel = _albedo_kernel
        if material.model == "user":  # the same quadrature over the model file's S
            from ..usermodel.analysis import user_kernel

            kernel = user_kernel(_albedo_kernel, material)
        kernel(params, theta, w0, _theta_kinks(material, theta), x_t, w_t, x_p, w_p, out)
    return out


def over_one(curves: dict, theta_v_deg) -> dict[str, dict]:
    """{label: {"max": A, "theta_v": angle}} for each curve whose albedo exceeds 1 (by
    more than OVER_ONE_MARGIN, above the quadrature's error): it returns more than it
    receives."""
    theta = np.asarray(theta_v_deg, dtype=np.float64)
    out = {}
    for label, a in curves.items():
        a = np.asarray(a, dtype=np.float64)
        if a.size and a.max() > 1.0 + OVER_ONE_MARGIN:
            i = int(a.argmax())
            out[label] = {"max": float(a[i]), "theta_v": float(theta[i])}
    return out


def albedo_curves(materials: dict[str, dict], theta_v_deg) -> dict[str, list[float]]:
    """{label: A at each angle} for labelled resolved materials."""
    return {label: albedo(m, theta_v_deg).tolist() for label, m in materials.items()}
