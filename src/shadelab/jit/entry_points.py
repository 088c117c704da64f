"""Row kernels as C entry points, so that a pass compiled once can call any of them.

A pass that called a keyed row kernel directly (``shade_samples_single(key, ...)``) was
itself specialised on the literal key, and numba optimises each specialisation with the
row kernel inlined: on the 2-core VM a new key cost about 7.5 s for the per-pixel pass
and 5 s for the float buffers' read-back, against 2-3.5 s for its row kernel alone. A
user's first Cook-Torrance option change, or each key the test suite draws, paid that.

``entry_point(kernel, rows, key, n_params)`` compiles ``kernel(key, params, count,
normals, points, out)`` for one literal key as a numba ``cfunc``, cached on disk like
any kernel (its source is made here with the key as a literal in the call, which the
keyed kernel's ``literally`` asks for), and a pass takes its address as a plain integer
and calls it through ``call_rows``: the pass is compiled once for every key, and the row
kernel is still specialised on its key. One indirect call a row: 800 x 600 frames at 64
and 512 segments took the same time either way (at 4096 segments about 6% more).

Every entry point views its arrays as (rows, width) float32, C order, with ``width``
the normals' second dimension: the passes give it their scratch rows, all of one width.
"""
from __future__ import annotations

import threading

from llvmlite import ir
from numba import carray, cfunc, types
from numba.core import cgutils
from numba.extending import intrinsic

from . import companion

__all__ = ["entry_point", "entry_name", "call_rows", "made_entries", "SIGNATURE"]

_F32_AT = types.CPointer(types.float32)
# (params, count, normals, points, out, width): out is (rows, width).
SIGNATURE = types.void(_F32_AT, types.int64, _F32_AT, _F32_AT, _F32_AT, types.int64)

# Compiled with this file as its file, so that numba caches it here, stamped with the
# package (kernel_cache.py).
_SOURCE = '''
def {name}(params_at, count, normals_at, points_at, out_at, width):
    kernel({key!r}, carray(params_at, (N_PARAMS,)), count, carray(normals_at, (3, width)),
           carray(points_at, (3, width)), carray(out_at, (ROWS, width)))
'''
_MADE: dict = {}  # (name, key) -> CFunc
_LOCK = threading.Lock()


def entry_name(name: str, key: str) -> str:
    """How jit/companion.py names the entry point of (name, key)."""
    return f"entry {name} {key}"


def entry_point(name: str, kernel, rows: int, key: str, n_params: int):
    """The cfunc calling ``kernel`` (a keyed float32 row kernel writing ``rows`` rows) with
    the literal ``key``; made once per (name, key) and process, loaded from the disk cache
    when it is there (after the companion process, if it is compiling it: companion.py).
    ``key`` must be one the caller has checked (it becomes source)."""
    if (name, key) not in _MADE:
        companion.wait_for(entry_name(name, key))
    with _LOCK:
        made = _MADE.get((name, key))
        if made is None:
            function_name = f"{name}_entry__" + key.replace("/", "__")
            namespace = {"kernel": kernel, "carray": carray, "N_PARAMS": n_params, "ROWS": rows}
            exec(compile(_SOURCE.format(name=function_name, key=key), __file__, "exec"), namespace)
            function = namespace[function_name]
            function.__module__ = __name__
            made = _MADE[name, key] = cfunc(SIGNATURE, cache=True, nogil=True, error_model="numpy")(function)
        return made


def made_entries() -> dict:
    """{(name, key): numba CFunc} for every entry point made in this process."""
    with _LOCK:
        return dict(_MADE)


def _is_rows(t, ndim) -> bool:
    return isinstance(t, types.Array) and t.dtype == types.float32 and t.ndim == ndim and t.layout == "C"


@intrinsic
def call_rows(typingctx, entry, params, count, normals, points, out):
    """entry(params, count, normals, points, out) for ``entry`` an entry point's address
    (numba code only): params the float32 parameter block, normals, points and out
    float32 C-order (rows, width) arrays of one width."""
    if not (isinstance(entry, types.Integer) and isinstance(count, types.Integer) and _is_rows(params, 1)
            and all(_is_rows(a, 2) for a in (normals, points, out))):
        return None
    signature = types.void(entry, params, count, normals, points, out)

    def codegen(context, builder, sig, args):
        at = ir.PointerType(ir.FloatType())
        entry_v, params_v, count_v, normals_v, points_v, out_v = args

        def data(index, value):
            return builder.bitcast(context.make_array(sig.args[index])(context, builder, value).data, at)

        normals_array = context.make_array(sig.args[3])(context, builder, normals_v)
        width = cgutils.unpack_tuple(builder, normals_array.shape)[1]
        i64 = ir.IntType(64)
        function_type = ir.FunctionType(ir.VoidType(), [at, i64, at, at, at, i64])
        function = builder.inttoptr(context.cast(builder, entry_v, sig.args[0], types.int64),
                                    function_type.as_pointer())
        builder.call(function, [data(1, params_v), context.cast(builder, count_v, sig.args[2], types.int64),
                                data(3, normals_v), data(4, points_v), data(5, out_v), width])
        return context.get_dummy_value()

    return signature, codegen
