"""The viewer's frame size during a gesture (viewer/frame_size.py): full size while
full-size frames keep within REDUCE_OVER budgets, reduced by the closed-form factor while
they do not, a full-size frame again every PROBE_EVERY frames, and a size that settles where a
frame's cost meets the budget."""
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shadelab.viewer.frame_size import BUDGET_MS, FULL_FRAMES_KEPT, MIN_FACTOR, PROBE_EVERY, REDUCE_OVER, FrameSizer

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


def test_reduced_frames_are_interrupted_by_a_full_size_one_that_measures_it_again():
    sizer = FrameSizer()
    sizer.observe(FULL, FULL, 40.0)
    sizes = drawn(sizer, lambda a: 20.0 * a, PROBE_EVERY + 1)  # reduced frames: fast
    assert all(s != FULL for s in sizes[:PROBE_EVERY]) and sizes[PROBE_EVERY] == FULL
    # That frame took 20 ms and the median of 40 and 20 is over REDUCE_OVER budgets: reduced again.
    assert sizer.full_ms > BUDGET_MS * REDUCE_OVER and sizer.size(FULL, True) != FULL
    # Eight reduced frames later, one more at full size, 12 ms, brings the median of
    # (40, 20, 12) to 20 ms, within REDUCE_OVER budgets: full size from then on.
    assert all(s != FULL for s in drawn(sizer, lambda a: 20.0 * a, PROBE_EVERY))
    sizer.observe(FULL, FULL, 12.0)
    assert sizer.full_ms == 20.0
    assert all(s == FULL for s in drawn(sizer, lambda a: 12.0, 30))


@settings(deadline=None)
@given(cost=st.floats(BUDGET_MS * REDUCE_OVER * 1.05, 15 * BUDGET_MS), fixed=st.floats(0.0, 0.5 * BUDGET_MS))
def test_reduced_frames_settle_where_their_cost_meets_the_budget(cost, fixed):
    # A frame costs fixed + (cost - fixed) x its area fraction; full size is over the budget.
    ms = lambda a: fixed + (cost - fixed) * a
    sizer = FrameSizer()
    sizes = drawn(sizer, ms, 200)
    reduced = [s for s in sizes[100:] if s != FULL]
    # Between two full-size frames that re-measure it, at most PROBE_EVERY reduced ones.
    assert len(reduced) >= len(sizes[100:]) * PROBE_EVERY / (PROBE_EVERY + 1) - 1
    wanted = max(MIN_FACTOR, math.sqrt((BUDGET_MS - fixed) / (cost - fixed)))  # closed form
    for w, h in reduced[-5:]:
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
