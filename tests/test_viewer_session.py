"""The viewer through a lab session (issue 32): kernels ready or announced, comparisons of
the shading only, the start-up message for missing Qt libraries, and the handling faults
found by a new student. Offscreen, driven by synthetic events (pytest-qt)."""
import threading
import time

import numpy as np
import pytest
from PySide6.QtCore import QPoint, QPointF, QRect, QSize, Qt
from PySide6.QtWidgets import QApplication, QDialog, QFileDialog, QMessageBox

from shadelab import Scene
from shadelab.pipeline.legend import _ticks
from shadelab.pipeline.term_views import SHOWS, Legend
from shadelab.viewer import display
from shadelab.viewer.actions import CHOICES
from shadelab.viewer.compile_watch import CompileWatch
from shadelab.viewer.controls import place_beside
from shadelab.viewer.fields import NumberBox
from shadelab.viewer.background_warmup import field_items
from shadelab.viewer.kernel_uses import lab_order, uses_of
from shadelab.viewer.window import MainWindow

from test_viewer import private_settings_and_no_modal_dialogs, send_drag, window  # noqa: F401 (fixtures)
from test_viewer_handling import focus_field, type_into, wheel


def settle(window, qtbot, timeout=20000):
    qtbot.waitUntil(lambda: not window.viewport.interacting, timeout=timeout)
    assert window.render_now()


# ---- 1. kernels ready, or said to be coming ------------------------------------------------

def _all_choices():
    return [[value for _, value, _ in entries] for _, _, entries in CHOICES]


def test_the_lab_order_covers_every_choice_of_the_view_menu_and_every_term_view():
    """Whatever a session presses (S/W/H/E x F/G/P x 1-4, or T through the term views),
    its frame's kernel uses are among those the background warm-up draws."""
    scene = Scene.default()
    covered = set().union(*(item.uses for item in lab_order(scene)))
    modes, interpolations, models = _all_choices()
    assert len(modes) == 4 and len(interpolations) == 3 and len(models) == 4
    for mode in modes:
        for interpolation in interpolations:
            for model in models:
                s = scene.updated({"render.mode": mode, "render.shading": interpolation, "material.model": model})
                assert uses_of(s, 1, True) <= covered, (mode, interpolation, model)
                assert uses_of(s, 2, True) <= covered  # the refinement at rest
    for show in SHOWS:
        assert uses_of(scene.updated({"render.show": show})) <= covered, show


def test_the_lab_order_starts_with_what_a_session_needs_first():
    items = lab_order(Scene.default())
    firsts = [sorted(u for u in item.uses if u[0] != "geometry") for item in items[:4]]
    assert ("light marker",) in firsts[0]  # the first frame left it out
    assert ("supersampling",) in firsts[1]  # the refinement at rest, 150 ms after a frame
    # then the scene's model at the other interpolations (G, F)
    assert {u[2] for f in firsts[2:4] for u in f if u[0] == "shading"} == {"gouraud", "flat"}
    # each item adds a use: none is a repeat
    seen = set()
    for item in items:
        assert not item.uses <= seen
        seen |= item.uses


def test_the_lab_order_draws_the_clipping_set_up_that_the_scene_itself_does_not(monkeypatch):
    """The set-up with clipping is a kernel of its own (pipeline/setup.py), which the
    default scene never runs: one warm-up item draws a frame that runs it."""
    from shadelab.pipeline import Renderer, setup

    items = [item for item in lab_order(Scene.default()) if ("clipping",) in item.uses]
    assert len(items) == 1
    ran = []
    real = setup.run_shared
    monkeypatch.setattr(setup, "run_shared", lambda kernel, *args: (ran.append(kernel), real(kernel, *args))[1])
    for scene, runs, not_runs in ((items[0].scene, setup._assemble, setup._assemble_unclipped),
                                  (Scene.default(), setup._assemble_unclipped, setup._assemble)):
        ran.clear()
        Renderer().render(scene.updated({"tessellation.segments": 16}), 16, 12)
        assert runs in ran and not_runs not in ran


def test_a_compile_is_counted_in_the_thread_that_compiles_it():
    import numba

    @numba.njit
    def fresh(x):  # never compiled before this test
        return x * 2.5 + 1.0

    other = {}

    def compile_there():
        with CompileWatch() as w:
            fresh(3.0)
        other["here"], other["anywhere"] = w.here, w.anywhere

    with CompileWatch() as mine:
        t = threading.Thread(target=compile_there)
        t.start()
        t.join()
    assert other["here"] >= 1 and other["anywhere"] >= 1
    assert mine.here == 0 and mine.anywhere >= 1
    with CompileWatch() as again:
        fresh(4.0)  # compiled: runs at once
    assert again.here == 0


def _fresh_kernel():
    """A numba function never compiled before: calling it compiles, in the calling thread."""
    import numba

    salt = time.perf_counter_ns()
    return numba.njit(eval(f"lambda x: x * {salt % 1000 + 1.5} + 1.0"))


class _Gate:
    """Holds the render thread's next frame until released, and has it compile a kernel
    first (a compile that takes long, as a first use's does)."""

    def __init__(self, renderer, monkeypatch):
        self.release, self.entered = threading.Event(), threading.Event()
        original = renderer.render_frame  # what the render worker draws a frame with
        kernel = _fresh_kernel()

        def render_frame(*args, **kwargs):
            self.entered.set()
            self.release.wait(20)
            kernel(2.0)  # compiles (the first call only)
            return original(*args, **kwargs)
        monkeypatch.setattr(renderer, "render_frame", render_frame)


def test_a_frame_that_waits_for_kernels_shows_the_preparation_overlay_and_no_frame_time(window, qtbot, monkeypatch):
    assert window.viewport.waiting is None and window.viewport.preparation is None
    gate = _Gate(window.worker.renderer, monkeypatch)
    model = "lambert"
    assert window.ready_uses.missing(uses_of(window.scene.updated({"material.model": model})))
    qtbot.keyClick(window.viewport, Qt.Key_1)
    assert gate.entered.wait(10)
    # Past the notice delay the overlay names what is compiled, over the old frame.
    qtbot.waitUntil(lambda: window.viewport.waiting is not None, timeout=3000)
    lines = window.viewport.waiting.lines()
    assert "Lambert model" in lines[1] and "rendering kernels" in lines[0]
    assert "Lambert" in window.state_label.text()
    gate.release.set()
    qtbot.waitUntil(lambda: window.viewport.waiting is None, timeout=20000)
    text = window.state_label.text()
    assert "no frame time" in text and "frames/s" not in text
    # The next frame of the same kernels is ready at once: timed, no overlay.
    assert not window.ready_uses.missing(uses_of(window.scene, 1, window.viewport.show_light))
    window.apply({"light.position": [1.0, 2.0, 3.0]})
    assert window.render_now()
    assert "ms to render" in window.state_label.text() and window.viewport.waiting is None


