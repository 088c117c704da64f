"""What a pass's launch costs (pipeline/work_queue.py): the pool, the parallel twin, the
caller alone; and what the twins cost to compile for a lab session's frames.

    .venv/bin/python benchmarks/launch_costs.py [--calls 2000] [--rounds 7] [--no-compile]

Hand-off: one trivial take-loop kernel over 64 items (the lead's /tmp/handoff.py of
2026-12-24), with about no work and with about 60 us of work a call, launched each way in
blocks of ``--calls`` calls; per call, the best and the median block. Compile: the
twins of the launches that tiny frames of a lab session make (per-pixel, Gouraud, edges,
the light marker, 2 x 2 samples), compiled without the disk cache, CPU seconds of the
compiling thread each. Prints a table; docs/jit.md quotes it.
"""
from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import numba
import numpy as np
from numba import njit
from numba.core.caching import NullCache

from shadelab import Renderer, Scene
from shadelab.pipeline import work_queue
from shadelab.pipeline.work_queue import compile_parallel, run_shared, take, use_parallel


@njit(nogil=True)
def _items(queue, out):
    n = out.shape[0]
    i = take(queue)
    while i < 64:
        s = 0.0
        for j in range(n):
            s += out[j] * 1.0000001
        out[i % n] = s
        i = take(queue)


def _per_call(f, calls: int, rounds: int) -> tuple[float, float]:
    blocks = []
    for _ in range(rounds):
        start = time.perf_counter()
        for _ in range(calls):
            f()
        blocks.append((time.perf_counter() - start) / calls * 1e6)
    return min(blocks), statistics.median(blocks)


def hand_offs(calls: int, rounds: int) -> None:
    print("| work a call | pool µs | parallel twin µs | caller alone µs |")
    print("|---|---|---|---|")
    for n in (10, 1000):  # about nothing, about 60 us of work on the 2-core VM
        out = np.ones(n)
        run_shared(_items, 64, out)
        launch = next(la for la in work_queue.launches() if la.kernel is _items)
        compile_parallel([launch])
        use_parallel(False)
        pool = _per_call(lambda: run_shared(_items, 64, out), calls, rounds)
        use_parallel(True)
        twin = _per_call(lambda: run_shared(_items, 64, out), calls, rounds)
        use_parallel(False)  # one item: the caller alone only without the twin (with it, the twin's)
        alone = _per_call(lambda: run_shared(_items, 1, out), calls, rounds)
        cells = " | ".join(f"{best:.1f} (median {median:.1f})" for best, median in (pool, twin, alone))
        print(f"| {n} multiply-adds x 64 | {cells} |", flush=True)


def twin_compiles() -> None:
    real = work_queue._twin

    def uncached(kernel):  # compiled here, not loaded from the disk cache
        twin = real(kernel)
        twin._cache = NullCache()
        return twin

    work_queue._twin = uncached
    renderer = Renderer()
    base = Scene.default().updated({"render.width": 64, "render.height": 48})
    for changes in ({}, {"render.shading": "gouraud"}, {"render.mode": "shaded_edges"}, {"render.ssaa": 2}):
        renderer.render(base.updated(changes), light_marker=True)
    print("\n| twin of | CPU s |")
    print("|---|---|")
    total = 0.0
    for launch in work_queue.pending_parallel():
        start = time.thread_time()
        compile_parallel([launch])
        seconds = time.thread_time() - start
        total += seconds
        if seconds > 0.01:  # else the same numba types as a launch before (another fingerprint)
            print(f"| {launch.kernel.py_func.__module__.rsplit('.', 1)[-1]}.{launch.kernel.py_func.__name__} "
                  f"| {seconds:.2f} |", flush=True)
    print(f"| all | {total:.2f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=2000)
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--no-compile", action="store_true", help="the hand-offs only")
    args = parser.parse_args()
    print(f"{platform.machine()}, {os.cpu_count()} cores, load {os.getloadavg()[0]:.2f}; numba {numba.__version__} "
          f"with {numba.get_num_threads()} threads; OMP_WAIT_POLICY={os.environ.get('OMP_WAIT_POLICY', 'unset')}, "
          f"GOMP_SPINCOUNT={os.environ.get('GOMP_SPINCOUNT', 'unset')}\n")
    hand_offs(args.calls, args.rounds)
    if not args.no_compile:
        twin_compiles()
    print(f"\nload {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
