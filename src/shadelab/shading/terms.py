"""The microfacet terms, one small pure function each (numba, scalar float64).

Symbols are the papers': c = n.h (cosine of the half-vector angle), m the
roughness, x a cosine against the normal. Each function is finite for every
argument in its documented range; the guards say where and why.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .fast_math import exp2_f32, exp_f32, log2_f32

__all__ = ["pow01", "d_beckmann_text", "d_beckmann", "d_ggx", "g_v_cavity", "g1_smith_ggx", "g1_smith_beckmann",
           "f_schlick", "f_simple", "M_MIN"]

# Roughness below this is treated as this: D tends to a delta as m -> 0, and m^2 c^4 in
# the denominators would underflow to 0 (inf colours). At 1e-3 the Beckmann peak is 2.5e5.
M_MIN = 1e-3


# Below this exponent D is under 1e-30 for every m and c (exp(-87) = 1.6e-38, and
# m^2 c^4 >= 1e-6 * 1e-4 there), so it is taken as 0 (and exp never underflows to a
# subnormal, which is slow).
_EXP_FLOOR = -87.0
_C2_MIN = 1e-150  # (n.h)^2 below this is taken as this: one division serves both quotients
_POSITIVE_MIN = 1e-300
# Their values in the float32 twins (jit/twins.py): float32's least normal number.
# (-87 holds in float32 too: exp(-87) = 1.6e-38 is normal there.)
_F32_TINY = float(np.finfo(np.float32).tiny)
FLOAT32 = {"_C2_MIN": _F32_TINY, "_POSITIVE_MIN": _F32_TINY}


# The terms' transcendental functions: libm's in float64; in the float32 twins, which
# light the image, fast_math's (SINGLE: jit/twins.py puts them in the twins' place), so that
# the row loops vectorise (a libm call kept them scalar).
@njit(cache=True, error_model="numpy", inline="always")
def _log2(x):
    return math.log2(x)


@njit(cache=True, error_model="numpy", inline="always")
def _exp2(t):
    return 2.0 ** t  # LLVM makes 2 ** t a call to exp2


@njit(cache=True, error_model="numpy", inline="always")
def _exp(x):
    return math.exp(x)


SINGLE = {"_log2": log2_f32, "_exp2": exp2_f32, "_exp": exp_f32}


# Inlined in numba's IR: with fast_math's polynomials in the twins, LLVM no longer inlined
# the call itself, and a call in the row loop keeps it scalar.
@njit(cache=True, error_model="numpy", inline="always")
def pow01(x, y):
    """x ** y for x in [0, 1] and y >= 0, as exp2(y log2 x) (0 ** 0 = 1, as pow).

    The lighting exponents' one power: libm's pow costs 24-25 ns a call on the 2-core
    AMD VM, log2 and exp2 together 17 (the row loops are bound by these calls). The
    relative error grows with |t| = |log2 of the result|: at most (|t| + 2) 2^-52, under
    2.4e-13 for every normal result. Where x = 0, t is -inf or NaN, and is not used."""
    t = y * _log2(x)
    value = _exp2(t)
    return value if x > 0.0 else (1.0 if y == 0.0 else 0.0)


@njit(cache=True, error_model="numpy", inline="always")  # as pow01
def _beckmann_shape(c, m):
    """exp((c^2 - 1) / (m^2 c^2)) / (m^2 c^4), and 0 where c <= 0 or the exponential is 0."""
    inv_m2 = 1.0 / max(m, M_MIN) ** 2
    c2 = c * c
    inv_c2 = 1.0 / max(c2, _C2_MIN)
    x = (c2 - 1.0) * inv_m2 * inv_c2
    value = _exp(max(x, _EXP_FLOOR)) * inv_m2 * inv_c2 * inv_c2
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
    s = math.sqrt(max(0.0, 1.0 - x * x))
    mm = max(m, M_MIN)
    a = x / max(mm * s, _POSITIVE_MIN)  # computed everywhere and selected: no branch in the pixel loops
    rational = (3.535 * a + 2.181 * a * a) / (1.0 + 2.276 * a + 2.577 * a * a)
    value = 1.0 if x >= 1.6 * mm * s else rational  # a >= 1.6, tested without dividing by s
    return value if x > 0.0 else 0.0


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