def test_a_frame_that_compiles_a_kernel_no_use_foresaw_shows_the_overlay_too(window, qtbot, monkeypatch):
    """A frame whose uses were all drawn before may still compile (the torus hull's tube
    normal, a first edge-on polygon's planes, the set-up's clipping before its warm-up):
    the render thread's compile event tells the window, which shows the same overlay once
    the frame is late, naming the kernel, and reports no frame time. Without the render
    worker's ``compiling`` signal the overlay never shows and the wait fails."""
    release, entered = threading.Event(), threading.Event()
    original, kernel = window.worker.renderer.render_frame, _fresh_kernel()

    def render_frame(*args, **kwargs):
        kernel(2.0)  # compiles here, in the render thread, at the frame's start
        entered.set()
        release.wait(20)  # a compile that takes long
        return original(*args, **kwargs)

    monkeypatch.setattr(window.worker.renderer, "render_frame", render_frame)
    window.apply({"light.position": [1.2, 2.0, 3.0]})  # nothing a use would call new
    assert not window.kernels.ready_uses.missing(uses_of(window.scene, 1, window.viewport.show_light))
    assert entered.wait(10)
    qtbot.waitUntil(lambda: window.viewport.waiting is not None, timeout=3000)
    lines = window.viewport.waiting.lines()
    assert "rendering kernels" in lines[0] and "a kernel this frame uses first (<lambda>)" in lines[1], lines
    release.set()
    qtbot.waitUntil(lambda: window.viewport.waiting is None, timeout=20000)
    text = window.state_label.text()
    assert "no frame time" in text and "frames/s" not in text
    monkeypatch.setattr(window.worker.renderer, "render_frame", original)
    window.apply({"light.position": [1.4, 2.0, 3.0]})  # compiles nothing: no overlay, timed
    assert window.render_now()
    assert "ms to render" in window.state_label.text() and window.viewport.waiting is None


def test_a_compiled_frame_is_not_a_frame_time_for_the_sizer(window, monkeypatch):
    """The FrameSizer is told only of frames that compiled nothing: a frame whose render
    compiles a kernel (counted by numba's compile events in the render thread) is not."""
    seen = []
    monkeypatch.setattr(window.sizer, "observe", lambda *a: seen.append(a))
    # Listened to before the kernel goes in: a refinement of the fixture's frame may still
    # be drawing in the render thread, and its next strip then compiles the kernel (whose
    # result came before the listener, once, on a loaded machine: no frame seemed compiled).
    results = []
    window.worker.finished.connect(results.append)
    original, kernel = window.worker.renderer.render_frame, _fresh_kernel()
    monkeypatch.setattr(window.worker.renderer, "render_frame", lambda *a, **k: (kernel(1.0), original(*a, **k))[1])
    window.apply({"material.model": "blinn_phong"})
    assert window.render_now()
    compiled = [r for r in results if r.compiled]
    assert len(compiled) == 1  # the kernel compiles once, in the frame that first calls it
    window.apply({"light.position": [1.5, 2.0, 3.0]})
    assert window.render_now()
    assert seen  # frames that compiled nothing are told of
    assert all(ms != compiled[0].ms for _, _, ms in seen)  # the compiled one is not


@pytest.mark.slow
def test_the_background_warm_up_makes_every_session_key_ready(qtbot, monkeypatch):
    """With the warm-up on: the first frame leaves the marker out until its kernels are
    drawn, then every model and interpolation key is drawn without waiting or compiling."""
    monkeypatch.setattr(MainWindow, "background_warmup", True)
    from shadelab.pipeline import work_queue
    from shadelab.viewer import background_warmup

    parallel = []  # the last step's launches (compiled by tests/test_parallel_launch.py alone, not here)
    monkeypatch.setattr(background_warmup, "compile_parallel", lambda launches: parallel.extend(launches))
    w = MainWindow(Scene.default().updated({"tessellation.segments": 32}))
    qtbot.addWidget(w)
    w.show()
    qtbot.waitExposed(w)
    try:
        assert w.render_now()
        qtbot.waitUntil(lambda: w.warmup.finished, timeout=300000)
        # the parallel launches after the scene's items; then the torus hull's and their launches
        assert w.warmup.done == w.warmup.total == len(lab_order(w.scene)) + 1 + len(field_items(w.scene)) + 1
        # every launch of the session's passes has its twin asked for, or found it in the disk cache
        made = work_queue.launches()
        assert {launch.kernel.py_func.__name__ for launch in made} >= {"_vertex_stage", "rasterize_bands",
                                                                       "shade_chunks", "shade_interpolated_rows"}
        assert all(launch.parallel is not None or launch in parallel for launch in made)
        assert ("light marker",) in w.ready_uses
        # T first (the scene's model's term views are warmed), then the keys of the View menu
        for key in (Qt.Key_T, Qt.Key_T, Qt.Key_G, Qt.Key_F, Qt.Key_2, Qt.Key_3, Qt.Key_4, Qt.Key_1, Qt.Key_W):
            if key == Qt.Key_G:
                w.apply({"render.show": "colour"})
            qtbot.keyClick(w.viewport, key)
            assert w.render_now()
            result = w._state_of[0]
            assert not result.request.waits_for and not result.compiled, key  # ready, nothing compiled
            assert w.viewport.waiting is None and "no frame time" not in w.state_label.text()
        # the torus hull per pixel, whose tube field is a pass of its own, was drawn too
        w.apply({"render.show": "colour", "render.mode": "shaded", "render.shading": "phong",
                 "body.preset": "torus_hull"})
        assert w.render_now()
        result = w._state_of[0]
        assert not result.compiled and w.viewport.waiting is None
    finally:
        w.dirty = False
        w.close()


