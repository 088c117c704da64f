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
read only after the parallel loop, whose end synchronises the threads.

``run_shared(kernel, items, *args)``: the same queue without numba's parallel loops. The
kernel is an ordinary ``nogil`` kernel that takes the queue as its first argument and
runs ``take`` until the items run out; ``run_shared`` calls it at once in the calling
thread and in ``numba.get_num_threads() - 1`` threads of a small persistent pool
(concurrent.futures), and returns when all have. Why: numba's parfor lowering (the
``parallel=True`` analysis passes, the gufunc it makes of the loop body, and the
threading layer's first start) cost about a third of a cold first frame's compile: in
fresh processes with an empty cache, shade_per_pixel compiled in 8.1 CPU s parallel and
5.6 serial, the raster 3.9 and 2.8, the set-up's assembly 5.9 and 3.0, the vertex stage
2.4 and 1.5 (loaded 2-core VM, one run each; docs/jit.md). A launch costs a pool hand-off
(tens of microseconds, like numba's own launch), and where there are fewer items than
threads the kernel just runs in the caller. The results do not depend on the threads:
each item is computed the same whichever thread takes it."""
from __future__ import annotations

import threading
from concurrent.futures import ThreadPoolExecutor

import numba
import numpy as np
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from ..jit.specialise import call_fast

__all__ = ["take", "new_queue", "run_shared"]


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


_POOL: ThreadPoolExecutor | None = None
_POOL_LOCK = threading.Lock()


def _pool(helpers: int) -> ThreadPoolExecutor:
    """The shared pool, with at least ``helpers`` threads (made again, larger, if a caller
    asks for more: numba.set_num_threads can raise the count up to NUMBA_NUM_THREADS)."""
    global _POOL
    with _POOL_LOCK:
        if _POOL is None or _POOL._max_workers < helpers:
            old, _POOL = _POOL, ThreadPoolExecutor(helpers, thread_name_prefix="shadelab-rows")
            if old is not None:
                old.shutdown(wait=False)
        return _POOL


def run_shared(kernel, items: int, *args) -> None:
    """kernel(queue, *args) in min(items, numba.get_num_threads()) threads at once, the
    calling thread one of them, all sharing one new queue: a serial ``nogil`` kernel that
    takes its ``items`` work items from the queue (``take``) until it is empty. Called
    through call_fast (no dispatch cost); returns when every thread has finished, raising
    what any of them raised."""
    queue = np.zeros(1, np.int64)
    threads = min(items, numba.get_num_threads())
    if threads <= 1:
        call_fast(kernel, queue, *args)
        return
    helpers = []
    try:
        pool = _pool(threads - 1)
        helpers = [pool.submit(call_fast, kernel, queue, *args) for _ in range(threads - 1)]
    except RuntimeError:  # the interpreter is exiting (no new futures): the caller does it all
        pass
    try:
        call_fast(kernel, queue, *args)
    finally:
        # A helper not started yet would only find the queue empty: it is cancelled rather
        # than waited for (its start needs the GIL, which the viewer's GUI thread may hold).
        for helper in helpers:
            if not helper.cancel():
                helper.result()
