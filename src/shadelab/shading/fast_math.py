"""exp2, log2 and exp in float32, written so that LLVM vectorises the loops that call them.

The float32 twins of the lighting kernels (jit/twins.py) call these where the float64
kernels call libm (terms.SINGLE names them): a call to libm's expf or log2f inside a row
loop keeps the whole loop scalar, and these are a few multiplications and additions,
inlined. Range reduction is exact (the exponent's bits); the polynomials are Cephes'
(S. L. Moshier, Cephes Math Library, exp2f.c and logf.c), whose stated peak relative
errors over their reduced ranges are 1.7e-7 (exp2) and 7.6e-8 (log of the mantissa):
about 1.5 and 0.7 units of float32's last place. tests/test_fast_math.py checks them
against float64 over the whole float32 range the kernels use.

Limits, which the kernels' arguments respect: exp2(t) for t below -126 is 2^-126 (the
least normal float32: the lighting takes any such value as 0 within its bounds) and for t
above 127 is 2^127; log2(x) for x > 0, subnormal x included (0 gives about -191, which
the kernels never use: pow01 selects 0 there).
"""
from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

__all__ = ["exp2_f32", "log2_f32", "exp_f32"]

_F = np.float32
_I = np.int32
_T_MIN, _T_MAX = _F(-126.0), _F(127.0)
_HALF, _ONE = _F(0.5), _F(1.0)
_LOG2E = _F(1.4426950408889634)
_SQRT2 = _F(1.4142135623730951)
_TINY = _F(np.finfo(np.float32).tiny)
_TWO_64 = _F(2.0 ** 64)
# exp2f.c: 2^f - 1 = f P(f) for f in [-1/2, 1/2].
_E0, _E1, _E2 = _F(1.535336188319500e-4), _F(1.339887440266574e-3), _F(9.618437357674640e-3)
_E3, _E4, _E5 = _F(5.550332471162809e-2), _F(2.402264791363012e-1), _F(6.931472028550421e-1)
# logf.c: log(1 + f) = f - f^2 / 2 + f^3 P(f) for 1 + f in [sqrt(1/2), sqrt(2)).
_L = tuple(_F(c) for c in (7.0376836292e-2, -1.1514610310e-1, 1.1676998740e-1, -1.2420140846e-1,
                            1.4249322787e-1, -1.6668057665e-1, 2.0000714765e-1, -2.4999993993e-1,
                            3.3333331174e-1))
_MANTISSA, _ONE_BITS, _BIAS, _SHIFT = _I(0x007FFFFF), _I(0x3F800000), _I(127), _I(23)


@intrinsic
def _bits(typingctx, x):
    """The bits of a float32 as an int32."""
    if x != types.float32:
        return None

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(32))

    return types.int32(types.float32), codegen


@intrinsic
def _from_bits(typingctx, i):
    """The float32 whose bits an int32 holds."""
    if i != types.int32:
        return None

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.FloatType())

    return types.float32(types.int32), codegen


@njit(cache=True, error_model="numpy", inline="always")
def exp2_f32(t):
    """2^t for float32 t (see the module's limits)."""
    t = min(max(t, _T_MIN), _T_MAX)
    n = np.floor(t + _HALF)
    f = t - n  # exact, in [-1/2, 1/2]
    p = (((((_E0 * f + _E1) * f + _E2) * f + _E3) * f + _E4) * f + _E5) * f + _ONE
    return p * _from_bits(_I((_I(n) + _BIAS) << _SHIFT))  # numba widens int32 sums: narrowed back


@njit(cache=True, error_model="numpy", inline="always")
def log2_f32(x):
    """log2(x) for float32 x > 0 (see the module's limits)."""
    small = x < _TINY  # subnormal: scaled into the normal range first
    bits = _bits(x * _TWO_64 if small else x)
    e = (bits >> _SHIFT) - (_BIAS + (_I(64) if small else _I(0)))
    m = _from_bits(_I((bits & _MANTISSA) | _ONE_BITS))  # in [1, 2)
    big = m > _SQRT2
    f = (m * _HALF if big else m) - _ONE  # in [sqrt(1/2) - 1, sqrt(2) - 1)
    z = f * f
    p = _L[0]
    for c in _L[1:]:
        p = p * f + c
    ln = f + (p * f * z - _HALF * z)
    return ln * _LOG2E + _F(e + (_I(1) if big else _I(0)))


@njit(cache=True, error_model="numpy", inline="always")
def exp_f32(x):
    """e^x for float32 x, as 2^(x log2 e): x's relative rounding grows by |x|, as libm's does."""
    return exp2_f32(x * _LOG2E)