# ---- 2. comparisons of the shading only ----------------------------------------------------

def _measured(window, qtbot):
    ref = window.reference
    qtbot.waitUntil(lambda: ref.measures is not None, timeout=20000)
    return ref.measures


def test_an_unchanged_scene_compares_identical_after_refinement_and_with_the_marker(window, qtbot):
    assert window.viewport.show_light
    assert window.render_now(refined=True)  # a 3 x 3 frame with the marker on screen
    assert window.shown_level == 3
    window.reference.pin()
    assert window.render_now()
    psnr, de_mean, de_max = _measured(window, qtbot)
    assert psnr is None and de_mean == 0.0 and de_max == 0.0
    assert "identical" in window.reference.status.text()
    for _ in range(2):  # L twice: the marker is no part of either image
        qtbot.keyClick(window.viewport, Qt.Key_L)
        assert window.render_now()
        assert _measured(window, qtbot)[0] is None
    assert np.array_equal(window.reference.live, window.reference.pinned)


def test_the_light_marker_does_not_move_the_measures(window, qtbot):
    window.reference.pin()
    qtbot.keyClick(window.viewport, Qt.Key_3)  # Blinn-Phong against the pinned Cook-Torrance
    assert window.render_now()
    shown = _measured(window, qtbot)
    assert shown[0] is not None and shown[0] < 60
    qtbot.keyClick(window.viewport, Qt.Key_L)  # marker off
    assert window.render_now()
    hidden = _measured(window, qtbot)
    assert hidden == shown


def test_d_without_a_reference_says_why_and_ticks_nothing(window, qtbot):
    qtbot.keyClick(window.viewport, Qt.Key_D)
    assert not window.reference.difference.isChecked()
    assert "none is pinned" in window.statusBar().currentMessage()
    window.reference.pin()
    assert window.render_now()
    qtbot.keyClick(window.viewport, Qt.Key_D)
    assert window.reference.difference.isChecked()
    # an unchanged scene: the map is all black, not the viewport gone black by accident
    assert window.reference.difference_top == 1 and "1 levels" in window.reference.legend.text()


def test_the_picture_names_the_live_side_left_of_the_wipe_line_and_the_reference_right(window, qtbot):
    ref = window.reference
    ref.pin()
    qtbot.keyClick(window.viewport, Qt.Key_1)  # a different picture live
    assert window.render_now()
    vp = window.viewport
    width = lambda text: 8 * len(text)
    for value in (400, 500, 600):
        ref.split.setValue(value)
        column = int(round(value / 1000 * ref.pinned.shape[1]))  # where wipe_image puts the line
        line = column * vp.width() / ref.pinned.shape[1]
        labels = dict(ref.wipe_labels(vp.width(), vp.height(), width))
        assert set(labels) == {"live", "reference"}
        assert labels["live"].right() <= line <= labels["reference"].left()
        # and it is the live picture left of the line, the pinned one right of it
        assert np.array_equal(ref.shown[:, column - 1], ref.live[:, column - 1])
        assert np.array_equal(ref.shown[:, column + 1], ref.pinned[:, column + 1])
    ref.split.setValue(0)  # the reference fills the view: only it is named
    assert [t for t, _ in ref.wipe_labels(vp.width(), vp.height(), width)] == ["reference"]
    ref.difference.setChecked(True)  # the difference map has no sides
    assert ref.wipe_labels(vp.width(), vp.height(), width) == []
    ref.difference.setChecked(False)
    ref.split.setValue(500)
    labels = dict(ref.wipe_labels(vp.width(), vp.height(), vp.fontMetrics().horizontalAdvance))
    grabbed = vp.grab().toImage()  # the overlay dims the picture under each word
    for text, rect in labels.items():
        x, y = int(rect.left()) + 1, int(rect.top()) + 1  # inside the box, clear of the word
        scale = ref.shown.shape[1] / vp.width()
        under = ref.shown[int(y * scale), int(x * scale)]
        assert grabbed.pixelColor(x, y).red() < 0.8 * under[0] + 1, text


def test_the_wipe_labels_name_what_each_end_of_the_slider_shows(window, qtbot):
    ref = window.reference
    ref.pin()
    qtbot.keyClick(window.viewport, Qt.Key_1)
    assert window.render_now()
    left, right = ref.split_labels
    bar = ref.toolbar
    assert bar.widgetForAction(bar.actions()[2]) is left and bar.widgetForAction(bar.actions()[4]) is right
    ref.split.setValue(ref.split.maximum())
    assert np.array_equal(ref.shown, ref.live) and "live" in right.text()
    ref.split.setValue(ref.split.minimum())
    assert np.array_equal(ref.shown, ref.pinned) and "reference" in left.text()


# ---- 3. the missing-library message --------------------------------------------------------

def test_debian_packages_are_named_after_the_libraries_sonames():
    # Debian / Ubuntu (bookworm, jammy) package names of Qt 6's xcb plugin's libraries
    assert display.debian_packages(["libxcb-icccm.so.4", "libxcb-cursor.so.0", "libxkbcommon-x11.so.0",
                                    "libxcb-render-util.so.0", "libxcb-keysyms.so.1", "libxcb-image.so.0",
                                    "libdbus-1.so.3", "libxcb-icccm.so.4"]) == [
        "libxcb-icccm4", "libxcb-cursor0", "libxkbcommon-x11-0", "libxcb-render-util0", "libxcb-keysyms1",
        "libxcb-image0", "libdbus-1-3"]


def test_missing_qt_libraries_are_named_with_their_packages_and_one_apt_get_line(monkeypatch):
    class Run:
        returncode = 1
        stderr = ("qt.core.library: Cannot load library libqxcb.so: (libxcb-icccm.so.4: cannot open shared "
                  "object file: No such file or directory)")
    monkeypatch.setattr(display.subprocess, "run", lambda *a, **k: Run())
    monkeypatch.setattr(display, "missing_xcb_libraries", lambda: ["libxcb-icccm.so.4", "libxcb-cursor.so.0"])
    why = display._qt_starts({})
    assert isinstance(why, display.MissingLibraries) and "\n" not in why
    assert why.count("apt-get install") == 1
    assert why.endswith("sudo apt-get install libxcb-icccm4 libxcb-cursor0")
    from shadelab.errors import SceneError
    from shadelab.viewer import app
    monkeypatch.setattr(app, "display_problem", lambda: why)
    with pytest.raises(SceneError) as e:
        app.run_viewer(Scene.default())
    assert "xvfb-run" not in str(e.value) and "apt-get install libxcb-icccm4 libxcb-cursor0" in str(e.value)


