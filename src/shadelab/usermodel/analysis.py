"""The plots' kernels for a user model: analysis/'s own kernels with the renderer's S
(analysis.factor._s) replaced by the model file's (compiled.py's ``s_frame``, guarded as
the row kernels guard S), so a lobe or an albedo of a model file runs the very
quadrature of the built-in models.

Each kernel that calls ``_s``, directly or through other kernels, is made again from its
own Python function with that one global replaced by ``_s_through`` (numba.njit over a
copy of the function with new globals), which calls the model's S through the address of
a C function (``CompiledModel.s_cfunc``: s_frame of the block's address) carried in the
block's first element. So the copies are the same for every model file: compiled once,
and cached on disk with shadelab's code (disk_cache.py, under a key of their own), while a
new model text compiles only its S's C function (a few tenths of a CPU-s). Made for each
text, with its S inlined, the albedo's quadrature took 2-3.6 CPU-s for every edit of a
file, before its plots could change. The call through the address costs the quadrature
no inlining of S; the numbers are the same (the same S, the same quadrature)."""
from __future__ import annotations

import math
import threading
import types as pytypes

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core.registry import CPUDispatcher
from numba.extending import intrinsic

from . import disk_cache
from ..shading.models import N_PARAMS
from .compiled import _module_dict
from .model_file import UserModelError
from .shader import compiled_for, user_params

__all__ = ["user_kernel", "user_lobe_width", "analysis_params"]

_MADE: dict = {}  # kernel -> its copy calling _s_through
_MEMO: dict = {}  # _rebound's memo (the copies and namespaces made)
_LOCK = threading.Lock()
# The copies' cache key (disk_cache.register): no model file's, the same for every model.
_THROUGH = "0" * 16 + "-plots-through-an-address"


@intrinsic
def _call_s(typingctx, address, block, lx, ly, lz, vx, vy, vz):
    """The C function at ``address`` (compiled.S_SIGNATURE) called with the address of
    ``block``'s data and the six direction components."""
    signature = types.float64(types.int64, block, *(types.float64,) * 6)

    def codegen(context, builder, sig, args):
        double = ir.DoubleType()
        function = builder.inttoptr(args[0], ir.FunctionType(double, [double.as_pointer()] + [double] * 6).as_pointer())
        data = context.make_array(sig.args[1])(context, builder, args[1]).data
        return builder.call(function, [data, *args[2:]])

    return signature, codegen


@njit(error_model="numpy")
def _s_through(params, lx, ly, lz, vx, vy, vz):
    """_s of a model file: params[0] holds the address of its S's C function (a user
    address, below 2^53, exact as a float64), params[1:] its block."""
    return _call_s(np.int64(params[0]), params[1:], lx, ly, lz, vx, vy, vz)
_NO_LIGHT = {"position": (0.0, 0.0, 1.0), "ambient": (0.0,) * 3, "diffuse": (0.0,) * 3, "specular": (1.0,) * 3}


def analysis_params(material) -> np.ndarray:
    """The block the plots pass to S (factor.material_params' twin for a model file)."""
    return user_params(material, compiled_for(material), _NO_LIGHT, (0.0, 0.0, 1.0))


def _calls(dispatcher, target, seen=None) -> bool:
    """Whether ``dispatcher``'s function names ``target`` among its globals, or calls a
    kernel that does."""
    seen = set() if seen is None else seen
    if id(dispatcher) in seen:
        return False
    seen.add(id(dispatcher))
    g = dispatcher.py_func.__globals__
    for name in dispatcher.py_func.__code__.co_names:
        value = g.get(name)
        if value is target or (isinstance(value, CPUDispatcher) and _calls(value, target, seen)):
            return True
    return False


def _rebound(dispatcher, target, replacement, memo: dict, digest: str):
    """``dispatcher`` made again with ``target`` replaced by ``replacement`` wherever it,
    or a kernel it calls, names it. The copies of one module's functions share one
    namespace, a module (``<prefix><digest>_an_<module>``, ``digest`` the key's: here
    _THROUGH, no model file's) that numba finds by name when it loads them from their
    cache folder: the replacement of a name is the same for every function that names it."""
    if dispatcher in memo:
        return memo[dispatcher]
    f = dispatcher.py_func
    module = f"{disk_cache.MODULE_PREFIX}{digest[:16]}_an_{f.__module__.replace('.', '_')}"
    g = memo.get(module)
    if g is None:
        disk_cache.register(module, digest)
        g = memo[module] = _module_dict(module, dict(f.__globals__))
        g["__name__"] = module
    for name in f.__code__.co_names:
        value = f.__globals__.get(name)
        if value is target:
            g[name] = replacement
        elif isinstance(value, CPUDispatcher) and _calls(value, target):
            g[name] = _rebound(value, target, replacement, memo, digest)
    copy = pytypes.FunctionType(f.__code__, g, f.__name__, f.__defaults__, f.__closure__)
    copy.__qualname__, copy.__doc__ = f.__qualname__ + "_user", f.__doc__
    copy.__module__ = module  # the disk cache's locator keys it by ``digest``
    options = {k: v for k, v in dispatcher.targetoptions.items() if k not in ("nopython", "cache")}
    memo[dispatcher] = njit(cache=True, **options)(copy)
    return memo[dispatcher]


def user_kernel(kernel, material):
    """``kernel`` (an analysis kernel calling factor._s, its first argument the block)
    with the material's model file's S in place of the renderer's built-in one: a
    function of the same arguments."""
    from ..analysis.factor import _s

    made = compiled_for(material)
    address = made.s_cfunc.address
    if not 0 < address < 1 << 53:  # carried as a float64: exact below 2^53 (user addresses are below 2^48)
        raise RuntimeError(f"the model file's S lies at {address:#x}, which a float64 cannot carry exactly")
    address = float(address)
    n_block = N_PARAMS + len(made.source.model.parameters)
    with _LOCK:
        through = _MADE.get(kernel)
        if through is None:
            through = _MADE[kernel] = _rebound(kernel, _s, _s_through, _MEMO, _THROUGH)

    def run(params, *args):
        # The caller made the block from its own read of the file: edited in between, the
        # file's S could read past it (it reads its parameters unchecked, by index).
        if len(params) != n_block:
            raise UserModelError(str(made.source.model.path), made.source.lines["S"],
                                 "the file changed while its plots were computed; they are computed again "
                                 "when it is next read")
        return through(np.concatenate(([address], np.asarray(params, np.float64))), *args)
    return run


def user_lobe_width(material) -> float:
    """The lobe's angular width about h = n (radians), where the albedo's quadrature is
    graded (analysis.albedo.lobe_width's job; a model file says nothing of it): the angle
    of h from the normal, seen along the normal and lit at twice that angle, at which S
    falls to exp(-1/2) of its value at h = n, as 1 / sqrt(b) does for (n.h)^b (for large
    b). Between 1e-3 and 1 rad; 1 where S does not fall (a flat or rising S)."""
    s = compiled_for(material).kernels64["s_frame"]
    params = analysis_params(material)
    theta = np.geomspace(1e-3, 0.25 * math.pi, 400)
    values = np.array([s(params, math.sin(2 * t), 0.0, math.cos(2 * t), 0.0, 0.0, 1.0) for t in theta])
    peak = values[0]
    if not peak > 0.0:
        return 1.0
    below = np.flatnonzero(values < peak * math.exp(-0.5))
    return float(theta[below[0]]) if below.size else 1.0
