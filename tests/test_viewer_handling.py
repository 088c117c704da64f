"""Everyday handling of the viewer (issue 10): keys wherever the focus is, fields that take
what the scene takes, visible refusals, looking without editing, visible state, zoom limits,
Home. Offscreen, driven by synthetic events (pytest-qt)."""
import math

import numpy as np
import pytest
from PySide6.QtCore import QPoint, QPointF, Qt
from PySide6.QtGui import QColor, QWheelEvent
from PySide6.QtWidgets import QApplication, QMessageBox

from shadelab import Scene
from shadelab.scene import SCHEMA

from test_viewer import frame, private_settings_and_no_modal_dialogs, send_drag, window  # noqa: F401 (fixtures)

BG = np.round(np.array(Scene.default()["render.background"]) * 255)


def body_mask(image):
    return np.abs(image.astype(int) - BG).max(axis=2) > 3


def focus_field(window, qtbot, name, component=None):
    editor = window.panel.editors[name]
    box = editor.boxes[component] if component is not None else editor.box
    window.activateWindow()
    box.setFocus(Qt.OtherFocusReason)
    qtbot.waitUntil(box.hasFocus, timeout=2000)
    return box


def type_into(qtbot, box, text):
    box.lineEdit().selectAll()
    qtbot.keyClicks(box.lineEdit(), text)
    qtbot.keyClick(box.lineEdit(), Qt.Key_Return)


def wheel(widget, notches, pos=None):
    pos = pos or QPointF(widget.width() / 2, widget.height() / 2)
    event = QWheelEvent(pos, QPointF(widget.mapToGlobal(pos.toPoint())), QPoint(0, 0), QPoint(0, int(120 * notches)),
                        Qt.NoButton, Qt.NoModifier, Qt.NoScrollPhase, False)
    QApplication.sendEvent(widget, event)


# ---- keys and focus ------------------------------------------------------------------------

def test_shortcuts_fire_with_the_focus_in_a_field(window, qtbot, monkeypatch):
    box = focus_field(window, qtbot, "body.a")
    qtbot.keyClick(box.lineEdit(), Qt.Key_W)
    assert window.scene["render.mode"] == "wireframe"
    assert window.scene["body.a"] == 1.0 and box.lineEdit().text() == "1"  # the key did not reach the field
    saved = []
    monkeypatch.setattr(window.docs, "save_scene", lambda: saved.append(1) or True)
    qtbot.keyClick(box.lineEdit(), Qt.Key_S, Qt.ControlModifier)
    assert saved == [1]


def test_enter_and_escape_give_the_keys_back_to_the_viewport(window, qtbot):
    box = focus_field(window, qtbot, "body.b")
    type_into(qtbot, box, "0.5")
    qtbot.waitUntil(window.viewport.hasFocus, timeout=2000)
    assert window.scene["body.b"] == 0.5
    box = focus_field(window, qtbot, "body.b")
    box.lineEdit().selectAll()
    qtbot.keyClicks(box.lineEdit(), "0.9")
    qtbot.keyClick(box.lineEdit(), Qt.Key_Escape)
    qtbot.waitUntil(window.viewport.hasFocus, timeout=2000)
    assert window.scene["body.b"] == 0.5 and box.lineEdit().text() == "0.5"  # abandoned, not committed