def test_the_error_line_keeps_every_missing_library_and_the_whole_apt_get_command(monkeypatch):
    """Six missing libraries (what a fresh Debian lacked): the one printed line names every
    one and ends with the whole command (the 200-character guard cut both out of it)."""
    from shadelab.errors import error_line
    six = ["libxcb-cursor.so.0", "libxcb-icccm.so.4", "libxcb-image.so.0", "libxcb-keysyms.so.1",
           "libxcb-render-util.so.0", "libxkbcommon-x11.so.0"]
    monkeypatch.setattr(display, "missing_xcb_libraries", lambda: six)
    line = error_line("shadelab: error: ", str(display._missing_message(six[0])))
    assert "\n" not in line and "…" not in line
    assert all(name in line for name in six)
    assert line.endswith("sudo apt-get install libxcb-cursor0 libxcb-icccm4 libxcb-image0 libxcb-keysyms1 "
                         "libxcb-render-util0 libxkbcommon-x11-0")
    assert "xvfb-run" not in line and "shadelab render" in line
    # any other long line is still cut to its limit
    assert "…" in error_line("shadelab: error: ", "x" * 400)


def test_ldd_lists_every_missing_library_of_the_plugin(monkeypatch, tmp_path):
    import PySide6

    class Run:
        stdout = ("\tlibQt6Gui.so.6 => /x/libQt6Gui.so.6 (0x1)\n\tlibxcb-icccm.so.4 => not found\n"
                  "\tlibxcb-cursor.so.0 => not found\n")
    calls = []
    monkeypatch.setattr(display.subprocess, "run", lambda args, **k: calls.append(args) or Run())
    found = display.missing_xcb_libraries()
    if not calls:
        pytest.skip(f"no xcb plugin in {PySide6.__file__}")
    assert found == ["libxcb-icccm.so.4", "libxcb-cursor.so.0"]


# ---- 4. handling ---------------------------------------------------------------------------

def test_the_wheel_over_the_unfocused_accuracy_combo_scrolls_the_panel(window, qtbot):
    window.resize(900, 420)
    qtbot.waitUntil(lambda: window.panel.verticalScrollBar().maximum() > 0, timeout=2000)
    window.apply({"tessellation.tolerance": 0.002})  # "by tolerance": a wheel down would pick "segments"
    window.viewport.setFocus()
    combo = window.panel.accuracy
    bar = window.panel.verticalScrollBar()
    bar.setValue(0)
    before = dict(window.scene.values)
    assert combo.currentText() == "tolerance"
    for _ in range(3):
        wheel(combo, -1)
    assert window.scene.values == before and combo.currentText() == "tolerance"
    assert bar.value() > 0 and not combo.hasFocus()
    for box in window.panel.findChildren(NumberBox):  # every field is wheel-safe the same way
        assert box.focusPolicy() == Qt.StrongFocus


def test_the_wheel_over_every_unfocused_editor_changes_nothing(window, qtbot):
    """Every spin box and combo box of the panel, of the Body dock and of the Plots dock, one by one, gets
    wheel notches both ways while the viewport has the focus: no value, no scene key moves
    (the panel scrolls instead: the test above)."""
    from PySide6.QtWidgets import QAbstractSpinBox, QComboBox
    window.resize(900, 420)
    window.body_chooser.parentWidget().show()  # the Body dock's tab, so its combos are shown
    window.body_chooser.parentWidget().raise_()
    window.plots.show()  # the Plots dock's own combo (this model / all models) too
    window.plots.raise_()
    editors = [w for w in window.panel.findChildren(QAbstractSpinBox) + window.panel.findChildren(QComboBox)
               + window.body_chooser.findChildren(QComboBox) + window.plots.findChildren(QComboBox)]
    assert len(editors) > 30 and window.plots.models in editors
    before = dict(window.scene.values)
    for editor in editors:
        window.viewport.setFocus()
        shown = editor.text() if isinstance(editor, QAbstractSpinBox) else editor.currentText()
        for notches in (-1, 2, -1):
            wheel(editor, notches)
            if isinstance(editor, QAbstractSpinBox):
                wheel(editor.lineEdit(), notches)
        now = editor.text() if isinstance(editor, QAbstractSpinBox) else editor.currentText()
        assert now == shown and not editor.hasFocus(), (editor.toolTip()[:40], shown, now)
    assert window.scene.values == before


def test_a_temporary_status_message_has_room_for_its_whole_text(window, qtbot, monkeypatch):
    from shadelab.viewer import documents
    monkeypatch.setattr(documents.ExportImageDialog, "exec", lambda self: QDialog.Rejected)
    window.docs.export_image()
    bar = window.statusBar()
    text = bar.currentMessage()
    assert text == "Export image cancelled"
    QApplication.processEvents()
    assert not window.state_label.isVisible()  # the message is shown in its place
    permanent = sum(w.width() for w in (window.refusal_label, window.reference.status) if w.isVisible())
    assert bar.width() - permanent >= bar.fontMetrics().horizontalAdvance(text)
    # Frames that come in meanwhile (their state line updated) leave it on screen, whole.
    for x in (1.0, 2.0):
        window.apply({"light.position": [x, 2.0, 3.0]})
        assert window.render_now()
    QApplication.processEvents()
    assert bar.currentMessage() == text and not window.state_label.isVisible()


