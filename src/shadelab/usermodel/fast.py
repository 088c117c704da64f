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
Nothing here is disk-cached (usermodel/ is outside the kernel-cache stamp)."""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..shading.fast_math import exp2_f32, log2_f32

__all__ = ["pow_f32", "exp_f32", "log_f32", "log2_f32_user", "FAST"]

_F = np.float32
_ZERO, _HALF, _ONE = _F(0.0), _F(0.5), _F(1.0)
_INF, _NAN = _F(math.inf), _F(math.nan)
_LOG2E, _LN2 = _F(1.4426950408889634), _F(0.6931471805599453)


@njit(error_model="numpy", inline="always")
def pow_f32(x, y):
    """x ** y in float32, as Python's float power (see the module)."""
    x, y = _F(x), _F(y)
    ax = abs(x)
    v = exp2_f32(y * log2_f32(ax if ax > _ZERO else _ONE))
    v = v if ax > _ZERO else (_ONE if y == _ZERO else (_ZERO if y > _ZERO else _INF))
    integer = np.floor(y) == y
    odd = integer & (np.floor(y * _HALF) != y * _HALF)
    v = -v if (x < _ZERO) & odd else v
    v = _ONE if x == _ONE else v  # 1 ** y = 1, even for y NaN (and x ** 0 = 1, above, even for x NaN)
    nan = ((x != x) & (y != _ZERO)) | ((y != y) & (x != _ONE)) | ((x < _ZERO) & (not integer) & (y == y))
    return _NAN if nan else v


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
