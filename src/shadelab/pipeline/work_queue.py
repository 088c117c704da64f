"""Dynamic scheduling for the parallel passes: each thread takes the next item from a
shared counter (``take``) until the items run out, instead of the fixed share that
numba's prange gives it.

Why: under numba's OpenMP layer a prange loop is split into one contiguous share per
thread, decided before the loop starts, and the loop ends when the last share does. A
thread that loses its core for a while (the viewer's GUI thread painting, another
program, the host taking the virtual CPU) makes the whole pass wait for its share; with a
queue, the other thread takes over the items the slow one has not started, and the pass
waits at most for the one item in hand.

The pattern: ``for _ in prange(n)`` over the n items, each iteration taking items until
the queue is empty. The first iteration each thread runs does the work; its others find
the queue empty at once. So the kernel needs no thread count (numba.get_num_threads in a
kernel is a dynamic global, which keeps it out of the disk cache).

The counter is a one-element int64 array, advanced with an atomic add (LLVM's
``atomicrmw``; numba has no atomics on the CPU). No ordering is needed beyond the add's
own atomicity: each item index is handed out exactly once, and what the items write is
read only after the parallel loop, whose end synchronises the threads."""
from __future__ import annotations

import numpy as np
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

__all__ = ["take", "new_queue"]


@intrinsic
def _fetch_add(typingctx, counter):
    """counter[0] += 1, atomically; the value before the add."""
    if not (isinstance(counter, types.Array) and counter.dtype == types.int64 and counter.ndim == 1):
        return None

    def codegen(context, builder, signature, args):
        array_type = signature.args[0]
        array = context.make_array(array_type)(context, builder, args[0])
        at = cgutils.get_item_pointer(context, builder, array_type, array, [context.get_constant(types.intp, 0)])
        return builder.atomic_rmw("add", at, context.get_constant(types.int64, 1), "monotonic")

    return types.int64(counter), codegen


@njit(cache=True, error_model="numpy", inline="always")
def new_queue():
    """A queue whose first ``take`` gives 0."""
    return np.zeros(1, np.int64)


@njit(cache=True, error_model="numpy", inline="always")
def take(queue):
    """The next item index (0, 1, 2, ... over all threads together, each index once)."""
    return _fetch_add(queue)