def test_ctrl_shift_click_pins_a_probe_and_f1_lists_it(window, qtbot):
    from PySide6.QtCore import QEvent
    from PySide6.QtGui import QMouseEvent
    vp = window.viewport
    centre = QPointF(vp.width() / 2, vp.height() / 2)
    mods = Qt.ControlModifier | Qt.ShiftModifier
    for kind, buttons in ((QEvent.MouseButtonPress, Qt.LeftButton), (QEvent.MouseButtonRelease, Qt.NoButton)):
        QApplication.sendEvent(vp, QMouseEvent(kind, centre, QPointF(vp.mapToGlobal(centre.toPoint())),
                                               Qt.LeftButton, buttons, mods))
    qtbot.waitUntil(lambda: window.probe.record is not None, timeout=30000)
    assert window.probe.record["hit"] and window.probe.p_model is not None
    assert window.scene["light.position"] == Scene.default()["light.position"]  # not a light drag
    assert "Ctrl+Shift+click" in window.menus.controls_html()


def test_the_window_shrinks_to_800_by_500_with_every_dock_and_toolbar_open(window, qtbot):
    """Every dock and toolbar shown (the Body dock tabbed with the parameters, as it
    starts): the window still takes 800 x 500, and the view keeps a usable picture."""
    from PySide6.QtWidgets import QDockWidget, QToolBar
    docks = window.findChildren(QDockWidget)
    bars = window.findChildren(QToolBar)
    assert {d.objectName() for d in docks} >= {"parameters", "body_chooser", "plots", "probe", "legend"}
    for widget in docks + bars:
        widget.show()
    window.resize(800, 500)
    QApplication.processEvents()
    qtbot.waitUntil(lambda: window.width() <= 800 and window.height() <= 500, timeout=3000)
    assert window.minimumSizeHint().width() <= 800 and window.minimumSizeHint().height() <= 500
    assert all(not d.isHidden() for d in docks) and all(b.isVisible() for b in bars)
    assert window.viewport.width() >= 320 and window.viewport.height() >= 200


def test_at_the_default_size_every_number_in_the_panel_is_shown_whole(qtbot):
    from viewer_support import shown_window
    with shown_window(qtbot, Scene.default().updated({"tessellation.segments": 32}), size=(1200, 800)) as w:
        assert (w.width(), w.height()) == (1200, 800)  # the default (offscreen, the screen is smaller)
        # numbers as a drag leaves them: six significant digits, signs
        w.apply({"object.rotation": [-123.457, 89.9999, -0.000123457], "light.position": [-12.3457, 3.14159, 27.1828],
                 "object.translation": [-0.123457, 0.654321, -1.23457]})
        QApplication.processEvents()
        cut = []
        for box in w.panel.findChildren(NumberBox):
            edit = box.lineEdit()
            need = edit.fontMetrics().horizontalAdvance(edit.text())
            if box.isVisible() and edit.width() < need + 2:
                cut.append((edit.text(), edit.width(), need))
        # the colour values on their buttons and the combo boxes' choices, and a refusal's
        # reason (it wraps: every line of it within the panel)
        from PySide6.QtWidgets import QComboBox, QPushButton
        for button in w.panel.findChildren(QPushButton):
            if button.isVisible() and button.width() < button.fontMetrics().horizontalAdvance(button.text()) + 8:
                cut.append((button.text(), button.width()))
        for combo in w.panel.findChildren(QComboBox):
            need = combo.fontMetrics().horizontalAdvance(combo.currentText()) + 24  # the arrow's room
            if combo.isVisible() and combo.width() < need:
                cut.append((combo.currentText(), combo.width(), need))
        assert cut == []
        w.apply({"body.a": -1.0}, from_panel=True)
        error = w.panel.editors["body.a"].error
        qtbot.waitUntil(error.isVisible, timeout=5000)
        assert error.wordWrap() and "must be" in error.text()
        # once laid out: within the panel, every line of it shown
        right = lambda: error.mapTo(w.panel.viewport(), error.rect().topRight()).x()
        qtbot.waitUntil(lambda: right() <= w.panel.viewport().width()
                        and error.height() >= error.heightForWidth(error.width()) - 1, timeout=5000)


def test_1e400_reaches_the_scene_and_is_refused_with_its_reason(window, qtbot):
    box = focus_field(window, qtbot, "body.a")
    type_into(qtbot, box, "1e400")
    assert window.scene["body.a"] == 1.0
    reason = window.refused.get("body.a")
    assert reason is not None and "inf" in reason and "finite" in reason
    assert box.lineEdit().text() == "1e400"  # kept as typed, marked
    assert window.panel.editors["body.a"].error.text() == reason
    vector = focus_field(window, qtbot, "light.position", 1)
    type_into(qtbot, vector, "-1e999")
    assert "light.position" in window.refused and window.scene["light.position"] == Scene.default()["light.position"]


def test_shift_l_and_r_after_save_as_go_back_to_the_saved_scene(window, qtbot, tmp_path, monkeypatch):
    path = tmp_path / "mine.toml"
    monkeypatch.setattr(QFileDialog, "getSaveFileName", lambda *a, **k: (str(path), ""))
    window.apply({"light.position": [2.0, 1.0, 4.0], "object.scale": 0.7})
    assert window.docs.save_scene_as()
    window.apply({"light.position": [-3.0, 0.0, 2.0], "object.scale": 1.3})
    qtbot.keyClick(window.viewport, Qt.Key_L, Qt.ShiftModifier)
    assert window.scene["light.position"] == (2.0, 1.0, 4.0)
    qtbot.keyClick(window.viewport, Qt.Key_R)
    assert window.scene["object.scale"] == 0.7


def test_save_and_save_as_keep_the_report_table_of_the_opened_file(window, qtbot, tmp_path, monkeypatch):
    """The [report] table (the title page's student, group, ...) is not part of the scene,
    but it is the student's: Save and Save As write it back, edited scene around it."""
    import tomllib

    opened = tmp_path / "variant.toml"
    report = {"student": "Иванов И. И.", "group": "ИУ7-55Б", "variant": "3"}
    text = Scene.default().to_toml() + '\n[report]\n' + "".join(f'{k} = "{v}"\n' for k, v in report.items())
    opened.write_text(text, encoding="utf-8")
    window.docs.open_scene(str(opened))
    window.apply({"object.scale": 0.7})
    assert window.docs.save_scene()
    saved = tomllib.loads(opened.read_text(encoding="utf-8"))
    assert saved["report"] == report and saved["object"]["scale"] == 0.7
    other = tmp_path / "copy.toml"
    monkeypatch.setattr(QFileDialog, "getSaveFileName", lambda *a, **k: (str(other), ""))
    window.apply({"object.scale": 0.9})
    assert window.docs.save_scene_as()
    saved = tomllib.loads(other.read_text(encoding="utf-8"))
    assert saved["report"] == report and saved["object"]["scale"] == 0.9
    assert Scene.load(other)["object.scale"] == 0.9  # and the file still opens as a scene


