"""An independent S, written from the README's formulas in plain Python (no numba, no
shadelab import), and an independent albedo integral with scipy's adaptive quadrature
in coordinates about the mirror direction (not the half vector that analysis/ uses)."""
import math

from scipy import integrate


def s_reference(mat, l, v):
    """S for unit l, v about n = +z, as the README's table defines it."""
    nl = l[2]
    if mat.model == "lambert" or nl <= 0.0:
        return 0.0
    if mat.model == "phong":
        r = (-l[0], -l[1], 2 * nl - l[2])  # 2 (n.l) n - l with n = +z
        return max(0.0, r[0] * v[0] + r[1] * v[1] + r[2] * v[2]) ** mat.shininess
    if mat.model == "blinn_phong":
        return max(0.0, _half(l, v)[0]) ** mat.blinn_shininess
    return cook_torrance_reference(mat, l, v)[3]


def _half(l, v):
    """n.h and v.h for h = normalize(l + v) (n = +z; the normal where l = -v)."""
    hx, hy, hz = l[0] + v[0], l[1] + v[1], l[2] + v[2]
    hn = math.sqrt(hx * hx + hy * hy + hz * hz)
    h = (hx / hn, hy / hn, hz / hn) if hn > 1e-300 else (0.0, 0.0, 1.0)
    return h[2], max(0.0, v[0] * h[0] + v[1] * h[1] + v[2] * h[2])


def cook_torrance_reference(mat, l, v):
    """(D, F, G, S) of Cook-Torrance for unit l, v about n = +z, as the README's table and
    the cited papers write them (D, F and G at every direction, S = 0 where n.l <= 0 or
    n.v <= 0)."""
    nl, nv = l[2], v[2]
    nh, vh = _half(l, v)
    m = max(mat.roughness, 1e-3)
    physical = mat.normalization == "physical"
    if mat.distribution == "ggx":  # Walter et al. 2007, eq. 33
        d = m * m / (math.pi * ((m * m - 1) * nh * nh + 1) ** 2) if nh > 0 else 0.0
    else:  # Cook & Torrance 1982, eq. 4 (text: / 4); Walter et al. 2007, eq. 25 (physical: / pi)
        d = math.exp((nh * nh - 1) / (m * m * nh * nh)) / (m * m * nh ** 4) if nh > 0 else 0.0
        d /= math.pi if physical else 4.0
    if mat.geometry == "v_cavity":  # Blinn 1977
        g = min(1.0, 2 * nh * nv / vh, 2 * nh * nl / vh) if vh > 1e-12 else 1.0
    else:
        g = _g1(nl, m, mat.distribution) * _g1(nv, m, mat.distribution)
    f0, cos_f = mat.f0, {"schlick": nv, "schlick_vh": vh}.get(mat.fresnel)
    # Schlick 1994 on n.v or v.h (cosines clamped to [0, 1]); the lab text's 1 / (1 + n.v)
    f = (f0 + (1 - f0) * (1 - min(max(cos_f, 0.0), 1.0)) ** 5 if cos_f is not None
         else 1 / (1 + max(nv, 0.0)))
    if nl <= 0.0 or nv <= 0.0:
        return d, f, g, 0.0
    return d, f, g, math.pi * f * g * d / (4 * nv) if physical else f * g * d / (nv * nl)


def _g1(x, m, distribution):
    if x <= 0.0:  # below the horizon: masked
        return 0.0
    if distribution == "ggx":  # Walter et al. 2007, eq. 34
        return 2 * x / (x + math.sqrt(m * m + (1 - m * m) * x * x))
    s = math.sqrt(max(0.0, 1 - x * x))
    if s == 0.0:
        return 1.0
    a = x / (m * s)  # Walter et al. 2007, eq. 27
    return 1.0 if a >= 1.6 else (3.535 * a + 2.181 * a * a) / (1 + 2.276 * a + 2.577 * a * a)


def albedo_reference(mat, theta_v_deg, width, tol=1e-9):
    """(1/pi) * integral of S over the hemisphere of l, by nested scipy.integrate.quad in
    polar coordinates (alpha, beta) about the mirror direction r of v; the horizon is
    alpha < atan2(sin(theta_v) cos(beta), cos(theta_v)) + pi/2. ``width``: the lobe's
    angular width, where the alpha range is split so that quad sees the peak."""
    tv = math.radians(theta_v_deg)
    sv, cv = math.sin(tv), math.cos(tv)
    r, e1 = (-sv, 0.0, cv), (cv, 0.0, sv)
    v = (sv, 0.0, cv)

    def inner(beta):
        a_max = math.atan2(sv * math.cos(beta), cv) + 0.5 * math.pi
        cb, sb = math.cos(beta), math.sin(beta)

        def f(alpha):
            ca, sa = math.cos(alpha), math.sin(alpha)
            l = (ca * r[0] + sa * cb * e1[0], sa * sb, ca * r[2] + sa * cb * e1[2])
            return s_reference(mat, l, v) * sa

        cuts, c = [0.0], width
        while c < a_max:
            cuts.append(c)
            c *= 2
        cuts.append(a_max)
        return sum(integrate.quad(f, a, b, epsabs=tol, epsrel=tol, limit=200)[0] for a, b in zip(cuts, cuts[1:]))

    return 2 * integrate.quad(inner, 0.0, math.pi, epsabs=tol, epsrel=tol, limit=200)[0] / math.pi
