"""call_fast / call_keyed: the compiled entry found by a cheap fingerprint is the one numba's
own dispatcher would run, for every argument type a fingerprint must tell apart."""
from typing import NamedTuple

import numpy as np
import pytest
from numba import njit

from shadelab.jit.specialise import call_fast, specialisations_used


class Pair(NamedTuple):
    a: np.ndarray
    b: np.ndarray


@njit(cache=False)
def _kind(pair, scale):
    """Says which types it was compiled for (numba decides the flags and isinstance while
    typing), so a wrong entry gives a wrong answer, not a crash."""
    return (pair.a.itemsize * 1000 + pair.a.ndim * 100 + (10 if pair.a.flags.c_contiguous else 0)
            + (1 if isinstance(scale, int) else 2))


def _arrays():
    base = np.arange(24, dtype=np.float64).reshape(4, 6)
    return [base, base.astype(np.float32), base[:, ::2], base.T, base.ravel(), base.astype(np.int32)]


@pytest.mark.slow  # seconds of work: left out of `make test-fast`
@pytest.mark.parametrize("first", range(6))
def test_each_array_type_reaches_its_own_specialisation(first):
    """Whatever was called before, each array type gets what numba's dispatcher gives it."""
    arrays = _arrays()
    order = arrays[first:] + arrays[:first]
    for a in order + order:  # twice: the second pass runs from the fingerprint cache
        pair = Pair(a, np.ones(3))
        assert call_fast(_kind, pair, 3) == _kind(pair, 3)
        assert call_fast(_kind, pair, 3.0) == _kind(pair, 3.0)


def test_read_only_arrays_are_told_apart():
    a = np.ones((2, 2))
    b = a.copy()
    b.flags.writeable = False
    call_fast(_kind, Pair(a, a), 1)
    call_fast(_kind, Pair(b, b), 1)
    readonly = [not t[0][0].mutable for t in specialisations_used(_kind) if t[0][0].ndim == 2]
    assert True in readonly and False in readonly
