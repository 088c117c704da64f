"""The window's kernel wait (viewer/kernel_wait.py) on its own: a fake viewport and status
line record what it shows; no window, no render thread, no kernel."""
from types import SimpleNamespace

import pytest
from PySide6.QtCore import QObject

from shadelab import Scene
from shadelab.viewer.kernel_uses import uses_of
from shadelab.viewer.kernel_wait import WAIT_NOTICE_MS, KernelWait


class _Viewport:
    def __init__(self):
        self.preparations, self.waits = [], []

    def show_preparation(self, done, total, what, cold):
        self.preparations.append((done, total, what, cold))

    def show_waiting(self, what, compiling=True):
        self.waits.append((what, compiling))


@pytest.fixture
def wait(qapp):
    parent = QObject()
    viewport, lines = _Viewport(), []
    k = KernelWait(parent, viewport, lines.append, lambda: False, background=False)
    k.lines, k._parent = lines, parent
    yield k
    k.stop()


def _request(serial, scene, samples=1, light_marker=0.0):
    return SimpleNamespace(serial=serial, scene=scene, samples=samples, light_marker=light_marker)


def test_a_cold_first_start_says_each_step_and_first_run_only(wait, capsys):
    wait.preparing(0, 0, "", True)
    wait.preparing(0, 1, "vertex stage", True)
    wait.preparing(1, 1, "", True)
    assert wait.viewport.preparations == [(0, 0, "", True), (0, 1, "vertex stage", True), (1, 1, "", True)]
    assert wait.lines[-1] == "Preparing the renderer (compiling: first run only): step 1 of 1: vertex stage"
    err = capsys.readouterr().err.splitlines()
    assert err[0] == "shadelab: compiling the rendering kernels (first run only), step 1 of 1: vertex stage"
    assert err[1].startswith("shadelab: compiling the rendering kernels (first run only), kernels ready after ")
    assert wait.cold
    wait.frame_shown(_request(1, Scene.default()))
    wait.frame_shown(_request(2, Scene.default()))
    err = capsys.readouterr().err.splitlines()  # once, for the first frame
    assert len(err) == 1 and err[0].startswith("shadelab: first frame on screen ") and err[0].endswith(
        " s after the window opened")


def test_a_warm_first_start_writes_nothing_to_stderr(wait, capsys):
    wait.preparing(0, 0, "", False)
    wait.preparing(0, 1, "vertex stage", False)
    wait.preparing(1, 1, "", False)
    wait.frame_shown(_request(1, Scene.default()))
    assert capsys.readouterr().err == ""
    assert wait.lines[-1] == "Preparing the renderer: step 1 of 1: vertex stage" and not wait.cold


def test_a_frame_with_kernels_not_drawn_waits_and_the_overlay_names_them(wait, qtbot):
    scene = Scene.default()
    assert wait.missing_for(1, uses_of(scene)) == frozenset()  # the first frame: the first start's overlay
    wait.frame_done(1)
    wait.frame_shown(_request(1, scene))
    assert wait.missing_for(2, uses_of(scene)) == frozenset() and not wait.waiting  # drawn: ready
    lambert = scene.updated({"material.model": "lambert"})
    missing = wait.missing_for(3, uses_of(lambert))
    assert missing == {("shading", "lambert", "phong")} and wait.waiting
    # A frame asked for behind it waits for its kernels too, and for its own.
    gouraud = lambert.updated({"render.shading": "gouraud"})
    assert wait.missing_for(4, uses_of(gouraud)) == {("shading", "lambert", "phong"), ("shading", "lambert", "gouraud")}
    qtbot.waitUntil(lambda: bool(wait.viewport.waits), timeout=10 * WAIT_NOTICE_MS)
    what, compiling = wait.viewport.waits[-1]
    assert "Lambert model, per-pixel (Phong) interpolation" in what and "Gouraud interpolation" in what
    assert wait.lines[-1].startswith("Preparing the rendering kernels for ")
    wait.frame_done(3)  # an older frame does not end the wait of frame 4
    assert wait.waiting
    wait.frame_done(4)
    assert not wait.waiting and wait.viewport.waits[-1] == (None, True)


def test_a_frame_that_is_in_before_the_notice_shows_no_overlay(wait, qtbot):
    scene = Scene.default()
    wait.frame_shown(_request(1, scene))
    wait.missing_for(2, uses_of(scene.updated({"material.model": "phong"})))
    wait.frame_done(2)
    qtbot.wait(3 * WAIT_NOTICE_MS)
    assert wait.viewport.waits == [(None, True)]  # only the (idle) take-away, never a notice


def test_a_frame_shown_with_the_kernels_a_newer_frame_waits_for_ends_that_wait(wait, qtbot):
    """A frame asked for behind one that waits (render_now after a key, or the light marker's
    frame after the warm-up) waits for the same kernels; the first frame's arrival draws
    them. The overlay and the status line then no longer say that kernels are prepared
    (before, they said so over the finished frame until the newer one came)."""
    scene = Scene.default()
    wait.frame_shown(_request(1, scene))
    term_view = scene.updated({"render.show": "normal"})
    assert wait.missing_for(2, uses_of(term_view)) and wait.missing_for(3, uses_of(term_view))
    wait.frame_done(2)
    assert wait.waiting  # frame 3 is still to come
    wait.frame_shown(_request(2, term_view))
    assert not wait.waiting
    qtbot.wait(3 * WAIT_NOTICE_MS)
    assert all(what is None for what, _ in wait.viewport.waits) and not wait.lines
    # A wait for kernels the shown frame did not draw goes on, for those only.
    lambert = scene.updated({"material.model": "lambert"})
    assert wait.missing_for(4, uses_of(lambert)) and wait.missing_for(5, uses_of(lambert.updated(
        {"render.shading": "gouraud"})))
    wait.frame_done(4)
    wait.frame_shown(_request(4, lambert))
    assert wait.waiting
    qtbot.waitUntil(lambda: bool(wait.lines), timeout=10 * WAIT_NOTICE_MS)
    assert "Gouraud interpolation" in wait.lines[-1] and "per-pixel" not in wait.lines[-1]
    # With the overlay up, a frame that draws part of what it names leaves it naming the rest.
    wait.frame_done(5)
    flat = lambert.updated({"render.shading": "flat"})
    with_edges = flat.updated({"render.mode": "shaded_edges"})
    assert wait.missing_for(6, uses_of(flat)) and wait.missing_for(7, uses_of(with_edges))
    qtbot.waitUntil(lambda: "flat" in (wait.viewport.waits[-1][0] or ""), timeout=10 * WAIT_NOTICE_MS)
    assert wait.viewport.waits[-1][0] == "edges, the Lambert model, flat interpolation"
    wait.frame_done(6)
    wait.frame_shown(_request(6, flat))
    assert wait.waiting and wait.viewport.waits[-1][0] == "edges" and "flat" not in wait.lines[-1]


@pytest.mark.parametrize("compiled, elsewhere, waits_for, expected", [
    (1, 0, frozenset(), True),  # compiled in its own thread
    (0, 2, frozenset({("edges",)}), True),  # needed new kernels while another thread compiled
    (0, 2, frozenset(), False),  # a ready frame while the warm-up compiled: a frame time
    (0, 0, frozenset({("edges",)}), False),  # loaded from the disk cache: a frame time
])
def test_only_a_compile_is_no_frame_time(compiled, elsewhere, waits_for, expected):
    result = SimpleNamespace(compiled=compiled, compiled_elsewhere=elsewhere,
                             request=SimpleNamespace(waits_for=waits_for))
    assert KernelWait.compile_time(result) is expected
