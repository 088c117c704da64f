"""Single-precision twins of the lighting kernels: the same source, computed in float32.

The per-pixel pass lights in float32 (the sample's normal and point, the parameters, every
term), as OpenGL's fragment shaders do; vertices, flat polygons, plots and the scalar path
stay float64. numba types a float literal as float64 and float32 * float64 as float64, so
a float32 argument alone does not make a formula single-precision: ``single(kernel)``
recompiles the kernel's own source with

- every float literal (and math.pi, math.e, math.inf, math.nan) as an np.float32 constant;
- every float constant of the module it reads (guards such as models._TINY) as float32:
  the value the module's ``FLOAT32`` mapping gives, else the constant rounded to float32;
  a constant or literal that float32 cannot hold as a normal number (1e-300 rounds to 0)
  is an error here, so that no guard silently becomes 0;
- every lighting kernel it calls (a numba dispatcher of TWINNED_MODULES) replaced by its
  own twin, made the same way, or by the float32 version its module's ``SINGLE``
  mapping names (terms.py: the vectorisable exp2, log2 and exp of fast_math.py). The
  overloads ``models.specular`` and ``specular_terms`` return the twin of the terms they
  put together (plain functions, compiled where they are called) when their arguments
  are float32.

The twin keeps the kernel's jit options (cache included: it is cached under the name
``<kernel>_float32``, stamped as the kernel's own file) and its line numbers.
tests/test_single.py checks that no float64 value is left in a twin's arithmetic, and the
twins' results against float64 within float32's error bounds.
"""
from __future__ import annotations

import ast
import inspect
import math
import sys
import textwrap
import threading

import numpy as np
from numba import njit
from numba.core.caching import NullCache
from numba.core.registry import CPUDispatcher

from . import wrappers

__all__ = ["single", "is_single", "made_twins"]

# Modules whose kernels get twins when a twin calls them (the lighting); everything else
# a twin calls is called as it is (the store, the tone map: their float64 arithmetic is
# what the float buffers' encode repeats, so it must not change).
TWINNED_MODULES = ("shadelab.shading.terms", "shadelab.shading.models", "shadelab.shading.term_kernel")
_F32 = "__single_f32"
_TWINS: dict = {}
_LOCK = threading.RLock()
_FINFO = np.finfo(np.float32)


def _as_single(value: float, where: str) -> np.float32:
    single_value = np.float32(value)
    if value != 0.0 and not (math.isinf(value) or math.isnan(value)) and (
            not np.isfinite(single_value) or abs(single_value) < _FINFO.tiny):
        raise ValueError(f"{where}: {value!r} is not a normal float32 number; name it and give its "
                         "float32 value in the module's FLOAT32 mapping")
    return single_value


class _Literals(ast.NodeTransformer):
    """Float literals and math.pi, e, inf, nan -> __single_f32(value)."""

    def __init__(self, where: str):
        self.where = where

    def _wrap(self, node, value):
        _as_single(value, f"{self.where}, line {getattr(node, 'lineno', '?')}")
        return ast.copy_location(ast.Call(ast.Name(_F32, ast.Load()), [ast.Constant(value)], []), node)

    def visit_Constant(self, node):
        if isinstance(node.value, float):
            return self._wrap(node, node.value)
        return node

    def visit_Attribute(self, node):
        if isinstance(node.value, ast.Name) and node.value.id == "math" and node.attr in ("pi", "e", "inf", "nan"):
            return self._wrap(node, getattr(math, node.attr))
        return self.generic_visit(node)


def _is_twinned(value) -> bool:
    """A lighting kernel: a dispatcher of the twinned modules (overload stubs such as
    models.specular stay: their overloads choose the twin by the arguments' type)."""
    return isinstance(value, CPUDispatcher) and value.py_func.__module__ in TWINNED_MODULES


def _single_globals(py_func) -> dict:
    """The namespace the twin's source runs in: the function's globals and closure cells,
    float constants as float32, twinned kernels as their twins."""
    module = sys.modules[py_func.__module__]
    overrides = getattr(module, "FLOAT32", {})
    own_twins = getattr(module, "SINGLE", {})
    names = dict(py_func.__globals__)
    if py_func.__closure__:
        names.update(zip(py_func.__code__.co_freevars, (c.cell_contents for c in py_func.__closure__)))
    out = dict(names)
    for name in py_func.__code__.co_names + py_func.__code__.co_freevars:
        value = names.get(name)
        if name in overrides:
            out[name] = np.float32(overrides[name])
        elif name in own_twins:  # a kernel whose float32 version the module writes itself
            out[name] = own_twins[name]
        elif isinstance(value, float):
            out[name] = _as_single(value, f"{py_func.__module__}.{name}")
        elif _is_twinned(value):
            out[name] = single(value)
    out[_F32] = np.float32
    return out


def _compile_twin(fn):
    disp = fn if isinstance(fn, CPUDispatcher) else None
    py_func = disp.py_func if disp else fn
    where = f"{py_func.__module__}.{py_func.__qualname__}"
    source = textwrap.dedent(inspect.getsource(py_func))
    tree = ast.parse(source)
    definition = tree.body[0]
    definition.decorator_list = []
    tree = ast.fix_missing_locations(_Literals(where).visit(tree))
    ast.increment_lineno(tree, py_func.__code__.co_firstlineno - 1)
    namespace = _single_globals(py_func)
    exec(compile(tree, py_func.__code__.co_filename, "exec"), namespace)
    twin = namespace[definition.name]
    twin.__module__ = py_func.__module__
    twin.__qualname__ = twin.__name__ = py_func.__name__ + "_float32"
    twin.__doc__ = py_func.__doc__
    if disp is None:  # a plain function (compiled where it is called, as the original is)
        return twin
    options = {k: v for k, v in disp.targetoptions.items() if k != "nopython"}
    twin_disp = njit(cache=not isinstance(disp._cache, NullCache), **options)(twin)
    if wrappers.keeps_python_wrapper(disp):  # as its original (jit/wrappers.py)
        wrappers.keep_python_wrapper(twin_disp)
    return twin_disp


def single(fn):
    """The float32 twin of the lighting kernel ``fn``, a numba dispatcher or a plain
    function (made once, then the same object)."""
    with _LOCK:
        twin = _TWINS.get(fn)
        if twin is None:
            twin = _TWINS[fn] = _compile_twin(fn)
        return twin


def is_single(numba_type) -> bool:
    """Whether a numba scalar or array type is float32 (for the overloads' choice)."""
    dtype = getattr(numba_type, "dtype", numba_type)
    return str(dtype) == "float32"


def made_twins() -> dict:
    """{kernel: its twin} for every twin made so far in this process."""
    with _LOCK:
        return dict(_TWINS)
