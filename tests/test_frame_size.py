"""The viewer's frame size during a gesture (viewer/frame_size.py): full size while
full-size frames keep within REDUCE_OVER budgets, reduced by the closed-form factor while
they do not, one size through a gesture (changed at most once, down), and a size that
settles, gesture by gesture, where a frame's cost meets the budget."""
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shadelab.viewer.frame_size import BUDGET_MS, FULL_FRAMES_KEPT, MIN_FACTOR, REDUCE_OVER, FrameSizer

FULL = (1920, 1080)


def drawn(sizer, cost_ms, frames, full=FULL):
    """Draw ``frames`` frames during a gesture; a frame of area fraction a takes cost_ms(a)."""
    sizes = []
    for _ in range(frames):
        size = sizer.size(full, True)
        sizer.observe(size, full, cost_ms(size[0] * size[1] / (full[0] * full[1])))
        sizes.append(size)
    return sizes


def test_at_rest_and_before_any_frame_it_is_full_size():
    sizer = FrameSizer()
    assert sizer.size(FULL, True) == FULL  # nothing measured yet
    sizer.observe(FULL, FULL, 200.0)
    assert sizer.size(FULL, False) == FULL  # not interacting: always full size
    assert sizer.size(FULL, True) != FULL


@given(ms=st.floats(0.5, BUDGET_MS * REDUCE_OVER))
def test_full_size_frames_not_clearly_over_the_budget_stay_full_size(ms):
    sizer = FrameSizer()
    assert all(size == FULL for size in drawn(sizer, lambda a: ms, 40))


@given(ms=st.floats(BUDGET_MS * REDUCE_OVER * 1.01, 1000.0), w=st.integers(16, 4000), h=st.integers(16, 3000))
def test_a_slow_full_size_frame_reduces_the_next_by_the_square_root_of_budget_over_time(ms, w, h):
    sizer = FrameSizer()
    sizer.observe((w, h), (w, h), ms)
    f = max(MIN_FACTOR, math.sqrt(BUDGET_MS / ms))
    assert sizer.size((w, h), True) == (max(1, int(w * f)), max(1, int(h * f)))


def test_one_slow_frame_among_fast_ones_keeps_full_size():
    sizer = FrameSizer()
    for ms in (10.0, 11.0, 120.0):  # a garbage collection, a dock's first draw
        sizer.observe(FULL, FULL, ms)
    assert sizer.full_ms == 11.0 and sizer.size(FULL, True) == FULL


def test_the_median_follows_the_latest_full_size_frames_only():
    sizer = FrameSizer()
    for ms in [40.0] * 5 + [12.0] * FULL_FRAMES_KEPT:
        sizer.observe(FULL, FULL, ms)
    assert sizer.full_ms == 12.0


def gestures(sizer, cost_ms, count, frames, full=FULL):
    """``count`` gestures of ``frames`` frames, each ended by a full-size frame at rest."""
    out = []
    for _ in range(count):
        out.append(drawn(sizer, cost_ms, frames, full))
        assert sizer.size(full, False) == full
        sizer.observe(full, full, cost_ms(1.0))
    return out


@settings(deadline=None)
@given(cost=st.floats(BUDGET_MS * REDUCE_OVER * 1.05, 15 * BUDGET_MS),
       noise=st.lists(st.floats(0.4, 2.5), min_size=12, max_size=12))
def test_a_gesture_keeps_one_frame_size_however_its_frame_times_vary(cost, noise):
    sizer = FrameSizer()
    sizer.observe(FULL, FULL, cost)  # at rest: full size is over the budget
    times = iter(noise * 10)
    for sizes in gestures(sizer, lambda a: cost * a * next(times), 3, 12):
        # one size, or (a rest frame under the budget having started it at full size) one
        # change, down, and then that size to the end
        changes = [k for k in range(1, len(sizes)) if sizes[k] != sizes[k - 1]]
        assert len(changes) <= 1
        if changes:
            assert sizes[0] == FULL


def test_a_gesture_that_starts_at_full_size_reduces_once_when_full_frames_fall_behind():
    sizer = FrameSizer()
    sizer.observe(FULL, FULL, 10.0)
    assert sizer.size(FULL, True) == FULL
    sizes = drawn(sizer, lambda a: 60.0 * a, 20)  # the machine got busy mid-gesture
    changes = [k for k in range(1, len(sizes)) if sizes[k] != sizes[k - 1]]
    assert len(changes) == 1 and sizes[-1][0] < FULL[0]
    # the reduced frames' sides, from full size: down only, once
    assert sizes[changes[0] - 1] == FULL


@settings(deadline=None)
@given(cost=st.floats(BUDGET_MS * REDUCE_OVER * 1.05, 15 * BUDGET_MS), fixed=st.floats(0.0, 0.5 * BUDGET_MS))
def test_reduced_frames_settle_where_their_cost_meets_the_budget(cost, fixed):
    # A frame costs fixed + (cost - fixed) x its area fraction; full size is over the budget.
    ms = lambda a: fixed + (cost - fixed) * a
    sizer = FrameSizer()
    sizer.observe(FULL, FULL, ms(1.0))
    last = gestures(sizer, ms, 25, 8)[-1]
    wanted = max(MIN_FACTOR, math.sqrt((BUDGET_MS - fixed) / (cost - fixed)))  # closed form
    w, h = last[0]
    f = w / FULL[0]
    if wanted == MIN_FACTOR:
        assert f == pytest.approx(MIN_FACTOR, abs=2 / FULL[0])
    else:  # the cost at that size is within 15% of the budget
        assert ms(f * f) == pytest.approx(BUDGET_MS, rel=0.15)


@pytest.mark.parametrize("ms", [math.nan, math.inf, -1.0, 0.0])
def test_a_frame_time_that_is_no_time_is_ignored(ms):
    sizer = FrameSizer()
    sizer.observe(FULL, FULL, 40.0)
    before = sizer.size(FULL, True)
    sizer.observe(FULL, FULL, ms)
    sizer.observe(before, FULL, ms)
    assert sizer.full_ms == 40.0 and sizer.size(FULL, True) == before
