"""Refinement at rest and reduced frames while dragging (issue 8, items 5 and 6), and the
details of issue 10 (colour buttons, the colour dialog, the dock, image export)."""
import threading

import numpy as np
import pytest
from PySide6.QtCore import Qt
from PySide6.QtGui import QColor
from PySide6.QtWidgets import QApplication, QFileDialog

from shadelab import Scene
from shadelab.pipeline import Renderer
from shadelab.viewer import window as window_module
from shadelab.viewer.frame_size import FrameSizer

from test_viewer import frame, private_settings_and_no_modal_dialogs, window  # noqa: F401 (fixtures)


def wait_level(qtbot, window, level):
    qtbot.waitUntil(lambda: window.shown_level == level, timeout=60000)


def test_at_rest_the_view_is_refined_to_2x2_then_3x3_as_supersampled(window, qtbot):
    window.toggle_light()  # the marker's guide line is drawn per strip: see the comparison below
    first = frame(window)
    levels = []
    original = window._frame_done
    window.worker.finished.disconnect()
    window.worker.finished.connect(lambda r: (levels.append(r.request.samples), original(r)))
    wait_level(qtbot, window, 3)
    assert levels[-2:] == [2, 3] and "3×3 samples" in window.state_label.text()
    refined = window.viewport._array
    # The pipeline's own k x k supersampling (what render.ssaa = 3 draws), drawn whole:
    # strips are parts of the same frame, up to rounding of the tile's projection.
    h, w = refined.shape[:2]
    expected = Renderer().render(window.scene.updated({"render.ssaa": 3}), w, h)
    diff = np.abs(refined.astype(int) - expected).max(axis=2)
    assert diff.max() <= 1 and (diff == 0).mean() > 0.999
    assert not np.array_equal(refined, first)  # smoother edges than 1 x 1
    assert window.scene["render.ssaa"] == 1  # what render and export use is untouched


def test_any_input_cancels_the_refinement_at_once(window, qtbot, monkeypatch):
    """A refinement under way stops at the strip it is drawing; its result is never shown."""
    strips, started, release = [], threading.Event(), threading.Event()
    real = window.worker.renderer.render_frame

    def slow_strip(frame, request):
        if request.tile is None:  # a whole frame, not a refinement's strip
            return real(frame, request)
        strips.append(frame.settings.ssaa)
        started.set()
        release.wait(5)  # hold the refinement inside its first strip until the input has come
        return real(frame, request)

    monkeypatch.setattr(window.worker.renderer, "render_frame", slow_strip)
    results = []
    window.worker.finished.connect(results.append)
    frame(window)
    qtbot.waitUntil(started.is_set, timeout=10000)
    levels_before = window.shown_level
    qtbot.keyClick(window.viewport, Qt.Key_W)  # new input while the 2 x 2 strip is drawn
    release.set()
    qtbot.waitUntil(lambda: window.shown_serial == window._serial, timeout=10000)
    assert levels_before == 1 and window.shown_level == 1 and window.scene["render.mode"] == "wireframe"
    assert strips == [2]  # the strip under way finished; none after it
    # A mouse press alone cancels too: the refinement of the wireframe frame never lands.
    started.clear()
    release.clear()
    qtbot.waitUntil(started.is_set, timeout=10000)
    window.viewport._begin_interaction()
    release.set()
    # The worker says the refinement was abandoned (after the strip under way), and the
    # window still shows the 1 x 1 frame.
    qtbot.waitUntil(lambda: any(r.cancelled and r.request.samples == 2 for r in results), timeout=10000)
    QApplication.processEvents()
    assert window.shown_level == 1 and strips.count(2) == 2