def test_view_panels_lists_every_dock_and_brings_a_closed_one_back(window, qtbot):
    from PySide6.QtWidgets import QDockWidget, QToolBar
    entries = {a.text().replace("&", ""): a for a in window.menus.panels_menu.actions()}
    assert {"Parameters", "Body", "Plots", "Probe", "Legend", "Compare"} <= set(entries)
    every = window.findChildren(QDockWidget) + window.findChildren(QToolBar)
    assert {w.toggleViewAction() for w in every} <= set(window.menus.panels_menu.actions())
    window.plots.close()
    assert not window.plots.isVisible()
    entries["Plots"].trigger()
    assert window.plots.isVisible()
    window.parameters_dock.close()
    entries["Parameters"].trigger()
    assert window.parameters_dock.isVisible()


def test_file_new_opens_the_default_scene_untitled(window, qtbot, monkeypatch):
    window.apply({"body.a": 0.4})
    asked = []
    monkeypatch.setattr(QMessageBox, "question", lambda *a, **k: asked.append(1) or QMessageBox.Discard)
    new = next(a for a in window.menus.all if a.text().replace("&", "") == "New scene")
    new.trigger()
    assert asked == [1]  # the unsaved change was asked about
    assert window.scene == Scene.default() and window.path is None and not window.dirty


def test_the_status_line_of_a_term_view_names_the_view(window, qtbot):
    qtbot.keyClick(window.viewport, Qt.Key_T)
    assert window.render_now()
    text = window.state_label.text()
    assert text.startswith(f"term view {SHOWS[1]}") and "Shaded" not in text


def test_the_frame_rate_is_frames_put_on_screen_over_the_last_second(window, monkeypatch):
    """frame_rate() against the closed form (n - 1) / span over the frames of the last
    second, for shown-at times made up here (frames older than a second left out)."""
    from shadelab.viewer import window as window_module
    now = 1000.0
    monkeypatch.setattr(window_module.time, "monotonic", lambda: now)
    window._shown_at.clear()
    assert window.frame_rate() is None  # no frame: no rate
    window._shown_at.extend([now - 3.0, now - 1.5] + [now - 0.9 + 0.05 * k for k in range(15)])
    # 15 frames in the last second, 0.05 s apart: 20 frames a second (the old two left out)
    assert window.frame_rate() == pytest.approx(20.0, rel=1e-9)
    window._shown_at.clear()
    window._shown_at.extend([now - 0.5])
    assert window.frame_rate() is None  # one frame has no rate


def test_the_status_line_gives_frames_on_screen_during_a_gesture_and_no_fps(window, qtbot, monkeypatch):
    import itertools
    from shadelab.viewer import window as window_module
    # A clock of its own (a millisecond a reading), so that the gesture's frames fall within
    # the rate's one-second window however slowly the loaded machine draws them.
    ticks = itertools.count()
    monkeypatch.setattr(window_module.time, "monotonic", lambda: 1000.0 + 0.001 * next(ticks))
    text = window.state_label.text()
    assert "ms to render" in text and "fps" not in text and "frames/s" not in text  # at rest
    vp = window.viewport
    lines = []
    vp.interacting = True  # a gesture under way (the settle timer would end it between frames)
    window._gesture_refresh.setInterval(0)  # the status line of every gesture frame
    try:
        for k in range(12):
            window.apply_drag_step({"object.rotation": [-60.0 + 2 * k, 10.0, 20.0]})
            assert window.render_now()
            QApplication.processEvents()
            lines.append(window.state_label.text())
        # from the second gesture frame on, the rate of frames put on screen; never "fps"
        assert all("frames/s on screen" in line for line in lines[2:]), lines
        assert all("fps" not in line for line in lines)
    finally:
        vp.interacting = False
        window._gesture_refresh.setInterval(100)
    assert window.render_now()
    assert "frames/s" not in window.state_label.text()  # at rest: the render time only


def test_the_probe_arrows_follow_the_pinned_point_during_a_drag(window, qtbot, monkeypatch):
    """The probe falls behind (as during a fast drag): the arrows are still drawn, at the
    pinned point as the frame on screen places it, with the vectors that frame's probe
    gives there (an independent probe_pixel of the new frame, at the point's pixel)."""
    from shadelab.linalg import window_from_ndc
    from shadelab.pipeline import Renderer
    from shadelab.probe import probe_pixel
    from shadelab.viewer import probe_dock
    vp = window.viewport
    probe = window.probe
    probe.pin_at(QPointF(vp.width() / 2, vp.height() / 2))
    # (the first probe compiles the float buffers' kernels: minutes on the loaded VM, cold)
    qtbot.waitUntil(lambda: probe.record is not None and probe.arrows_current(), timeout=180000)
    assert probe.record["hit"] and not probe.hidden
    before = dict(probe.record)
    monkeypatch.setattr(probe.worker, "submit", lambda job: None)  # no probe of the new frames
    send_drag(vp, Qt.LeftButton, (vp.width() / 2, vp.height() / 2), (vp.width() / 2 + 40, vp.height() / 2 - 25))
    settle(window, qtbot)
    shown = window.last_frame
    assert not probe.arrows_current() and probe.record["position"] == before["position"]
    drawn = []
    monkeypatch.setattr(probe_dock, "draw_probe", lambda painter, frame, record, w, h, hidden:
                        drawn.append((frame, record)))
    vp.grab()  # paints the overlays
    assert len(drawn) == 1 and drawn[0][0] is shown
    arrows = drawn[0][1]
    # The exact probe of the frame on screen at the pixel the pinned point falls on.
    p_world = shown.world_from_model @ np.array([*probe.p_model, 1.0])
    c = shown.clip_from_world @ p_world
    w, h = vp.full_size()
    x, y, _ = window_from_ndc(c[0] / c[3], c[1] / c[3], c[2] / c[3], w, h)
    exact, _ = probe_pixel(Renderer(), Renderer().frame_for(window.scene, w, h), int(x), int(y))
    assert exact["hit"]
    assert np.allclose(arrows["position"], p_world[:3], atol=1e-12)
    assert np.linalg.norm(np.asarray(exact["position"]) - p_world[:3]) < 0.02  # a pixel's width away at most
    # (within 0.005: the exact probe is of the pixel's centre, up to 0.7 px from the point;
    # the record made before the drag is 0.02-0.6 off in every one of them)
    for key in ("normal", "L", "V", "H", "R"):
        assert np.allclose(arrows[key], exact[key], atol=0.005), (key, arrows[key], exact[key])
        assert not np.allclose(before[key], exact[key], atol=0.005), key  # the drag moved them all


