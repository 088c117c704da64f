"""The parallel passes' work queue (pipeline/work_queue.py): every item taken exactly
once, whatever the number of items and threads, and the raster and the shading passes
that use it give the same buffers and image with one thread as with two."""
import numba
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from numba import njit, prange

from shadelab import Renderer, Scene
from shadelab.pipeline.work_queue import new_queue, run_shared, take


@njit(parallel=True)
def _taken_by(n, workers):
    """Per item: how often it was taken, and by which worker (the last one)."""
    times, by = np.zeros(n, np.int64), np.full(n, -1, np.int64)
    queue = new_queue()
    for w in prange(workers):
        while True:
            i = take(queue)
            if i >= n:
                break
            times[i] += 1
            by[i] = w
    return times, by


@pytest.mark.slow  # seconds of work: left out of `make test-fast`
@settings(deadline=None, max_examples=60)
@given(st.integers(0, 5000), st.integers(1, 8))
def test_each_item_is_taken_exactly_once(n, workers):
    times, by = _taken_by(n, workers)
    assert (times == 1).all()
    assert ((by >= 0) & (by < workers)).all()


def _frame(threads, **changes):
    before = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        r = Renderer()
        scene = Scene.default().updated({"render.width": 240, "render.height": 180, **changes})
        image = r.render(scene)
        return image, r.framebuffer.vis.tri.copy(), r.framebuffer.vis.depth.copy()
    finally:
        numba.set_num_threads(before)


@pytest.mark.slow  # seconds of work: left out of `make test-fast`
def test_one_thread_and_two_draw_the_same_frame():
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("numba has one thread here: nothing to compare")
    for changes in ({}, {"tessellation.segments": 512, "object.rotation": [30.0, 40.0, 10.0]},
                    {"render.ssaa": 3, "render.srgb": True},  # the float colour target and the resolve
                    {"render.shading": "gouraud"}, {"render.shading": "flat"}):
        one, two = _frame(1, **changes), _frame(2, **changes)
        for a, b in zip(one, two):
            assert np.array_equal(a, b)


@njit(nogil=True)
def _take_all(queue, n, times):
    """run_shared's kind of kernel: items from the shared queue until none is left."""
    i = take(queue)
    while i < n:
        times[i] += 1
        i = take(queue)


@settings(deadline=None, max_examples=40)
@given(st.integers(0, 3000), st.integers(1, 4))
def test_run_shared_takes_each_item_exactly_once_in_as_many_threads_as_asked(n, threads):
    """run_shared: every item once, whatever the threads; helpers started only where there
    are items for them (min(items, threads) - 1 of them)."""
    from shadelab.pipeline import work_queue

    submitted = []
    real_pool = work_queue._pool

    class Counting:
        def __init__(self, pool):
            self.pool = pool

        def submit(self, *args):
            submitted.append(args[0])
            return self.pool.submit(*args)

    work_queue._pool = lambda helpers: Counting(real_pool(helpers))
    before = numba.get_num_threads()
    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    try:
        times = np.zeros(n, np.int64)
        run_shared(_take_all, n, n, times)
        used = numba.get_num_threads()
    finally:
        numba.set_num_threads(before)
        work_queue._pool = real_pool
    assert (times == 1).all()
    assert len(submitted) == max(0, min(n, used) - 1)


@njit(nogil=True)
def _fails_at(queue, n, bad):
    i = take(queue)
    while i < n:
        if i == bad:
            raise ValueError("item refused")
        i = take(queue)


def test_run_shared_raises_what_a_thread_raised():
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("numba has one thread here")
    for bad in (0, 1, 999):  # the caller's item or a helper's (whichever takes it)
        with pytest.raises(ValueError, match="item refused"):
            run_shared(_fails_at, 1000, 1000, bad)


def test_run_shared_does_the_work_alone_when_no_thread_can_be_started(monkeypatch):
    """At the interpreter's exit a pool takes no new work (RuntimeError): a frame still
    being drawn then has the calling thread take every item."""
    from shadelab.pipeline import work_queue

    class Closed:
        def submit(self, *args):
            raise RuntimeError("cannot schedule new futures after shutdown")

    monkeypatch.setattr(work_queue, "_pool", lambda helpers: Closed())
    monkeypatch.setattr(numba, "get_num_threads", lambda: 4)
    times = np.zeros(100, np.int64)
    run_shared(_take_all, 100, 100, times)
    assert (times == 1).all()
