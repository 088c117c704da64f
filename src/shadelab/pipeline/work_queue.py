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

import inspect
import os
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import numba
import numpy as np
from numba import njit, prange, typeof, types
from numba.core import cgutils
from numba.core.caching import NullCache
from numba.core.compiler_lock import global_compiler_lock
from numba.extending import intrinsic

from ..jit.specialise import call_fingerprinted, fingerprint_of

__all__ = ["take", "new_queue", "run_shared", "compile_parallel", "pending_parallel", "launches", "use_parallel",
           "Launch", "LAUNCH_COUNTS"]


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


# The parallel twin of a serial kernel ``kernel(queue, *args)``: numba's parallel loop
# over min(items, NUMBA_NUM_THREADS) iterations, each running the kernel's own take-loop
# on one shared queue (the form the passes had before they became pool kernels: the first
# iteration a thread runs does the work, any others find the queue empty at once; numba's
# launch is the hand-off). The count is numba's largest thread count, a constant, not
# numba.get_num_threads() (2 us a question, each launch); nor the items themselves: an
# iteration of a twin that holds its kernel's body (INLINED_TWINS) first unpacks the
# bundles and makes its views, and Gouraud's 600 rows made that 600 times a frame. Made
# from this source, with this file as its file, so that numba caches it on disk like any
# kernel (stamped with every kernel source, jit/kernel_cache.py).
#
# For the kernels in INLINED_TWINS the kernel's body is inlined into the loop (an
# ``inline="always"`` copy of its Python function: numba's IR inlining), not called, so
# that the twin is the parfor the pass was before it became a pool kernel, and runs as
# fast. Called instead, their serial kernels' machine code ran the same work slower than
# the parfor body did (one thread, the same inputs in one process, minima of 30-300 calls,
# three rounds, **loaded** 2-core VM): Gouraud's rows at 800 x 600 / 512 segments
# 1.76-1.95 ms called, 1.39-1.50 inlined (the old parfor 1.31-1.55); the vertex stage of
# 2,048 vertices 51-55 us, 25-27 as a parfor. (Not understood: the parfor's gufunc gets
# its arrays as noalias arguments where numba finds no alias, but that flag alone made
# the serial vertex stage only 6% faster; docs/jit.md.) The others call their kernel: the
# per-pixel shading (shade_chunks_plain: 2.28-2.34 ms called, 2.25-2.32 inlined) and the
# raster (1.54-1.66 called, 1.59-1.72 inlined) ran no faster inlined, and an inlined twin
# compiles 1.2-2.4 times as long (launch_costs.py; the twins are compiled after the first
# frame, by compile_parallel, never by a frame). Unmeasured kernels call theirs.
INLINED_TWINS = frozenset({"shadelab.pipeline.vertex_stage._vertex_stage",
                           "shadelab.pipeline.shade_pass.shade_interpolated_rows"})
_TWIN_SOURCE = """
def {name}(iterations, {args}):
    queue = new_queue()
    for _ in prange(iterations):
        kernel(queue, {args})
"""
_MOST_THREADS = max(1, int(numba.config.NUMBA_NUM_THREADS))  # numba.set_num_threads goes no higher
_TWINS: dict = {}  # serial kernel -> its parallel twin (a numba dispatcher, compiled only by compile_parallel)
_TWINS_LOCK = threading.Lock()


def _inlined(kernel) -> bool:
    """Whether the kernel's twin holds its body (INLINED_TWINS) rather than calling it."""
    py_func = getattr(kernel, "py_func", None)
    return py_func is not None and f"{py_func.__module__}.{py_func.__name__}" in INLINED_TWINS


def _twin(kernel):
    with _TWINS_LOCK:
        twin = _TWINS.get(kernel)
        if twin is None:
            names = list(inspect.signature(kernel.py_func).parameters)[1:]
            name = f"{kernel.py_func.__module__.rsplit('.', 1)[-1]}__{kernel.py_func.__name__}__parallel"
            options = dict(kernel.targetoptions)
            for option in ("parallel", "nopython", "boundscheck", "inline"):
                options.pop(option, None)
            options["nogil"] = True
            body = njit(inline="always", **options)(kernel.py_func) if _inlined(kernel) else kernel
            namespace = {"kernel": body, "new_queue": new_queue, "prange": prange}
            exec(compile(_TWIN_SOURCE.format(name=name, args=", ".join(names)), __file__, "exec"), namespace)
            function = namespace[name]
            function.__module__ = __name__
            # A twin is cached on disk where its kernel is (a test's kernel of its own is not).
            cache = not isinstance(kernel._cache, NullCache)
            twin = _TWINS[kernel] = njit(parallel=True, cache=cache, **options)(function)
        return twin