def test_the_export_dialog_offers_the_last_size_and_supersampling_again(window, tmp_path, monkeypatch):
    from shadelab.viewer import documents
    offered = []

    def exec_(dialog):
        offered.append((dialog.width_box.value(), dialog.ssaa_box.value()))
        dialog.keep.setChecked(False)
        dialog.width_box.setValue(640)
        dialog.height_box.setValue(360)
        dialog.ssaa_box.setValue(3)
        return QDialog.Accepted
    monkeypatch.setattr(documents.ExportImageDialog, "exec", exec_)
    monkeypatch.setattr(window.docs, "_export_path", lambda *a: str(tmp_path / "x.png"))
    monkeypatch.setattr(documents, "export_image", lambda *a: True)
    window.docs.export_image()
    window.docs.export_image()
    assert offered[0] == (Scene.default()["render.width"], Scene.default()["render.ssaa"])
    assert offered[1] == (640, 3)


def test_the_default_mesh_name_is_a_gltf_binary(window, monkeypatch):
    started = []
    monkeypatch.setattr(QFileDialog, "getSaveFileName", lambda parent, title, start, filters: started.append(start)
                        or ("", ""))
    window.docs.export_mesh()
    assert started[0].endswith("cone.glb")


def test_the_plots_dock_says_computing_and_names_the_model_it_draws(window, qtbot):
    plots = window.plots
    # The note as the request leaves for the worker. Read in a slot connected after the
    # dock's own, so it runs straight after _compute, before the worker's queued answer can
    # be delivered: waiting for the transient text by polling missed it whenever Lambert's
    # curves (memoised) came back within one poll.
    asked = []
    plots._timer.timeout.connect(lambda: asked.append(plots.note.text()))
    qtbot.keyClick(window.viewport, Qt.Key_1)
    assert window.render_now()
    assert plots.wait_drawn()
    assert asked and asked[-1].startswith("computing") and "Lambert" in asked[-1]
    note = plots.note.text()
    assert "Lambert" in note and "beckmann" not in note and "Cook-Torrance" not in note
    assert "S = 0" in note and max(max(v) for v in plots.lobe_curves.values()) == 0.0  # why the curves lie flat


def test_the_plots_header_of_a_model_file_names_the_file_and_its_values():
    """A model file's curves are headed by the file and the values drawn, not by the
    Cook-Torrance parameters the material also holds."""
    from pathlib import Path

    from shadelab.viewer.plots_dock import model_header

    example = Path(__file__).resolve().parents[1] / "examples" / "blinn_phong_model.py"
    material = Scene.default().updated({"material.model": "user", "material.user_model": str(example),
                                        "material.user.b": 12.5}).material()
    header = model_header(material, ["user"])
    assert header == "model file blinn_phong_model.py, b 12.5"
    assert "Cook-Torrance" not in model_header(material, ["user", "phong"])


def test_the_colour_dialog_opens_beside_the_picture():
    avoid = QRect(300, 100, 600, 500)
    screen = QRect(0, 0, 1600, 1000)
    p = place_beside(QSize(500, 400), avoid, screen)
    assert not QRect(p, QSize(500, 400)).intersects(avoid) and screen.contains(QRect(p, QSize(500, 400)))
    p = place_beside(QSize(500, 400), QRect(0, 0, 1600, 560), screen)  # only below is clear
    assert p.y() >= 560
    p = place_beside(QSize(500, 400), QRect(0, 0, 1600, 1000), screen)  # none is: still on screen
    assert screen.contains(QRect(p, QSize(500, 400)))


def test_the_colour_dialog_of_the_panel_is_placed_off_the_viewport(window, qtbot):
    window.resize(700, 500)
    editor = window.panel.editors["material.diffuse"]
    editor.pick()
    dialog = editor.dialog
    qtbot.waitUntil(dialog.isVisible, timeout=3000)
    vp = window.viewport
    avoid = QRect(vp.mapToGlobal(QPoint(0, 0)), vp.size())
    screen = window.screen().availableGeometry()
    expected = place_beside(dialog.frameGeometry().size().expandedTo(dialog.sizeHint()), avoid, screen)
    assert dialog.pos() == expected
    dialog.reject()


def test_log_legend_labels_keep_apart():
    for lo, hi in ((0.02, 1.65), (0.9, 1.2e3), (1e-6, 0.011), (0.5, 1.05)):
        positions = [t for t, _ in _ticks(Legend("t", "", lo, hi, "log", "magma"))]
        gaps = np.diff(sorted(positions))
        assert gaps.min() >= 0.1 - 1e-12, (lo, hi, positions)


def test_the_light_marker_of_a_reduced_frame_is_a_yellow_disc_not_a_black_square(window):
    from shadelab.pipeline import Renderer
    scene = window.scene
    r = Renderer()
    w, h = 200, 150
    for factor in (1.0, 0.25):
        image = r.render(scene, w, h, light_marker=factor)
        plain = r.render(scene, w, h)
        marked = np.abs(image.astype(int) - plain.astype(int)).max(axis=2) > 0
        frame = r.frame_for(scene, w, h, light_marker=factor)
        c = frame.clip_from_world @ np.array([*frame.light.position, 1.0])
        from shadelab.linalg import window_from_ndc
        x, y, _ = window_from_ndc(c[0] / c[3], c[1] / c[3], c[2] / c[3], w, h)
        half = 1 if factor == 1.0 else 0  # the middle 3 x 3 pixels at full size, the middle one at 1/4
        disc = image[int(y) - half:int(y) + half + 1, int(x) - half:int(x) + half + 1].reshape(-1, 3)
        assert marked[int(y), int(x)]
        # the disc's middle is the marker's yellow (1, 0.85, 0.2), not its dark rim
        assert (disc[:, 0] > 180).all() and (disc[:, 2] < 120).all(), (factor, disc)


