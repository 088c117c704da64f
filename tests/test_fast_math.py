"""shading/fast_math.py against float64 numpy: exp2 and log2 within two units of
float32's last place over the range the lighting uses, exp within that times (1 + |x|)
(the rounding of x log2 e), and the stated limits; the loops that call them vectorise."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from numba import njit

from shadelab.shading.fast_math import exp2_f32, exp_f32, log2_f32


@njit(error_model="numpy")
def _exp2_rows(x, out):
    for i in range(x.shape[0]):
        out[i] = exp2_f32(x[i])


@njit(error_model="numpy")
def _log2_rows(x, out):
    for i in range(x.shape[0]):
        out[i] = log2_f32(x[i])


@njit(error_model="numpy")
def _exp_rows(x, out):
    for i in range(x.shape[0]):
        out[i] = exp_f32(x[i])


def run(rows, x):
    x = np.asarray(x, np.float32)
    out = np.empty_like(x)
    rows(x, out)
    return out


def ulps(got, want):
    """|got - want| in units of the last place of want rounded to float32."""
    return np.abs(got.astype(np.float64) - want) / np.spacing(np.abs(want.astype(np.float32))).astype(np.float64)


@pytest.mark.slow  # seconds of work: left out of `make test-fast`
@settings(max_examples=200)
@given(st.lists(st.floats(-126.0, 127.0, width=32), min_size=1, max_size=64))
def test_exp2_is_within_two_ulps(t):
    t = np.asarray(t, np.float32)
    assert ulps(run(_exp2_rows, t), np.exp2(t.astype(np.float64))).max() <= 2.0


@pytest.mark.slow  # seconds of work: left out of `make test-fast`
@settings(max_examples=200)
@given(st.lists(st.floats(float(np.float32(1e-45)), float(np.float32(3e38)), width=32), min_size=1, max_size=64))
def test_log2_is_within_two_ulps_subnormals_included(x):
    x = np.asarray(x, np.float32)
    want = np.log2(x.astype(np.float64))
    got = run(_log2_rows, x)
    # Near x = 1 the result is near 0: its ulp is tiny; the error is relative to the
    # mantissa's logarithm there, and within two ulps of it.
    assert (ulps(got, want) <= 2.0).all()


@pytest.mark.slow  # seconds of work: left out of `make test-fast`
@settings(max_examples=200)
@given(st.lists(st.floats(-87.0, 0.0, width=32), min_size=1, max_size=64))
def test_exp_is_within_two_ulps_times_one_plus_x(x):
    x = np.asarray(x, np.float32)
    assert (ulps(run(_exp_rows, x), np.exp(x.astype(np.float64))) <= 2.0 * (1.0 + np.abs(x))).all()


def test_the_limits():
    """exp2 below -126 is the least normal float32, above 127 is 2^127; log2 of 0 is
    finite; dense sweeps hold the bound everywhere, near 1 included."""
    tiny = np.finfo(np.float32).tiny
    assert (run(_exp2_rows, [-127.0, -300.0, -np.inf]) == tiny).all()
    assert (run(_exp2_rows, [128.0, 1e30, np.inf]) == np.float32(2.0 ** 127)).all()
    assert np.isfinite(run(_log2_rows, [0.0])).all()
    t = np.linspace(-126, 127, 2_000_001, dtype=np.float32)
    assert ulps(run(_exp2_rows, t), np.exp2(t.astype(np.float64))).max() <= 2.0
    x = np.concatenate([np.linspace(0.5, 2.0, 1_000_001), 1.0 - np.logspace(-7, -1, 100_001)]).astype(np.float32)
    assert ulps(run(_log2_rows, x), np.log2(x.astype(np.float64))).max() <= 2.0


def test_a_loop_calling_them_vectorises():
    """The point of them: no call is left in the loop (libm's would keep it scalar)."""
    x = np.ones(64, np.float32)
    for rows in (_exp2_rows, _log2_rows, _exp_rows):
        rows(x, np.empty_like(x))
        (asm,) = rows.inspect_asm().values()
        assert "ymm" in asm and "call" not in asm.split("\n", 1)[1].split(".Lfunc_end")[0], rows
