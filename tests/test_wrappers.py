"""jit/wrappers.py: shadelab's kernels are compiled without numba's C-callback wrapper,
and code outside the package keeps it (a first-class function still works)."""
from __future__ import annotations

from numba import njit, types

import shadelab  # noqa: F401  (installs the wrappers' flag)
from shadelab.jit import wrappers
from shadelab.shading import terms


def _has_cfunc_wrapper(dispatcher) -> bool:
    (compiled,) = dispatcher.overloads.values()
    name = compiled.fndesc.llvm_cfunc_wrapper_name
    return any(f.name == name for f in compiled.library._final_module.functions)


def test_a_shadelab_kernel_has_no_cfunc_wrapper_and_still_runs_from_python():
    kernel = njit(terms.f_simple.py_func)  # a fresh dispatcher of shadelab's function: nothing cached
    assert kernel(0.25) == 1.0 / 1.25  # called through its CPython wrapper
    assert kernel.py_func.__module__ == "shadelab.shading.terms"
    assert not _has_cfunc_wrapper(kernel)


def _outside(x):
    return 2.0 * x + 1.0


def test_a_function_outside_the_package_keeps_its_wrapper_and_works_as_a_first_class_value():
    outside = njit(_outside)
    signature = types.float64(types.FunctionType(types.float64(types.float64)), types.float64)

    @njit(signature)
    def apply(f, x):
        return f(x)

    assert apply(outside, 3.0) == 7.0  # goes through the C-callback wrapper
    assert _has_cfunc_wrapper(outside)
    assert not wrappers._own(_outside)