def test_wheel_over_an_unfocused_field_scrolls_the_panel_and_leaves_the_value(window, qtbot):
    window.resize(900, 420)  # the panel no longer fits: it scrolls
    qtbot.waitUntil(lambda: window.panel.verticalScrollBar().maximum() > 0, timeout=2000)
    window.viewport.setFocus()
    box = window.panel.editors["camera.fov"].box
    window.panel.ensureWidgetVisible(box)
    bar = window.panel.verticalScrollBar()
    bar.setValue(bar.maximum() // 2)
    before_value, before_scroll = box.value(), bar.value()
    wheel(box, -2)
    wheel(box.lineEdit(), -1)
    assert box.value() == before_value and window.scene["camera.fov"] == 35.0
    assert bar.value() > before_scroll


# ---- numbers ---------------------------------------------------------------------------------

@pytest.mark.parametrize("typed, value", [("1e-5", 1e-5), ("1e-7", 1e-7), ("0.0000001", 1e-7), ("2.5E-4", 2.5e-4)])
def test_tolerance_takes_scientific_notation_and_any_magnitude(window, qtbot, typed, value):
    window.apply({"tessellation.tolerance": 0.002})
    box = focus_field(window, qtbot, "tessellation.tolerance")
    type_into(qtbot, box, typed)
    assert window.scene["tessellation.tolerance"] == value  # exactly the number typed
    assert window.scene["tessellation.segments"] is None and not window.refused


def test_negative_a_is_refused_with_its_reason_and_stays_in_the_field(window, qtbot):
    box = focus_field(window, qtbot, "body.a")
    type_into(qtbot, box, "-1")
    editor = window.panel.editors["body.a"]
    assert window.scene["body.a"] == 1.0  # the last valid scene is kept
    assert box.lineEdit().text() == "-1"  # neither clamped nor reverted
    assert editor.error.isVisibleTo(window)
    assert "body.a = -1.0" in editor.error.text() and SCHEMA["body.a"].allowed() in editor.error.text()


def test_an_out_of_range_count_is_refused_not_clamped(window, qtbot):
    box = focus_field(window, qtbot, "render.ssaa")
    type_into(qtbot, box, "12")
    assert window.scene["render.ssaa"] == 1 and box.value() == 12
    assert "<= 8" in window.refused["render.ssaa"]


# ---- refusals ------------------------------------------------------------------------------

def test_a_refusal_shows_a_banner_and_the_status_bar_says_so(window):
    window.panel.editors["body.a"].set_value(-1.0)
    window.panel.editors["body.a"]._emit()
    assert window.viewport.banner.startswith("Showing the last valid scene: body.a = -1.0")
    assert "refused" in window.refusal_label.text()
    top = window.viewport.grab().toImage()
    reddish = sum(1 for x in range(0, top.width(), 7)
                  if (lambda c: c.red() > 120 and c.green() < 80)(QColor(top.pixel(x, 5))))
    assert reddish > top.width() / 7 * 0.9  # the banner spans the top of the picture
    # A gesture does not clear it; a valid value for the key does.
    send_drag(window.viewport, Qt.LeftButton, (300, 300), (320, 300))
    assert window.viewport.banner and window.panel.editors["body.a"].error.isVisibleTo(window)
    window.panel.editors["body.a"].set_value(1.3)
    window.panel.editors["body.a"]._emit()
    assert window.viewport.banner is None and window.refusal_label.text() == ""


def test_the_status_bar_tooltip_lists_every_refusal_as_it_is_now(window):
    # Two refusals, then the second refused again with another value: the banner (first
    # refusal, count) is unchanged, but the tooltip must name the new value.
    for key, value in (("body.a", -1.0), ("body.b", -2.0), ("body.b", -3.0)):
        window.panel.editors[key].set_value(value)
        window.panel.editors[key]._emit()
    tip = window.refusal_label.toolTip()
    assert "body.a = -1.0" in tip and "body.b = -3.0" in tip and "body.b = -2.0" not in tip
    for key in ("body.a", "body.b"):
        window.panel.editors[key].set_value(1.0)
        window.panel.editors[key]._emit()
    assert window.refusal_label.text() == "" and window.refusal_label.toolTip() == ""


def test_save_while_refused_says_what_and_saves_the_last_valid_scene_only_if_asked(window, tmp_path, monkeypatch):
    path = tmp_path / "s.toml"
    window.docs.path = path
    window.panel.editors["body.a"].set_value(-1.0)
    window.panel.editors["body.a"]._emit()
    asked = []
    monkeypatch.setattr(QMessageBox, "question", lambda parent, title, text, *a: asked.append(text)
                        or QMessageBox.Cancel)
    assert not window.docs.save_scene() and not path.exists()
    assert "body.a = -1.0" in asked[0]
    monkeypatch.setattr(QMessageBox, "question", lambda *a: QMessageBox.Save)
    assert window.docs.save_scene()
    assert Scene.load(path)["body.a"] == 1.0  # the last valid value, as the dialog said


# ---- looking is not editing ------------------------------------------------------------------

def test_navigation_leaves_the_scene_unmodified(window, qtbot, monkeypatch, tmp_path):
    vp = window.viewport
    send_drag(vp, Qt.LeftButton, (300, 300), (360, 320))
    send_drag(vp, Qt.RightButton, (400, 300), (380, 200))
    send_drag(vp, Qt.LeftButton, (300, 300), (340, 300), Qt.ShiftModifier)
    wheel(vp, 2)
    for key in (Qt.Key_W, Qt.Key_H, Qt.Key_F, Qt.Key_G, Qt.Key_R, Qt.Key_Home, Qt.Key_S, Qt.Key_P):
        qtbot.keyClick(vp, key)
    assert window.scene["render.mode"] == "shaded"
    assert not window.dirty and not window.isWindowModified()
    # Saved with the scene all the same.
    assert window.docs.write_scene(tmp_path / "looked.toml")
    assert Scene.load(tmp_path / "looked.toml")["object.rotation"] == pytest.approx(window.scene["object.rotation"])
    # Editing does mark it.
    qtbot.keyClick(vp, Qt.Key_3)  # the lighting model is part of the material
    # Qt shows the title's [*] as * while the window is modified.
    assert window.dirty and window.isWindowModified() and "[*]" in window.windowTitle()
    qtbot.keyClick(vp, Qt.Key_4)  # back to the file's model: nothing to save any more
    assert not window.dirty and not window.isWindowModified()


def test_an_edit_undone_leaves_the_scene_unmodified(window):
    editor = window.panel.editors["material.diffuse"]
    editor.button.click()
    editor.dialog.setCurrentColor(QColor.fromRgbF(0.1, 0.8, 0.3))
    assert window.dirty  # previewed: the scene has that colour now
    editor.dialog.reject()
    assert not window.dirty
    light = window.scene["light.position"]
    window.apply({"light.position": [0.0, 1.0, 2.0]})
    assert window.dirty
    window.reset_light()
    assert window.scene["light.position"] == light and not window.dirty


def test_checked_actions_follow_the_keys_and_the_panel(window, qtbot):
    menus = window.menus
    checked = lambda name: [v for v, a in menus.choices[name].items() if a.isChecked()]
    assert checked("render.mode") == ["shaded"] and checked("material.model") == ["cook_torrance"]
    qtbot.keyClick(window.viewport, Qt.Key_W)
    qtbot.keyClick(window.viewport, Qt.Key_G)
    qtbot.keyClick(window.viewport, Qt.Key_2)
    assert checked("render.mode") == ["wireframe"] and checked("render.shading") == ["gouraud"]
    assert checked("material.model") == ["phong"]
    window.panel.editors["render.mode"].box.setCurrentText("hidden_line")
    assert checked("render.mode") == ["hidden_line"]
    frame(window)
    assert "Hidden lines removed · Phong · Gouraud (per vertex)" in window.state_label.text()


def test_help_lists_every_shortcut(window, qtbot):
    qtbot.keyClick(window.viewport, Qt.Key_F1)
    dialog = window.controls_dialog
    assert dialog.isVisible()
    text = dialog.findChild(__import__("PySide6.QtWidgets", fromlist=["QTextBrowser"]).QTextBrowser).toPlainText()
    shortcuts = [a.shortcut().toString() for a in window.findChildren(__import__("PySide6.QtGui").QtGui.QAction)
                 if not a.shortcut().isEmpty()]
    assert len(shortcuts) >= 20
    for keys in shortcuts:
        assert keys in text, keys
    for gesture in ("left-drag", "right-drag", "wheel", "Ctrl+left-drag"):
        assert gesture in text
    dialog.close()


# ---- zoom and Home -----------------------------------------------------------------------------

def test_zoom_is_limited_so_that_the_body_stays_in_front_of_the_eye_and_in_sight(window):
    vp = window.viewport
    radius = window.worker.renderer.mesh_data.radius
    for _ in range(60):
        wheel(vp, 1)
    s = window.scene["object.scale"]
    d = window.scene["camera.distance"]
    assert s * radius < 0.95 * d  # the bounding sphere is in front of the eye
    # On screen at most three viewports across: the sphere's silhouette, in closed form.
    w, h = window.viewport.full_size()
    r = s * radius
    diameter = h * (r / math.sqrt(d * d - r * r)) / math.tan(math.radians(window.scene["camera.fov"] / 2))
    assert diameter <= 3 * max(w, h) * (1 + 1e-9)
    near = frame(window)
    mask = body_mask(near)
    # A close view of the body (perhaps of its shadowed side), not the background that an
    # eye inside the body sees through the culled faces.
    assert mask.mean() > 0.25
    for _ in range(120):
        wheel(vp, -1)
    far = body_mask(frame(window))
    ys, xs = np.nonzero(far)
    assert len(xs) > 0 and xs.max() - xs.min() >= 3  # still a few pixels across
    assert window.scene["object.scale"] < s / 20


def test_home_frames_the_body(window, qtbot):
    window.apply({"object.translation": [1.6, -0.9, 0.0], "object.scale": 0.15})
    qtbot.keyClick(window.viewport, Qt.Key_L)  # the marker is not the body
    qtbot.keyClick(window.viewport, Qt.Key_Home)
    assert window.scene["object.translation"] == (0.0, 0.0, 0.0)
    mask = body_mask(frame(window))
    h, w = mask.shape
    ys, xs = np.nonzero(mask)
    assert not mask[0].any() and not mask[-1].any() and not mask[:, 0].any() and not mask[:, -1].any()
    extent = max(xs.max() - xs.min(), ys.max() - ys.min()) / min(w, h)
    assert 0.45 < extent < 0.9  # fills much of the view, inside it
    # The bounding box's centre projects to the middle: the body sits in the middle too.
    assert abs((xs.min() + xs.max()) / 2 - w / 2) < 0.2 * w and abs((ys.min() + ys.max()) / 2 - h / 2) < 0.2 * h
