"""The microfacet terms, one small pure function each (numba, scalar float64).

Symbols are the papers': c = n.h (cosine of the half-vector angle), m the
roughness, x a cosine against the normal. Each function is finite for every
argument in its documented range; the guards say where and why.
"""
from __future__ import annotations

import math

from numba import njit

__all__ = ["d_beckmann_text", "d_beckmann", "d_ggx", "g_v_cavity", "g1_smith_ggx", "g1_smith_beckmann",
           "f_schlick", "f_simple", "exp_neg", "pow_unit", "M_MIN"]

# Roughness below this is treated as this: D tends to a delta as m -> 0, and m^2 c^4 in
# the denominators would underflow to 0 (inf colours). At 1e-3 the Beckmann peak is 2.5e5.
M_MIN = 1e-3


# Below this exponent D is under 1e-30 for every m and c (exp(-87) = 1.6e-38, and
# m^2 c^4 >= 1e-6 * 1e-4 there), so it is taken as 0.
_EXP_FLOOR = -87.0


@njit(cache=True, error_model="numpy")
def exp_neg(x):
    """exp(x) for x <= 0, as plain arithmetic so that loops over pixels vectorise (numba has
    no vector exp without Intel's SVML): exp(x) = exp(x / 256)^256, the small exponential
    by its degree-8 Taylor polynomial (relative error < 3e-10 on [-0.34, 0]), then 8
    squarings: relative error below 1e-7 on [-87, 0]. Callers treat x < -87 as exp = 0."""
    y = max(x, _EXP_FLOOR) * (1.0 / 256.0)
    p = 1.0 + y * (1.0 + y * (0.5 + y * (1.0 / 6.0 + y * (1.0 / 24.0 + y * (1.0 / 120.0 + y * (
        1.0 / 720.0 + y * (1.0 / 5040.0 + y * (1.0 / 40320.0))))))))
    for _ in range(8):
        p = p * p
    return p


@njit(cache=True, error_model="numpy")
def _beckmann_shape(c, m):
    """exp((c^2 - 1) / (m^2 c^2)) / (m^2 c^4), and 0 where c <= 0 or the exponential is 0."""
    inv_m2 = 1.0 / max(m, M_MIN) ** 2
    c2 = c * c
    inv_c2 = 1.0 / max(c2, 1e-150)  # one division serves both quotients
    x = (c2 - 1.0) * inv_m2 * inv_c2
    value = exp_neg(x) * inv_m2 * inv_c2 * inv_c2
    return value if c > 0.0 and x > _EXP_FLOOR else 0.0


@njit(cache=True, error_model="numpy")
def d_beckmann_text(c, m):
    """Beckmann distribution as the lab text writes it (Cook & Torrance 1982, eq. 4's form):
    D = exp((c^2 - 1) / (m^2 c^2)) / (4 m^2 c^4).

    The lab's code computes exp(c^2 - 1 / (m^2 c^2)), an operator-precedence slip;
    this is the formula. c <= 0 (half vector below the surface) gives 0."""
    return 0.25 * _beckmann_shape(c, m)


@njit(cache=True, error_model="numpy")
def d_beckmann(c, m):
    """Normalised Beckmann distribution (Beckmann & Spizzichino 1963; Walter et al. 2007, eq. 25):
    D = exp((c^2 - 1) / (m^2 c^2)) / (pi m^2 c^4); its projected integral over the hemisphere is 1."""
    return _beckmann_shape(c, m) * (1.0 / math.pi)


@njit(cache=True, error_model="numpy")
def d_ggx(c, m):
    """GGX / Trowbridge-Reitz (Walter et al. 2007, eq. 33, with alpha = m):
    D = m^2 / (pi ((m^2 - 1) c^2 + 1)^2)."""
    if c <= 0.0:
        return 0.0
    m2 = max(m, M_MIN) ** 2
    t = (m2 - 1.0) * c * c + 1.0
    return m2 / (math.pi * t * t)