class Launch:
    """How run_shared launches one kernel for one argument fingerprint: ``parallel`` the
    twin's compiled entry point (numba's threads) or None (the pool); ``arg_types`` the
    numba types of the arguments after the queue, for compile_parallel; ``serial`` the
    serial kernel's fingerprint with the queue first (for call_fingerprinted); ``one``
    the smallest number of items the twin launches (1 where the twin holds the kernel's
    faster body, INLINED_TWINS; else 2: one item is the caller's, with no launch)."""

    __slots__ = ("kernel", "arg_types", "parallel", "no_twin", "serial", "one")

    def __init__(self, kernel, arg_types, parallel, serial=()):
        self.kernel, self.arg_types, self.parallel, self.serial = kernel, arg_types, parallel, serial
        self.one = 1 if _inlined(kernel) else 2
        self.no_twin = False  # numba cannot make a parallel loop of these arguments: the pool always

    @property
    def signature(self) -> tuple:
        return (types.int64,) + self.arg_types


_LAUNCHES: dict = {}  # (kernel, fingerprint) -> Launch
_QUEUE_FINGERPRINT = fingerprint_of((np.zeros(1, np.int64),))


def _loaded(twin, signature):
    """The twin's entry point for ``signature`` if it is compiled in this process or in the
    disk cache (then loaded, as numba's own dispatcher loads it), never compiling; None if
    neither; False if the compiler lock is held by another thread (a compile under way:
    ask again at the next launch rather than wait for it)."""
    existing = twin.overloads.get(signature)
    if existing is not None:
        return existing.entry_point
    lock = getattr(global_compiler_lock, "_lock", None)  # numba's private RLock
    if isinstance(twin._cache, NullCache) or lock is None:
        return None
    if not lock.acquire(blocking=False):
        return False
    try:
        existing = twin.overloads.get(signature)
        if existing is not None:
            return existing.entry_point
        cres = twin._cache.load_overload(signature, twin.targetctx)  # reads the index; compiles nothing
        if cres is None:
            return None
        twin.targetctx.insert_user_function(cres.entry_point, cres.fndesc, [cres.library])
        twin.add_overload(cres)
        return cres.entry_point
    except Exception:  # numba's private API moved: the pool, which is always right
        return None
    finally:
        lock.release()


def _launch(kernel, fingerprint, args) -> Launch:
    key = (kernel, fingerprint)
    launch = _LAUNCHES.get(key)
    if launch is not None:
        return launch
    arg_types = tuple(typeof(a) for a in args)
    entry = _loaded(_twin(kernel), (types.int64,) + arg_types) if hasattr(kernel, "py_func") else None
    launch = Launch(kernel, arg_types, entry or None, _QUEUE_FINGERPRINT + fingerprint)
    if entry is not False:  # decided; a busy compiler lock is asked again next time
        _LAUNCHES[key] = launch
    return launch


def launches() -> list[Launch]:
    """Every kernel and argument types run_shared has launched in this process."""
    return list(_LAUNCHES.values())


def pending_parallel() -> list[Launch]:
    """The launches of this process that have no parallel twin yet (compile_parallel's work)."""
    return [launch for launch in list(_LAUNCHES.values())
            if launch.parallel is None and not launch.no_twin and hasattr(launch.kernel, "py_func")]


def compile_parallel(pending: list[Launch] | None = None) -> int:
    """Compile (or load from the disk cache) the parallel twin of each launch in
    ``pending`` (default: every kernel and argument types run_shared has launched in this
    process without one), and launch them with it from now on; the number made. For the
    background warm-up's last step and the benchmarks' warm-up: never called by a frame,
    so that a cold first frame compiles no parallel kernel."""
    made = 0
    for launch in pending_parallel() if pending is None else pending:
        if launch.parallel is None and not launch.no_twin:
            try:
                launch.parallel = _twin(launch.kernel).compile(launch.signature)
            except TypeError:
                # numba's parallel loop takes tuples of arrays, not a tuple inside one: a
                # launch whose arguments hold one keeps the pool. (None does today: the
                # torus hull's normal field travels as plain arrays for this reason,
                # pipeline/normal_field.py.)
                launch.no_twin = True
                continue
            made += 1
    return made


