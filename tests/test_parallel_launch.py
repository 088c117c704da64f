"""How a pass is launched (pipeline/work_queue.py): by the pool until its kernel's
numba-parallel twin is compiled (compile_parallel, never by a frame), by the twin from
then on, in this process or any process that finds it in the disk cache; the same bytes
either way."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numba
import numpy as np
import pytest
from numba import njit
from numba.core import event

from shadelab import Renderer, Scene
from shadelab.pipeline import FrameRequest, work_queue
from shadelab.pipeline.work_queue import LAUNCH_COUNTS, compile_parallel, launches, run_shared, take, use_parallel

from cold_cache import LISTEN

needs_threads = pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="numba has one thread here")


class _Compiles(event.Listener):
    """The qualified names of the dispatchers numba compiles while installed."""

    def __init__(self):
        self.names = []

    def on_start(self, ev):
        self.names.append(ev.data["dispatcher"].py_func.__qualname__)

    def on_end(self, ev):
        pass


@njit(nogil=True)  # not disk-cached: its twin is not either, so every run of this test starts cold
def _count_items(queue, n, times):
    i = take(queue)
    while i < n:
        times[i] += 1
        i = take(queue)


class _CountingPool:
    def __init__(self, real):
        self.real, self.submitted = real, 0

    def __call__(self, helpers):
        pool = self.real(helpers)
        outer = self

        class Counting:
            def submit(self, *args):
                outer.submitted += 1
                return pool.submit(*args)
        return Counting()


def _launch_of(kernel):
    found = [launch for launch in launches() if launch.kernel is kernel]
    assert len(found) == 1
    return found[0]


@needs_threads
def test_the_pool_launches_until_compile_parallel_then_the_twin(monkeypatch):
    """Not compiled: the pool (its helpers submitted), and no parallel kernel compiled by
    the launch (numba's compile events). After compile_parallel (which does compile the
    twin: the listener sees it): the twin, the pool untouched; use_parallel(False) goes
    back to the pool. Every item exactly once each time."""
    pool = _CountingPool(work_queue._pool)
    monkeypatch.setattr(work_queue, "_pool", pool)
    before = numba.get_num_threads()
    numba.set_num_threads(2)
    compiles = _Compiles()
    try:
        n = 5000
        most = min(n, numba.config.NUMBA_NUM_THREADS)  # the twin's iterations: one a thread at most
        with event.install_listener("numba:compile", compiles):
            times = np.zeros(n, np.int64)
            run_shared(_count_items, n, n, times)
        assert (times == 1).all()
        assert pool.submitted == 1  # one helper beside the caller
        assert not [name for name in compiles.names if name.endswith("__parallel")]
        launch = _launch_of(_count_items)
        assert launch.parallel is None and launch in work_queue.pending_parallel()

        with event.install_listener("numba:compile", compiles):
            assert compile_parallel([launch]) == 1
        assert "test_parallel_launch___count_items__parallel" in compiles.names
        use_parallel(True)  # whatever the machine's load (the default, "auto", takes the pool when busy)
        twin_calls = []
        entry = launch.parallel
        launch.parallel = lambda *args: twin_calls.append(args[0]) or entry(*args)
        times[:] = 0
        run_shared(_count_items, n, n, times)
        assert (times == 1).all() and twin_calls == [most] and pool.submitted == 1  # the twin, no pool
        assert launch not in work_queue.pending_parallel()

        use_parallel(False)
        times[:] = 0
        run_shared(_count_items, n, n, times)
        assert (times == 1).all() and twin_calls == [most] and pool.submitted == 2

        times[:] = 0
        run_shared(_count_items, 1, n, times)  # one item, no twin allowed: the caller alone, neither
        assert (times == 1).all() and twin_calls == [most] and pool.submitted == 2

        use_parallel(True)
        times[:] = 0
        run_shared(_count_items, 1, n, times)  # one item, a twin that calls the kernel: the caller alone
        assert (times == 1).all() and twin_calls == [most] and pool.submitted == 2
        launch.one = 1  # as for a twin that holds its kernel's body (work_queue.INLINED_TWINS)
        times[:] = 0
        run_shared(_count_items, 1, n, times)  # one item: the twin (its code the faster)
        assert (times == 1).all() and twin_calls == [most, 1] and pool.submitted == 2
    finally:
        use_parallel("auto")
        numba.set_num_threads(before)


def test_auto_takes_the_pool_while_the_machine_is_busy(monkeypatch):
    """"auto": the twin on an idle machine, the pool while the load average exceeds
    BUSY_LOAD per core; True ignores the load."""
    monkeypatch.setattr(work_queue, "_load", {"next": 0.0, "busy": False})
    cores = os.cpu_count() or 1
    load, clock = [0.0], [100.0]
    monkeypatch.setattr(work_queue, "_load_average", lambda: (load[0], 0.0, 0.0))
    monkeypatch.setattr(work_queue, "_now", lambda: clock[0])
    load[0] = work_queue.BUSY_LOAD * cores - 0.01
    assert not work_queue._busy()
    load[0] = work_queue.BUSY_LOAD * cores + 0.01
    assert not work_queue._busy()  # asked again only a second later
    clock[0] += 1.0
    assert work_queue._busy()

    twin_calls, pool = [], _CountingPool(work_queue._pool)
    monkeypatch.setattr(work_queue, "_pool", pool)
    launch = work_queue.Launch(_count_items, (), lambda *args: twin_calls.append(args[0]))
    fingerprint = work_queue.fingerprint_of((10, np.zeros(10, np.int64)))
    monkeypatch.setitem(work_queue._LAUNCHES, (_count_items, fingerprint), launch)
    monkeypatch.setattr(numba, "get_num_threads", lambda: 2)
    previous = use_parallel("auto")
    try:
        times = np.zeros(10, np.int64)
        run_shared(_count_items, 10, 10, times)  # busy: the pool
        assert (times == 1).all() and pool.submitted == 1 and not twin_calls
        use_parallel(True)
        run_shared(_count_items, 10, 10, times)  # the twin (a stand-in here) whatever the load
        assert twin_calls == [min(10, numba.config.NUMBA_NUM_THREADS)] and pool.submitted == 1
        use_parallel("auto")
        load[0] = 0.5
        clock[0] += 1.0
        run_shared(_count_items, 10, 10, times)  # idle again: the twin
        assert twin_calls == [min(10, numba.config.NUMBA_NUM_THREADS)] * 2 and pool.submitted == 1
    finally:
        use_parallel(previous)


# ---- the pipeline's passes: the only test that compiles their twins ------------------------

def _frames():
    """(name, scene, light marker, buffers) covering every pass run_shared launches, with
    meshes large enough that the vertex stage, the set-up and the planes' solve are shared
    (over 8192 vertices and triangles, 2048 plane rows)."""
    base = Scene.default().updated({"render.width": 160, "render.height": 120, "tessellation.segments": 48})
    big = base.updated({"tessellation.segments": 4096})  # 16,380 triangles, over 2048 plane rows
    # The two frames of the big mesh side by side: the renderer keeps the last body's mesh
    # (Renderer.mesh_for), and its tessellation is most of this test's own CPU time.
    return [("4096 segments", big, False, True),
            # the set-up with clipping and the tone-mapped per-pixel pass are kernels of their own
            ("clipped aces", big.updated({"camera.distance": 0.6, "render.tonemap": "aces"}), False, False),
            ("per-pixel", base, False, True),
            ("gouraud", base.updated({"render.shading": "gouraud"}), False, False),
            ("flat", base.updated({"render.shading": "flat"}), False, False),
            ("edges", base.updated({"render.mode": "shaded_edges"}), False, False),
            ("wireframe", base.updated({"render.mode": "wireframe"}), False, False),
            ("ssaa sRGB marker", base.updated({"render.ssaa": 2, "render.srgb": True}), True, False),
            ("term view", base.updated({"render.show": "normal"}), False, False),
            # the tube's normal field rides in the per-pixel pass's planes as two plain arrays
            # (normal_field.py): that pass's twin, too, is made and used
            ("torus hull", base.updated({"body.preset": "torus_hull", "tessellation.tolerance": 0.01}), False, True)]


def _typed_frames(renderer):
    """(name, Frame, buffers) of _frames(): made once, each drawn by the pool and then by the
    twins (a Frame holds its mesh; nothing in a frame's drawing reads the scene)."""
    return [(name, renderer.frame_for(scene, None, None, None, marker), buffers)
            for name, scene, marker, buffers in _frames()]


def _draw(renderer, frames):
    out = {}
    for name, frame, buffers in frames:
        result = renderer.render_frame(frame, FrameRequest(buffers=buffers))
        out[name] = (result.image.copy(), {k: v.copy() for k, v in (result.buffers or {}).items()})
    return out


# (cold_cache.LISTEN: numba's compile events, by qualified name, in ``compiled``)
_CACHED = LISTEN + r"""
from shadelab import Renderer, Scene
from shadelab.pipeline import work_queue
big = Scene.default().updated({"render.width": 160, "render.height": 120, "tessellation.segments": 4096})
Renderer().render(big)
print(json.dumps({"compiled": compiled, "parallel": {l.kernel.py_func.__name__: l.parallel is not None
                                                    for l in work_queue.launches()}}))
"""


@pytest.mark.slow
@needs_threads
def test_pool_and_parallel_launches_draw_the_same_bytes_and_a_new_process_loads_the_twins():
    """Every frame kind (images and float buffers) drawn with every pass launched by the
    pool, then by the twins (compile_parallel): byte-identical, and every twin was used.
    Then a fresh process finds the twins in the disk cache: it launches by them and
    compiles nothing. (tests/fill_kernel_cache.py, run before the suite, makes these twins
    by compile_parallel after drawing the same passes, and this process then loads them
    from the disk cache at their first launch; without the fill, compile_parallel here
    compiles them, 25-30 CPU-s. The pool's own case, a kernel whose twin is in no cache,
    is the first test's.)"""
    renderer = Renderer()
    before = numba.get_num_threads()
    numba.set_num_threads(2)
    previous = use_parallel(False)
    try:
        frames = _typed_frames(renderer)
        by_twin_before = LAUNCH_COUNTS["parallel"]
        by_pool = _draw(renderer, frames)
        assert LAUNCH_COUNTS["parallel"] == by_twin_before  # use_parallel(False): the pool (or the caller) only
        use_parallel(True)  # whatever the load
        compile_parallel()
        used = {}
        assert not [launch.kernel.py_func.__name__ for launch in launches() if launch.no_twin]
        # the torus hull's per-pixel pass is a launch of its own (its planes hold the tube's arrays)
        tube_launches = [launch for launch in launches() if launch.kernel.py_func.__name__.startswith("shade_chunks")
                         and str(launch.arg_types[1].types[2]) != "none"]  # AttributePlanes.tube
        # The torus frame drawn here launches the plain pass with the tube; a test before this
        # one in the same process (a torus hull's float buffers, say) may have launched the
        # pass with terms too: launches() is the process's. Each has its twin, and the plain
        # one is drawn by its twin below ("shade_chunks_plain tube" in shared).
        assert "shade_chunks_plain" in [launch.kernel.py_func.__name__ for launch in tube_launches]
        assert all(launch.parallel is not None for launch in tube_launches)
        for launch in launches():
            entry, name = launch.parallel, launch.kernel.py_func.__name__ + (" tube" if launch in tube_launches else "")
            used.setdefault(name, 0)

            def counted(*args, entry=entry, name=name):
                used[name] += 1
                return entry(*args)
            launch.parallel = counted
        by_twins = _draw(renderer, frames)
    finally:
        use_parallel(previous)
        numba.set_num_threads(before)
    shared = {"_vertex_stage", "_classify", "_assemble", "_assemble_unclipped", "rasterize_bands", "_solve_rows",
              "shade_chunks", "shade_chunks_plain", "shade_chunks_plain tube", "shade_interpolated_rows", "_draw_bands",
              "_resolve_rows"}
    assert {name for name, count in used.items() if count} == shared
    for name, (image, buffers) in by_pool.items():
        twin_image, twin_buffers = by_twins[name]
        assert image.dtype == twin_image.dtype and np.array_equal(image, twin_image), name
        assert set(buffers) == set(twin_buffers), name
        for key, value in buffers.items():
            assert value.dtype == twin_buffers[key].dtype and np.array_equal(value, twin_buffers[key]), (name, key)
    assert by_pool["per-pixel"][1] and by_pool["4096 segments"][1]  # the float buffers were compared

    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1] / "src"), NUMBA_NUM_THREADS="2")
    r = subprocess.run([sys.executable, "-c", _CACHED], env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert not out["compiled"]
    assert {"_vertex_stage", "_assemble_unclipped", "rasterize_bands", "_solve_rows", "shade_chunks_plain"} <= set(
        out["parallel"])
    assert all(out["parallel"].values())
