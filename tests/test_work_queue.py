"""The parallel passes' work queue (pipeline/work_queue.py): every item taken exactly
once, whatever the number of items and threads, and the raster and the shading passes
that use it give the same buffers and image with one thread as with two."""
import numba
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from numba import njit, prange

from shadelab import Renderer, Scene
from shadelab.pipeline.work_queue import new_queue, take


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