# ---- 5. heavy meshes during a gesture ------------------------------------------------------

def test_a_heavy_mesh_is_drawn_coarse_while_moving_and_whole_at_rest(window, qtbot, monkeypatch):
    """(Scaled down: "heavy" is made 100 triangles and the coarse mesh 16 segments, so that
    the test draws small meshes; the decision and the hand-over are what is tested.)"""
    from shadelab.viewer import window as window_module
    monkeypatch.setattr(window_module, "COARSE_ABOVE", 100)
    monkeypatch.setattr(window_module, "COARSE_SEGMENTS", 16)
    window.apply({"tessellation.segments": 64})
    assert window.render_now()
    full_stats = window.panel.stats.text()
    assert len(window.worker.renderer.mesh.triangles) == 4 * 64 - 4
    vp = window.viewport
    # Full-size frames at rest keep within the budget: no coarse mesh while moving.
    window.sizer = window_module.FrameSizer()
    window.sizer.observe((4, 4), (4, 4), 5.0)
    vp.interacting = True
    window.apply_drag_step({"object.rotation": [-50.0, 10.0, 20.0]})
    assert window.render_now()
    assert window._state_of[0].request.coarse_segments is None
    # They fall behind it: the gesture draws the coarse tessellation of the same body.
    for _ in range(3):
        window.sizer.observe((4, 4), (4, 4), 80.0)
    window._gesture_refresh.start(0)
    window.apply_drag_step({"object.rotation": [-45.0, 12.0, 20.0]})
    assert window.render_now()
    qtbot.waitUntil(lambda: window._state_of[0].request.coarse_segments == 16, timeout=5000)
    result = window._state_of[0]
    assert len(result.mesh.triangles) == 4 * 16 - 4 and result.mesh.segments == 16
    text = window.state_label.text()
    assert "coarse while moving: 16 segments, 60 triangles" in text and f"{result.mesh.max_deviation:.3g}" in text
    assert window.panel.stats.text() == full_stats  # the panel's certificate stays the full mesh's
    assert window.scene["tessellation.segments"] == 64  # the scene is not changed
    assert window.reference.pinned is None
    # Whether the scene takes the coarse accuracy is asked once a mesh, not every drag step
    # (each ask re-validates the body: tens of ms on the GUI thread for a heavy one).
    from shadelab.scene import Scene as SceneClass
    asked = []
    original = SceneClass.updated
    monkeypatch.setattr(SceneClass, "updated", lambda self, changes: asked.append(set(changes))
                        or original(self, changes))
    for k in range(5):
        window.apply_drag_step({"object.rotation": [-45.0 + k, 12.0, 20.0]})
    assert window._coarse_segments() == 16
    assert not [c for c in asked if "tessellation.segments" in c]
    monkeypatch.setattr(SceneClass, "updated", original)
    # At rest the full mesh returns.
    vp.interacting = False
    assert window.render_now()
    assert window._state_of[0].request.coarse_segments is None
    assert len(window._state_of[0].mesh.triangles) == 4 * 64 - 4 and "coarse" not in window.state_label.text()


def test_a_gesture_draws_every_frame_at_one_reduced_size(window, qtbot):
    """Full-size frames at rest fell behind the budget: every frame of the gesture that
    follows has one reduced size, whatever the reduced frames' own times (here a few ms,
    which would grow the size of the next gesture, not this one's), and rest is full size."""
    from shadelab.viewer.frame_size import BUDGET_MS, MIN_FACTOR
    full = window.viewport.full_size()
    for _ in range(3):
        window.sizer.observe(full, full, 6.0 * BUDGET_MS)
    sizes = []
    window.worker.finished.connect(lambda r: sizes.append(r.image.shape[1::-1]) if r.request.samples == 1
                                   and window.viewport.interacting else None)
    window.viewport.interacting = True
    try:
        for k in range(10):
            window.apply_drag_step({"object.rotation": [-60.0 + 3 * k, 10.0, 20.0]})
            assert window.render_now()
    finally:
        window.viewport.interacting = False
    assert len(sizes) >= 5 and len(set(sizes)) == 1, sizes
    f = max(MIN_FACTOR, (BUDGET_MS / (6.0 * BUDGET_MS)) ** 0.5)  # the closed-form first factor
    assert sizes[0] == (int(full[0] * f), int(full[1] * f))
    assert window.render_now() and window.viewport._array.shape[1::-1] == full


def test_the_coarse_scene_of_each_frame_is_the_scene_at_the_coarse_accuracy(window):
    """The render worker validates the body at the coarse accuracy once and then applies
    the gesture's keys to it: every scene it draws equals Scene.updated's at that accuracy,
    through drags, a light move, and a material changed between gestures."""
    worker, s = window.worker, Scene.default().updated({"tessellation.segments": 64})
    scenes = [s, s.updated({"object.rotation": [10.0, 20.0, 30.0]}),
              s.updated({"object.rotation": [10.0, 20.0, 30.0], "light.position": [1.0, -2.0, 3.0]}),
              s.updated({"material.preset": "copper", "object.scale": 0.5}),
              s.updated({"material.preset": "copper", "object.scale": 0.7, "light.ambient": [0.1, 0.1, 0.1]}),
              s.updated({"body.a": 0.8, "object.translation": [0.1, 0.0, 0.0]}), s]
    for scene in scenes:
        assert worker._coarse_scene(scene, 16) == scene.updated({"tessellation.segments": 16})


def test_the_status_line_puts_the_warm_up_progress_last_and_its_whole_text_in_the_tooltip(window, monkeypatch):
    note = " · preparing the other kernels in the background (3 of 30)"
    monkeypatch.setattr(window.kernels, "background_note", lambda: note)
    window.apply({"light.position": [1.0, 2.0, 2.5]})
    assert window.render_now()
    text = window.state_label.text()
    assert text.endswith(note) and text.index("triangles · deviation") < text.index("preparing")
    assert window.state_label.toolTip() == text
