"""jit/wrappers.py: shadelab's kernels are compiled without numba's C-callback wrapper,
a kernel first compiled as another's callee without its CPython wrapper, and a call from
Python still gets the right number (in this process, and from the disk cache in another
one); code outside the package keeps both wrappers (a first-class function still works)."""
from __future__ import annotations

import os
import subprocess
import sys

import pytest
from numba import njit, types

import shadelab  # noqa: F401  (installs the wrappers' flags)
from shadelab.jit import wrappers
from shadelab.jit.wrappers import has_python_wrapper
from shadelab.shading import terms

_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _has_cfunc_wrapper(dispatcher) -> bool:
    (compiled,) = dispatcher.overloads.values()
    name = compiled.fndesc.llvm_cfunc_wrapper_name
    return compiled.library.get_pointer_to_function(name) != 0


def test_a_shadelab_kernel_called_from_python_has_its_python_wrapper_and_no_cfunc_wrapper():
    kernel = njit(terms.f_simple.py_func)  # a fresh dispatcher of shadelab's function: nothing cached
    assert kernel(0.25) == 1.0 / 1.25
    assert kernel.py_func.__module__ == "shadelab.shading.terms"
    (compiled,) = kernel.overloads.values()
    assert has_python_wrapper(compiled)
    assert not _has_cfunc_wrapper(kernel)


def test_a_callee_has_no_python_wrapper_until_python_calls_it_and_then_gives_the_same_number():
    callee = njit(terms.f_schlick.py_func)  # shadelab's: compiled for the caller without the wrapper

    @njit
    def caller(c, f0):
        return callee(c, f0) + 1.0

    assert caller(0.5, 0.04) == pytest.approx(1.0 + 0.04 + 0.96 * 0.5 ** 5, rel=1e-15)
    (compiled,) = callee.overloads.values()
    assert not has_python_wrapper(compiled)
    assert callee(0.5, 0.04) == pytest.approx(0.04 + 0.96 * 0.5 ** 5, rel=1e-15)  # compiled again, wrapped
    (compiled,) = callee.overloads.values()
    assert has_python_wrapper(compiled)
    assert caller(0.25, 0.04) == pytest.approx(1.0 + 0.04 + 0.96 * 0.75 ** 5, rel=1e-15)


_FIRST = """
from numba import njit
from shadelab.shading import terms
from shadelab.jit.wrappers import has_python_wrapper
@njit
def caller(k, f0):
    return terms.f_schlick(k, f0) * 2.0
print(caller(0.5, 0.04), [has_python_wrapper(c) for c in terms.f_schlick.overloads.values()])
"""
_SECOND = """
from shadelab.shading import terms
from shadelab.jit.wrappers import has_python_wrapper
print(terms.f_schlick(0.5, 0.04), [has_python_wrapper(c) for c in terms.f_schlick.overloads.values()])
"""


@pytest.mark.slow
def test_a_callee_cached_without_its_wrapper_is_called_from_python_in_a_new_process(tmp_path):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path), PYTHONPATH=os.path.join(_ROOT, "src"))
    first = subprocess.run([sys.executable, "-c", _FIRST], env=env, capture_output=True, text=True, check=True)
    expected = 0.04 + (1.0 - 0.04) * 0.25 * 0.25 * 0.5  # f_schlick's own order of operations
    assert first.stdout.split() == [repr(2.0 * expected), "[False]"]  # cached as the caller's callee only
    second = subprocess.run([sys.executable, "-c", _SECOND], env=env, capture_output=True, text=True, check=True)
    assert second.stdout.split() == [repr(expected), "[True]"]  # loaded without, compiled again with it


def _outside(x):
    return 2.0 * x + 1.0


def test_a_function_outside_the_package_keeps_its_wrappers_and_works_as_a_first_class_value():
    outside = njit(_outside)
    signature = types.float64(types.FunctionType(types.float64(types.float64)), types.float64)

    @njit(signature)
    def apply(f, x):
        return f(x)

    assert apply(outside, 3.0) == 7.0  # goes through the C-callback wrapper
    assert _has_cfunc_wrapper(outside)
    assert not wrappers._own(_outside)