@njit(cache=True, error_model="numpy")
def g_v_cavity(nh, nv, nl, vh):
    """Cook & Torrance's (1982) V-cavity shadowing-masking, after Blinn 1977:
    G = min(1, 2 (n.h)(n.v) / (v.h), 2 (n.h)(n.l) / (v.h)).

    v.h = cos of half the angle between l and v, so it is >= 0 and is 0 only for
    l = -v; there both ratios are unbounded and G = 1."""
    k = 2.0 * nh / max(vh, 1e-12)
    return min(1.0, k * nv, k * nl) if vh > 1e-12 else 1.0


@njit(cache=True, error_model="numpy")
def g1_smith_ggx(x, m):
    """Smith masking for GGX (Walter et al. 2007, eq. 34, in cosines):
    G1 = 2x / (x + sqrt(m^2 + (1 - m^2) x^2)); x = n.v or n.l, in (0, 1]."""
    if x <= 0.0:
        return 0.0
    m2 = max(m, M_MIN) ** 2
    return 2.0 * x / (x + math.sqrt(m2 + (1.0 - m2) * x * x))


@njit(cache=True, error_model="numpy")
def g1_smith_beckmann(x, m):
    """Smith masking for Beckmann, Walter et al. 2007 eq. 27's rational approximation:
    a = x / (m sqrt(1 - x^2)); G1 = (3.535 a + 2.181 a^2) / (1 + 2.276 a + 2.577 a^2)
    for a < 1.6, else 1. At x = 1, a is infinite: G1 = 1."""
    if x <= 0.0:
        return 0.0
    s = math.sqrt(max(0.0, 1.0 - x * x))
    mm = max(m, M_MIN)
    if x >= 1.6 * mm * s:  # a >= 1.6, written without dividing by s
        return 1.0
    a = x / (mm * s)
    return (3.535 * a + 2.181 * a * a) / (1.0 + 2.276 * a + 2.577 * a * a)


@njit(cache=True, error_model="numpy")
def f_schlick(cos_theta, f0):
    """Schlick's (1994) approximation of Fresnel reflectance: F0 + (1 - F0)(1 - cos)^5."""
    k = 1.0 - min(max(cos_theta, 0.0), 1.0)
    k2 = k * k
    return f0 + (1.0 - f0) * k2 * k2 * k


@njit(cache=True, error_model="numpy")
def f_simple(nv):
    """The lab text's cheap substitute: F = 1 / (1 + n.v) (no parameter, suits metals)."""
    return 1.0 / (1.0 + max(nv, 0.0))


_LN2 = 0.6931471805599453
_SQRT_HALF = 0.7071067811865476


@njit(cache=True, error_model="numpy")
def pow_unit(x, s):
    """x^s for x in [0, 1] and s >= 0 (the Phong and Blinn-Phong lobes), as plain
    arithmetic so that loops over pixels vectorise (a call to pow stops LLVM):
    x = m 2^e with m in [sqrt(1/2), sqrt(2)) by a fixed ladder of exact scalings by powers
    of two, ln m = 2 atanh(u), u = (m - 1) / (m + 1) (|u| < 0.172, 8 terms: relative error
    < 1e-12), then exp_neg(s ln x): relative error below 1e-7 overall. 0^s is 0 for s > 0,
    x^0 is 1 (also 0^0, as Python's pow)."""
    m = max(x, 1e-300)  # below 1e-300, x^s is taken as (1e-300)^s: under 1e-30 unless s < 0.1
    e = 0.0
    for k in (512, 256, 128, 64, 32, 16, 8, 4, 2, 1):  # unrolled by numba's literal tuple loop
        scaled = m < 2.0 ** -k
        m = m * 2.0 ** k if scaled else m
        e = e - k if scaled else e
    low = m < _SQRT_HALF
    m = m * 2.0 if low else m
    e = e - 1.0 if low else e
    u = (m - 1.0) / (m + 1.0)
    u2 = u * u
    ln_m = 2.0 * u * (1.0 + u2 * (1.0 / 3.0 + u2 * (1.0 / 5.0 + u2 * (1.0 / 7.0 + u2 * (
        1.0 / 9.0 + u2 * (1.0 / 11.0 + u2 * (1.0 / 13.0 + u2 * (1.0 / 15.0))))))))
    y = min(s * (ln_m + e * _LN2), 0.0)
    value = exp_neg(y) if y > _EXP_FLOOR else 0.0
    if s == 0.0:
        return 1.0
    return value if x > 0.0 else 0.0
