"""The grader names the mistake: known mistakes rendered by the independent OpenGL replay
(tests/gl_reference.py, the mistake injected in its GLSL or in what it draws, never by
shadelab's pipeline), diagnosed by shadelab grade against its own variants. And the
correct OpenGL renders pass every metric: no false failure. The whole corpus (10 scenes)
is slow; one scene alone is the quicker check (all are slow: OpenGL on llvmpipe, left out of
`make test-fast`). benchmarks/grade_corpus.py prints the table.
The tests share one set of references and frame records (``shared``): a shift moves only
what OpenGL draws, so both shifts of the corpus diagnose the same references."""
import pytest

import grade_corpus as gc
from gl_reference import GLReference


@pytest.fixture(scope="module")
def gl():
    try:
        return GLReference()
    except Exception as e:  # say what is missing rather than skip
        pytest.fail(f"no OpenGL through EGL here (Mesa's libEGL and llvmpipe are needed): {e}")


@pytest.fixture(scope="module")
def shared():
    return gc.Shared()


def _check(cases, correct, scenes, no_false_failure=True):
    assert [c["scene"] for c in correct] == scenes
    for c in correct:  # no false failure
        assert c["passed"] or not no_false_failure, c
    shown = [c for c in cases if c["failed"]]  # the mistakes this scene shows: their tests fail
    for sid in scenes:
        assert sum(c["scene"] == sid for c in shown) >= 12, (sid, [c["mistake"] for c in shown if c["scene"] == sid])
    right = sum(gc.right(c) for c in shown)
    assert right >= 0.9 * len(shown), [c for c in shown if not gc.right(c)]
    return right, len(shown)


# As OpenGL draws the frame record, and moved by a fraction of a pixel: a renderer with
# other pixel-centre or raster conventions, whose every edge and shade differs a little.
# Moved, correct renders can exceed the example's thresholds (RMS and FLIP are not
# forgiving of shifted shading: docs/grading_corpus.md has the numbers), so there only
# the naming is checked.
SHIFTS = [(0.0, 0.0), (0.3, 0.2)]


@pytest.mark.slow  # real processes or many frames: left out of `make test-fast`
def test_one_scene_of_the_corpus(gl, shared):
    scenes = ["blinn-cyan-ortho-behind"]
    cases, correct = gc.run_corpus(gl, scenes, shared=shared)
    _check(cases, correct, scenes)


@pytest.mark.slow  # real processes or many frames: left out of `make test-fast`
def test_one_scene_of_the_corpus_drawn_off_by_a_fraction_of_a_pixel(gl, shared):
    scenes = ["ct-gold-ggx"]
    cases, correct = gc.run_corpus(gl, scenes, shift=SHIFTS[1], shared=shared)
    _check(cases, correct, scenes, no_false_failure=False)


@pytest.mark.slow
@pytest.mark.parametrize("shift", SHIFTS)
def test_the_whole_corpus(gl, shared, shift):
    cases, correct = gc.run_corpus(gl, shift=shift, shared=shared)
    _check(cases, correct, [sid for sid, _ in gc.SCENES], no_false_failure=shift == (0.0, 0.0))
