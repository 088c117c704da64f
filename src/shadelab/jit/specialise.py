"""Calling numba kernels from Python without numba's per-call dispatch cost.

numba's dispatcher types every argument on every call. For arrays and scalars it does so
in C, but for a tuple (our bundles: VisBuffer, Triangles, Surface, Target, ...) it falls
back to Python and builds numba types field by field: about 0.1 ms a bundle, 0.5 ms a
frame, a tenth of a small frame's time. And a kernel that calls ``numba.literally(key)``
is compiled once per key, but numba reaches that specialisation from Python through a
failed typing attempt on every call (about 0.1 s).

``call_fast`` and ``call_keyed`` find the compiled specialisation once per kernel and
argument *fingerprint* (for arrays: dtype, dimensions, layout, writeability, alignment,
what numba's array type holds) and call its compiled entry point directly after that."""
from __future__ import annotations

import threading

import numpy as np
from numba import typeof, types

from . import companion

__all__ = ["call_fast", "call_keyed", "call_fingerprinted", "fingerprint_of", "specialisations_used"]

_ENTRIES: dict = {}  # (kernel, fingerprint) -> (compiled entry point, numba argument types)
_LOCK = threading.Lock()


# numpy's flag bits that numba's array type depends on (C and F contiguity, which make
# its layout, alignment, writeability): one integer read, not four attribute reads.
_FLAG_BITS = 0x0001 | 0x0002 | 0x0100 | 0x0400  # NPY_ARRAY_C_CONTIGUOUS, F_CONTIGUOUS, ALIGNED, WRITEABLE
_NDARRAY = np.ndarray


def _fingerprint(value):
    """What numba's type of ``value`` depends on, cheaply (a hashable tuple).

    Called about 80 times a frame (every argument of every kernel call, bundles field by
    field): the exact-type tests first, and map rather than a generator, took a frame's
    argument lists' fingerprints from 38.5 to 22.8 us (16 arguments, two of them bundles of
    four; **loaded** 2-core VM, timeit)."""
    kind = type(value)
    if kind is _NDARRAY:
        return value.dtype, value.ndim, value.flags.num & _FLAG_BITS
    if kind is float or kind is bool:
        return kind
    if isinstance(value, tuple):
        return (kind, *map(_fingerprint, value))
    if isinstance(value, np.ndarray):  # a subclass
        return value.dtype, value.ndim, value.flags.num & _FLAG_BITS
    if isinstance(value, int) and not isinstance(value, bool) and not -2 ** 63 <= value < 2 ** 63:
        return int, "wide"  # typed uint64 or refused: not cached below
    return kind


def fingerprint_of(args) -> tuple:
    """The fingerprint call_fast keys ``args`` by (for a caller that keys its own choice by
    it too, work_queue.run_shared, and then calls ``call_fingerprinted``)."""
    return tuple(map(_fingerprint, args))


def _call(kernel, key_at, args, fingerprint=None):
    if not hasattr(kernel, "overloads"):  # not a numba dispatcher (NUMBA_DISABLE_JIT, a wrapper)
        return kernel(*args)
    if fingerprint is None:
        fingerprint = tuple(a if i == key_at else _fingerprint(a) for i, a in enumerate(args))
    found = _ENTRIES.get((kernel, fingerprint))
    if found is not None:
        return found[0](*args)
    if companion.claimed():  # a kernel the companion process compiles is loaded, not compiled twice
        companion.wait_for(companion.kernel_name(kernel))
    with _LOCK:  # the first call compiles (or loads) the specialisation
        arg_types = tuple(types.literal(a) if i == key_at else typeof(a) for i, a in enumerate(args))
        if key_at >= 0:
            # The literal key's specialisation, asked for by its types: called with a plain
            # str, numba first types the kernel with the key as any str, is stopped by its
            # ``literally`` and starts again (0.1-0.2 s a kernel and key; about 15 s over
            # the test suite's keys).
            kernel.compile(arg_types)
            compiled = kernel.overloads[arg_types]
            _ENTRIES[kernel, fingerprint] = (compiled.entry_point, arg_types)
            return compiled.entry_point(*args)
        result = kernel(*args)
        for sig, compiled in kernel.overloads.items():
            if tuple(sig) == arg_types:  # else (numba converted an argument): not cached, still correct
                _ENTRIES[kernel, fingerprint] = (compiled.entry_point, arg_types)
    return result


def call_fast(kernel, *args):
    """kernel(*args), for a numba kernel called once or more a frame."""
    return _call(kernel, -1, args)


def call_fingerprinted(kernel, fingerprint: tuple, *args):
    """call_fast(kernel, *args) where ``fingerprint`` is fingerprint_of(args), already made."""
    return _call(kernel, -1, args, fingerprint)


def call_keyed(kernel, key_at: int, *args):
    """kernel(*args), where args[key_at] is the literal key (a str)."""
    return _call(kernel, key_at, args)


def specialisations_used(kernel) -> list[tuple]:
    """The numba argument types of each specialisation of ``kernel`` called through here."""
    return [arg_types for (k, _), (_, arg_types) in list(_ENTRIES.items()) if k is kernel]
