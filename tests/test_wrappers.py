"""jit/wrappers.py: shadelab's kernels are compiled without numba's C-callback wrapper,
a kernel first compiled as another's callee (with an array argument) without its CPython
wrapper, and a call from Python still gets the right number (in this process, and from
the disk cache in another one); a callee of scalars keeps it; code outside the package
keeps both wrappers (a first-class function still works)."""
from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from numba import njit, types

import shadelab  # noqa: F401  (installs the wrappers' flags)
from shadelab.jit import wrappers
from shadelab.jit.wrappers import has_python_wrapper
from shadelab.pipeline import vertex_stage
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


def _farthest_squared(points, origin) -> float:
    return float(np.max(np.sum((points - origin) ** 2, axis=1)))


_POINTS = np.array([[0.5, -1.0, 2.0], [3.0, 0.25, -0.5], [-2.0, 1.5, 1.0]])
_ORIGIN = np.array([0.25, 0.5, -0.75])


def test_a_callee_of_arrays_has_no_python_wrapper_until_python_calls_it_and_then_gives_the_same_number():
    callee = njit(vertex_stage.max_offset_squared.py_func)  # shadelab's, fresh: nothing cached

    @njit
    def caller(points, origin):
        return callee(points, origin) + 1.0

    assert caller(_POINTS, _ORIGIN) == 1.0 + _farthest_squared(_POINTS, _ORIGIN)
    (compiled,) = callee.overloads.values()
    assert not has_python_wrapper(compiled)
    assert callee(_POINTS, _ORIGIN) == _farthest_squared(_POINTS, _ORIGIN)  # compiled again, wrapped
    (compiled,) = callee.overloads.values()
    assert has_python_wrapper(compiled)
    assert caller(_POINTS[:2], _ORIGIN) == 1.0 + _farthest_squared(_POINTS[:2], _ORIGIN)


def test_a_callee_of_scalars_alone_keeps_its_python_wrapper():
    callee = njit(terms.f_schlick.py_func)

    @njit
    def caller(c, f0):
        return callee(c, f0) + 1.0

    assert caller(0.5, 0.04) == 1.0 + (0.04 + (1.0 - 0.04) * 0.25 * 0.25 * 0.5)  # f_schlick's order
    (compiled,) = callee.overloads.values()
    assert has_python_wrapper(compiled)


_FIRST = """
import numpy as np
from numba import njit
from shadelab.pipeline import vertex_stage
from shadelab.jit.wrappers import has_python_wrapper
@njit
def caller(points, origin):
    return vertex_stage.max_offset_squared(points, origin) * 2.0
points, origin = np.array(POINTS), np.array(ORIGIN)
print(repr(caller(points, origin)), [has_python_wrapper(c) for c in vertex_stage.max_offset_squared.overloads.values()])
"""
_SECOND = """
import numpy as np
from shadelab.pipeline import vertex_stage
from shadelab.jit.wrappers import has_python_wrapper
points, origin = np.array(POINTS), np.array(ORIGIN)
print(repr(vertex_stage.max_offset_squared(points, origin)),
      [has_python_wrapper(c) for c in vertex_stage.max_offset_squared.overloads.values()])
"""


@pytest.mark.slow
def test_a_callee_cached_without_its_wrapper_is_called_from_python_in_a_new_process(tmp_path):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path), PYTHONPATH=os.path.join(_ROOT, "src"))
    values = {"POINTS": repr(_POINTS.tolist()), "ORIGIN": repr(_ORIGIN.tolist())}

    def run(script):
        for name, value in values.items():
            script = script.replace(name, value)
        return subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True,
                              check=True).stdout.strip().split(maxsplit=1)

    expected = _farthest_squared(_POINTS, _ORIGIN)
    assert run(_FIRST) == [repr(2.0 * expected), "[False]"]  # cached as the caller's callee only
    assert run(_SECOND) == [repr(expected), "[True]"]  # loaded without, compiled again with it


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