def test_a_reduced_frame_is_enlarged_bilinearly(window):
    vp = window.viewport
    window.worker.cancel()
    tiny = np.zeros((2, 2, 3), np.uint8)
    tiny[:, 1] = 255  # black left column, white right column
    vp.show_frame(tiny)
    image = vp.grab().toImage()
    row = [QColor(image.pixel(x, image.height() // 2)).red() for x in range(image.width())]
    # Bilinear: a ramp between the two texel centres (1/4 and 3/4 of the width), not a step.
    w = image.width()
    middle = row[w // 4 + 2: 3 * w // 4 - 2]
    assert len(set(middle)) > 50 and all(b >= a for a, b in zip(middle, middle[1:]))
    assert row[w // 2] == pytest.approx(127.5, abs=8)


def test_the_light_marker_keeps_its_size_on_screen_in_a_reduced_frame(window):
    window.apply({"light.position": [0.6, 0.5, 2.0], "render.background": [0.0, 0.0, 0.0]})
    yellow = lambda img: ((img[..., 0] > 200) & (img[..., 1] > 160) & (img[..., 2] < 100)).sum()
    full = frame(window)
    vp = window.viewport
    vp.interacting = True
    window.sizer = FrameSizer()  # a slow machine mid-drag: full-size frames of 64 ms, so half size
    window.sizer.observe((4, 4), (4, 4), 64.0)
    window.render_now()
    reduced = vp._array
    vp.interacting = False
    f = reduced.shape[1] / full.shape[1]
    assert 0.45 < f < 0.55
    # Its disc covers the same screen area: f^2 as many pixels in the frame.
    assert yellow(reduced) / f ** 2 == pytest.approx(yellow(full), rel=0.35)


# ---- details ------------------------------------------------------------------------------

def contrast(a, b):
    """WCAG contrast ratio of two sRGB colours in [0, 1]."""
    lum = lambda c: sum(w * (x / 12.92 if x <= 0.04045 else ((x + 0.055) / 1.055) ** 2.4)
                        for w, x in zip((0.2126, 0.7152, 0.0722), c))
    hi, lo = sorted((lum(a), lum(b)), reverse=True)
    return (hi + 0.05) / (lo + 0.05)


@pytest.mark.parametrize("rgb", [(0, 0, 0), (1, 1, 1), (0.5, 0.5, 0.5), (0.1, 0.1, 0.9), (1, 1, 0), (0.2, 0.6, 0.2)])
def test_colour_buttons_keep_a_readable_label(window, rgb):
    editor = window.panel.editors["material.diffuse"]
    editor.set_colour(rgb)
    ink = editor.button.styleSheet().split("color: ")[-1].rstrip(";")
    ink_rgb = (0, 0, 0) if ink == "#000000" else (1, 1, 1)
    assert contrast(rgb, ink_rgb) >= 4.5


def test_the_colour_dialog_previews_live_names_the_parameter_and_cancel_restores(window):
    editor = window.panel.editors["material.diffuse"]
    before = window.scene.material().diffuse
    editor.button.click()
    dialog = editor.dialog
    assert dialog.windowTitle() == "Material: diffuse reflectance kd"
    dialog.setCurrentColor(QColor.fromRgbF(0.1, 0.8, 0.3))
    assert window.scene.material().diffuse == pytest.approx((0.1, 0.8, 0.3), abs=1 / 255)  # live
    dialog.reject()
    assert window.scene.material().diffuse == pytest.approx(before)


def test_the_dock_can_be_narrowed_and_the_statistics_wrap(window):
    window.apply({"tessellation.tolerance": 1e-7})
    frame(window)
    assert window.panel.stats.wordWrap()
    assert window.panel.minimumSizeHint().width() <= 260 and window.panel.minimumWidth() <= 260


def test_export_follows_the_viewport_aspect_remembers_its_file_and_says_when_done(window, tmp_path, monkeypatch):
    from shadelab.viewer.exports import ExportImageDialog

    dialog = ExportImageDialog(Scene.default(), 16 / 9)
    assert dialog.changes()["render.width"] == 800 and dialog.changes()["render.height"] == 450
    window.resize(1000, 500)
    vw, vh = window.viewport.full_size()
    offered = []
    out = tmp_path / "first.png"
    monkeypatch.setattr(QFileDialog, "getSaveFileName", lambda parent, title, start, filters:
                        (offered.append(start), (str(out), ""))[1])
    chosen = {}

    def accept_small(self):  # as a person would: the offered size first, then a small width
        chosen["offered"] = self.changes()
        self.width_box.setValue(160)
        chosen["small"] = self.changes()
        return True

    monkeypatch.setattr(ExportImageDialog, "exec", accept_small)
    window.docs.export_image()
    assert chosen["offered"]["render.height"] == pytest.approx(800 * vh / vw, abs=1)
    assert chosen["small"]["render.height"] == pytest.approx(160 * vh / vw, abs=1)
    assert out.exists() and "Exported" in window.statusBar().currentMessage()
    window.docs.export_image()
    assert offered[-1] == str(out)  # starts from the last name and folder
    monkeypatch.setattr(QFileDialog, "getSaveFileName", lambda *a: ("", ""))
    window.docs.export_image()
    assert "cancelled" in window.statusBar().currentMessage()


def test_default_light_marker_is_well_inside_the_view(window):
    window.set_scene(Scene.default().updated({"tessellation.segments": 32}), None)
    frame(window)
    p = window.viewport._light_on_screen()
    w, h = window.viewport.width(), window.viewport.height()
    assert 0.2 * w < p.x() < 0.8 * w and 0.15 * h < p.y() < 0.85 * h
