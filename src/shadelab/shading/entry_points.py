"""The float32 row kernels as C entry points, one per kernel key, for passes compiled once.

A pass that called a keyed row kernel directly (``shade_samples_single(key, ...)``) was
itself specialised on the literal key, and numba optimises each specialisation with the
row kernel inlined: on the 2-core VM a new key cost about 7.5 s for the per-pixel pass
and 5 s for the float buffers' read-back, against 2-3.5 s for its row kernel alone. A
user's first Cook-Torrance option change, or each key the test suite draws, paid that.

Here each key's float32 row kernel (``shade_samples``' twin) and term kernel
(``shade_terms``' twin) is compiled on its own, as a numba ``cfunc`` cached on disk like
any kernel, and a pass takes its address (``lit_entry(key)``, ``terms_entry(key)``) as
a plain integer and calls it through ``call_rows``: the pass is compiled once for every
key, and the row kernel is still specialised on its key (only its terms, no branch on
the choice). One indirect call a row: 800 x 600 frames at 64 and 512 segments took the
same time either way (at 4096 segments about 6% more, not understood; README).

Every entry point views its arrays as (rows, width) float32, C order, with ``width``
the normals' second dimension: the passes give it their scratch rows, all of one width.
"""
from __future__ import annotations

import threading

from llvmlite import ir
from numba import carray, cfunc, types
from numba.core import cgutils
from numba.extending import intrinsic

from .models import KERNEL_KEYS, N_PARAMS, shade_samples
from .single import single
from .term_kernel import N_TERM_ROWS, shade_terms

__all__ = ["lit_entry", "terms_entry", "call_rows", "made_entries"]

_F32_AT = types.CPointer(types.float32)
# (params, count, normals, points, out, width): out is (rows, width), rows by kind.
_SIGNATURE = types.void(_F32_AT, types.int64, _F32_AT, _F32_AT, _F32_AT, types.int64)

# The entry point's source, with its key as a literal in the call (numba types a constant
# as a literal, which the keyed kernel's ``literally`` asks for). Compiled with this file
# as its file, so that numba caches it here, stamped with the package (kernel_cache.py).
_SOURCE = '''
def {name}(params_at, count, normals_at, points_at, out_at, width):
    kernel({key!r}, carray(params_at, (N_PARAMS,)), count, carray(normals_at, (3, width)),
           carray(points_at, (3, width)), carray(out_at, (ROWS, width)))
'''
_KINDS = {"lit": (single(shade_samples), 3), "terms": (single(shade_terms), N_TERM_ROWS)}
_MADE: dict = {}  # (kind, key) -> CFunc
_LOCK = threading.Lock()


def _entry(kind: str, key: str):
    with _LOCK:
        made = _MADE.get((kind, key))
        if made is None:
            if key not in KERNEL_KEYS:  # it becomes source and a name below
                raise ValueError(f"kernel key {key!r}: not one of shading.models.KERNEL_KEYS")
            kernel, rows = _KINDS[kind]
            name = f"{kind}_entry__" + key.replace("/", "__")
            namespace = {"kernel": kernel, "carray": carray, "N_PARAMS": N_PARAMS, "ROWS": rows}
            exec(compile(_SOURCE.format(name=name, key=key), __file__, "exec"), namespace)
            function = namespace[name]
            function.__module__ = __name__
            # Compiled (or loaded from the disk cache) here, once per key and process.
            made = _MADE[kind, key] = cfunc(_SIGNATURE, cache=True, nogil=True, error_model="numpy")(function)
        return made


def lit_entry(key: str) -> int:
    """The address of the float32 row kernel of ``key`` (shading.models.KERNEL_KEYS):
    (3, width) lit colours, before the tone map, from (3, width) normals and points."""
    return _entry("lit", key).address


def terms_entry(key: str) -> int:
    """The address of the float32 term kernel of ``key``: (N_TERM_ROWS, width) terms
    (term_kernel.TERM_ROWS) from (3, width) normals and points."""
    return _entry("terms", key).address


def made_entries() -> dict:
    """{(kind, key): numba CFunc} for every entry point made in this process."""
    with _LOCK:
        return dict(_MADE)


def _is_rows(t, ndim) -> bool:
    return isinstance(t, types.Array) and t.dtype == types.float32 and t.ndim == ndim and t.layout == "C"


@intrinsic
def call_rows(typingctx, entry, params, count, normals, points, out):
    """entry(params, count, normals, points, out) for ``entry`` an address from
    ``lit_entry`` or ``terms_entry`` (numba code only): params the float32 parameter
    block, normals, points and out float32 C-order (rows, width) arrays of one width."""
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