# "auto": the twins where compiled, unless the machine is oversubscribed (below); True:
# the twins where compiled; False: the pool always.
_USE_PARALLEL: bool | str = "auto"
# On a machine busy with other work the twins lose badly: OpenMP's end-of-loop barrier
# makes the caller wait until every thread has run its (often empty) iteration, and a
# thread that has no core waits for a time slice; the pool cancels a helper that has not
# started, so it never waits for one. Measured on the 2-core VM at load 11-13
# (bench_versions.py, main's pool against the twins): the twins' frames took 2.8-6.7
# times the pool's; idle, the twins' launch is 4 us against the pool's 40 (docs/jit.md).
# So "auto" takes the pool while the 1-minute load average exceeds BUSY_LOAD per core
# (this process alone, all its threads running, stays under it on 2 cores or more), asked
# at most once a second.
BUSY_LOAD = 1.5
_load = {"next": 0.0, "busy": False}
_now, _load_average = time.monotonic, os.getloadavg


def _busy() -> bool:
    now = _now()
    if now >= _load["next"]:
        _load["next"] = now + 1.0
        try:
            _load["busy"] = _load_average()[0] > BUSY_LOAD * (os.cpu_count() or 1)
        except OSError:  # no load average here: assume an idle machine
            _load["busy"] = False
    return _load["busy"]


def use_parallel(enabled: bool | str) -> bool | str:
    """Launch by the parallel twins where they are compiled ("auto", the default: unless
    the machine is busy, BUSY_LOAD; True: whatever the load) or by the pool always
    (False: for comparing the two; the images are the same); the setting before."""
    global _USE_PARALLEL
    if enabled not in (True, False, "auto"):
        raise ValueError(f"use_parallel: {enabled!r} is not True, False or 'auto'")
    before, _USE_PARALLEL = _USE_PARALLEL, enabled
    return before


# How many launches went which way in this process (for the benchmarks to say which way
# their frames ran; counted without a lock, so approximate when two threads launch at once).
LAUNCH_COUNTS = {"parallel": 0, "pool": 0, "caller": 0}


def _call_queue(kernel, fingerprint, queue, args):
    call_fingerprinted(kernel, fingerprint, queue, *args)


def run_shared(kernel, items: int, *args) -> None:
    """kernel(queue, *args) in up to min(items, numba.get_num_threads()) threads at once, all
    sharing one new queue: a serial ``nogil`` kernel that takes its ``items`` work items
    from the queue (``take``) until it is empty; returns when every thread has finished,
    raising what any of them raised.

    Launched by the kernel's parallel twin (numba's threads, a launch of a few
    microseconds) where one is compiled for these argument types in this process or in the
    disk cache (compile_parallel made it) and the machine is not busy (use_parallel), else
    by the calling thread and a small thread pool (tens of microseconds a launch, but
    nothing more to compile), where one item, or one thread, is done by the caller alone.
    Where the twin holds the kernel's body (INLINED_TWINS), even one item or one thread is
    the twin's: its code is the faster, by more than its launch costs (the vertex stage of
    2,048 vertices: 25 us the twin's body, 52 the serial kernel's, one thread, **loaded**
    VM). The results do not depend on which: each item is computed the same whichever
    thread takes it."""
    fingerprint = fingerprint_of(args)
    launch = _LAUNCHES.get((kernel, fingerprint)) or _launch(kernel, fingerprint, args)
    if (launch.parallel is not None and items >= launch.one and _USE_PARALLEL
            and (_USE_PARALLEL is True or not _busy())):
        LAUNCH_COUNTS["parallel"] += 1
        launch.parallel(min(max(items, 1), _MOST_THREADS), *args)  # at least once, as below; _TWIN_SOURCE
        return
    threads = min(items, numba.get_num_threads()) if items > 1 else 1
    queue = np.zeros(1, np.int64)
    if threads <= 1:
        LAUNCH_COUNTS["caller"] += 1
        call_fingerprinted(kernel, launch.serial, queue, *args)
        return
    LAUNCH_COUNTS["pool"] += 1
    helpers = []
    try:
        pool = _pool(threads - 1)
        helpers = [pool.submit(_call_queue, kernel, launch.serial, queue, args) for _ in range(threads - 1)]
    except RuntimeError:  # the interpreter is exiting (no new futures): the caller does it all
        pass
    try:
        call_fingerprinted(kernel, launch.serial, queue, *args)
    finally:
        # A helper not started yet would only find the queue empty: it is cancelled rather
        # than waited for (its start needs the GIL, which the viewer's GUI thread may hold).
        for helper in helpers:
            if not helper.cancel():
                helper.result()
