"""Vectorisable float32 versions of what a model file's formulas call most: ``x ** y``,
``math.pow``, ``math.exp``, ``math.log``, ``math.log2``. The float32 namespace of a
model file (compiled.py) calls these in their place, so that the per-pixel row loop stays
vectorised as the built-in models' loops are (a call to libm's powf or expf keeps the
whole loop scalar: 8 times slower per sample on the 2-core VM). They are the built-in
twins' own polynomials (shading/fast_math.py: about 1.5 units of float32's last place;
2^t for t beyond [-126, 127] is taken as 2^-126 or 2^127, as the built-in models take it),
with Python's special cases kept: x ** 0 = 1 and 1 ** y = 1 (NaN too), 0 ** 0 = 1, 0 ** y = 0 (y > 0) or inf (y < 0), a
negative base with an integer exponent signed by its parity, a negative base with a
fractional exponent NaN, NaN in, NaN out; exp of NaN is NaN, log of 0 -inf, of x < 0 NaN.
These are inlined into a model file's kernels, which disk_cache.py keeps on disk under a
key that covers this file's text (usermodel/ is outside the kernel-cache stamp)."""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..shading.fast_math import exp2_f32, log2_f32

__all__ = ["pow_f32", "exp_f32", "log_f32", "log2_f32_user", "half_dots_f32", "FAST"]

_F = np.float32
_ZERO, _HALF, _ONE = _F(0.0), _F(0.5), _F(1.0)
_INF, _NAN = _F(math.inf), _F(math.nan)
_LOG2E, _LN2 = _F(1.4426950408889634), _F(0.6931471805599453)


@njit(error_model="numpy", inline="always")
def pow_f32(x, y):
    """x ** y in float32, as Python's float power (see the module).

    Every special case is a float select on a value of y alone (zero_value, sign, at_nan),
    so that where y is the same for the whole row (a parameter, as in (n.h)^b) LLVM
    computes them once outside the loop and each sample pays a few selects. Written with
    boolean & and | the masks went through LLVM's <8 x i1> packing, about 30 instructions a
    sample: a sixth of the Blinn-Phong row (benchmarks/user_model_drag.py)."""
    x, y = _F(x), _F(y)
    # log2 of |x| unguarded: at 0 and NaN it is a finite number of no use, which the
    # selects below replace (a select of |x| before the log, and the subnormal test
    # then folded into it, cost about 10 instructions a sample: LLVM widened the
    # exponent's offset to 64-bit lanes).
    v = exp2_f32(y * log2_f32(abs(x)))
    zero_value = _ONE if y == _ZERO else (_ZERO if y > _ZERO else (_INF if y < _ZERO else _NAN))  # 0 ** y
    integer = np.floor(y) == y
    sign = (_ONE if np.floor(y * _HALF) == y * _HALF else -_ONE) if integer else _NAN  # of (-|x|) ** y
    at_nan = _ONE if y == _ZERO else _NAN  # NaN ** y
    # x > 0, x < 0 (a fractional y, and y NaN, make it NaN), x = 0, x NaN: one select each
    v = v if x > _ZERO else (v * sign if x < _ZERO else (zero_value if x == _ZERO else at_nan))
    v = v if y == y else _NAN
    return _ONE if x == _ONE else v  # 1 ** y = 1, even for y NaN


@njit(error_model="numpy", inline="always")
def exp_f32(x):
    """e^x in float32."""
    x = _F(x)
    return _NAN if x != x else exp2_f32(x * _LOG2E)


@njit(error_model="numpy", inline="always")
def log2_f32_user(x):
    """log2(x) in float32: -inf at 0, NaN below."""
    x = _F(x)
    v = log2_f32(x if x > _ZERO else _ONE)
    return v if x > _ZERO else (-_INF if x == _ZERO else _NAN)


@njit(error_model="numpy", inline="always")
def log_f32(x):
    """ln(x) in float32: -inf at 0, NaN below."""
    return log2_f32_user(x) * _LN2


# math.<name> -> its float32 replacement; ** and math.pow -> pow_f32.
FAST = {"exp": exp_f32, "log": log_f32, "log2": log2_f32_user, "pow": pow_f32}



_HH_MIN = _F(np.finfo(np.float32).tiny)


@njit(error_model="numpy", inline="always")
def half_dots_f32(nx, ny, nz, lx, ly, lz, vx, vy, vz):
    """(hx, hy, hz, n.h, v.h) for unit h = normalize(l + v) in float32, the per-pixel
    pass's half vector (h = n where l + v vanishes, as models.half_vector).

    Two savings over normalising h and then taking dot products, which cost a model file
    1.5 ns a sample on the 2-core VM (a quarter of the Blinn-Phong row) where the built-in's
    algebra ((n.(l + v))^2 / |l + v|^2, models._blinn_phong) needs no square root: n.h and
    v.h are n.(l + v) and v.(l + v) times 1 / |l + v| (h itself only for the term rows'
    output; LLVM drops it from the lit rows), and, inlined into a row loop compiled with
    ROW_FASTMATH ("afn", "arcp"), 1 / sqrt is lowered to the CPU's reciprocal square root
    estimate and one Newton step (vrsqrtps on x86) in place of a square root and a
    division. About 2 units of float32's last place (tests/test_user_model.py). The
    float64 path (probe, plots) keeps models.half_vector."""
    sx, sy, sz = lx + vx, ly + vy, lz + vz
    hh = sx * sx + sy * sy + sz * sz
    ok = hh >= _HH_MIN
    inv = _ONE / math.sqrt(hh if ok else _ONE)
    nv = nx * vx + ny * vy + nz * vz
    nh = (nx * sx + ny * sy + nz * sz) * inv if ok else _ONE
    vh = (vx * sx + vy * sy + vz * sz) * inv if ok else nv
    return (sx * inv if ok else nx), (sy * inv if ok else ny), (sz * inv if ok else nz), nh, vh
