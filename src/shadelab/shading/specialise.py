"""Calling a kernel specialised on a literal key, without numba's per-call dispatch cost.

A kernel that calls ``numba.literally(key)`` is compiled once per key (and cached on disk
like any other), but numba reaches that specialisation from Python through a failed
typing attempt on every call (about 0.1 s). ``call_keyed`` finds the specialisation once
per key and argument types and calls its compiled entry point directly after that."""
from __future__ import annotations

import threading

from numba import typeof, types

__all__ = ["call_keyed"]

_ENTRIES: dict = {}
_LOCK = threading.Lock()


def call_keyed(kernel, key_at: int, *args):
    """kernel(*args), where args[key_at] is the literal key (a str)."""
    arg_types = tuple(types.literal(a) if i == key_at else typeof(a) for i, a in enumerate(args))
    entry = _ENTRIES.get((kernel, arg_types))
    if entry is not None:
        return entry(*args)
    with _LOCK:  # the first call compiles (or loads) the specialisation
        result = kernel(*args)
        for sig, compiled in kernel.overloads.items():
            if tuple(sig) == arg_types:
                _ENTRIES[kernel, arg_types] = compiled.entry_point
    return result
