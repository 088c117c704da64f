"""The viewer, offscreen, driven by synthetic mouse and key events (pytest-qt)."""
import math
import os
import subprocess
import time

import numpy as np
import pytest
from PySide6.QtCore import QEvent, QPoint, QPointF, Qt
from PySide6.QtGui import QColor, QMouseEvent, QWheelEvent
from PySide6.QtWidgets import QApplication, QColorDialog, QMessageBox

from shadelab import Scene
from shadelab.linalg import Quaternion
from shadelab.viewer.frame_size import FrameSizer
from shadelab.viewer.window import MainWindow

from test_cli import SCRIPT
from viewer_support import isolate, shown_window


@pytest.fixture(autouse=True)
def private_settings_and_no_modal_dialogs(tmp_path, monkeypatch):
    isolate(tmp_path, monkeypatch)


@pytest.fixture
def window(qtbot):
    with shown_window(qtbot, Scene.default().updated({"tessellation.segments": 32})) as w:
        yield w


def frame(window) -> np.ndarray:
    """The full-size frame of the current state (after a gesture has settled)."""
    end = time.monotonic() + 5
    while window.viewport.interacting and time.monotonic() < end:
        QApplication.processEvents()
        time.sleep(0.005)
    assert window.render_now()
    return window.viewport._array.copy()


def send_drag(widget, button, start, end, modifiers=Qt.NoModifier, steps=6):
    def event(kind, pos, buttons):
        p = QPointF(*pos)
        return QMouseEvent(kind, p, QPointF(widget.mapToGlobal(p.toPoint())), button if kind != QEvent.MouseMove
                           else Qt.NoButton, buttons, modifiers)
    QApplication.sendEvent(widget, event(QEvent.MouseButtonPress, start, button))
    for k in range(1, steps + 1):
        t = k / steps
        pos = (start[0] + t * (end[0] - start[0]), start[1] + t * (end[1] - start[1]))
        QApplication.sendEvent(widget, event(QEvent.MouseMove, pos, button))
    QApplication.sendEvent(widget, event(QEvent.MouseButtonRelease, end, Qt.NoButton))


def rotation_matrix(scene):
    return Quaternion.from_euler_xyz(scene["object.rotation"]).matrix3()


def test_left_drag_turns_about_the_vertical_axis_by_the_arc_angle(window):
    vp = window.viewport
    w, h = vp.width(), vp.height()
    before = rotation_matrix(window.scene)
    dx = 60.0
    send_drag(vp, Qt.LeftButton, (w / 2, h / 2), (w / 2 + dx, h / 2))
    angle = math.degrees(math.asin(dx / (min(w, h) / 2)))  # the sphere point under the cursor
    expected = Quaternion.from_axis_angle((0, 1, 0), angle).matrix3() @ before
    assert np.allclose(rotation_matrix(window.scene), expected, atol=1e-9)


def test_vertical_drag_turns_about_the_horizontal_axis(window):
    vp = window.viewport
    w, h = vp.width(), vp.height()
    before = rotation_matrix(window.scene)
    send_drag(vp, Qt.LeftButton, (w / 2, h / 2), (w / 2, h / 2 - 50))  # upwards
    angle = math.degrees(math.asin(50 / (min(w, h) / 2)))
    expected = Quaternion.from_axis_angle((-1, 0, 0), angle).matrix3() @ before  # top tips away
    assert np.allclose(rotation_matrix(window.scene), expected, atol=1e-9)


def test_right_drag_rolls_about_the_view_axis(window):
    vp = window.viewport
    w, h = vp.width(), vp.height()
    before = rotation_matrix(window.scene)
    send_drag(vp, Qt.RightButton, (w / 2 + 100, h / 2), (w / 2, h / 2 - 100), steps=12)
    expected = Quaternion.from_axis_angle((0, 0, 1), 90).matrix3() @ before  # a quarter turn anticlockwise
    assert np.allclose(rotation_matrix(window.scene), expected, atol=1e-9)


def test_wheel_scales(window):
    vp = window.viewport
    s0 = window.scene["object.scale"]
    pos = QPointF(vp.width() / 2, vp.height() / 2)
    wheel = QWheelEvent(pos, QPointF(vp.mapToGlobal(pos.toPoint())), QPoint(0, 0), QPoint(0, 240),
                        Qt.NoButton, Qt.NoModifier, Qt.NoScrollPhase, False)
    QApplication.sendEvent(vp, wheel)
    assert window.scene["object.scale"] == pytest.approx(s0 * 1.21)
    small = (np.abs(frame(window).astype(int) - 35) > 10).any(axis=2).sum()
    window.apply({"object.scale": s0})
    assert (np.abs(frame(window).astype(int) - 35) > 10).any(axis=2).sum() < small


def test_shift_drag_moves_the_object(window):
    vp = window.viewport
    w, h = vp.width(), vp.height()
    send_drag(vp, Qt.LeftButton, (w / 2, h / 2), (w / 2 + 40, h / 2), Qt.ShiftModifier)
    t = window.scene["object.translation"]
    per_pixel = 2 * 5.0 * math.tan(math.radians(17.5)) / h
    assert t[0] == pytest.approx(40 * per_pixel) and t[1] == pytest.approx(0) and t[2] == 0


def body_centroid_x(image, background):
    lum = image.astype(float).sum(axis=2)
    body = (np.abs(image.astype(int) - background).max(axis=2) > 3)
    xs = np.arange(image.shape[1])[None, :]
    return (lum * body * xs).sum() / (lum * body).sum()


def test_ctrl_drag_moves_the_light_and_the_lit_side_follows(window):
    window.apply({"light.position": [0.0, 0.0, 2.5], "material.model": "lambert", "light.ambient": [0, 0, 0]})
    vp = window.viewport
    w, h = vp.width(), vp.height()
    bg = np.round(np.array(window.scene["render.background"]) * 255)
    send_drag(vp, Qt.LeftButton, (w / 2, h / 2), (w / 2 - 250, h / 2), Qt.ControlModifier)
    lx = window.scene["light.position"][0]
    per_pixel = 2 * 2.5 * math.tan(math.radians(17.5)) / h  # the light's depth is 5 - 2.5
    assert lx == pytest.approx(-250 * per_pixel)
    left = body_centroid_x(frame(window), bg)
    send_drag(vp, Qt.LeftButton, (w / 2, h / 2), (w / 2 + 500, h / 2), Qt.ControlModifier)
    assert window.scene["light.position"][0] == pytest.approx(lx + 500 * per_pixel)
    right = body_centroid_x(frame(window), bg)
    assert right > left + 5


def test_double_click_and_r_reset_the_view(window, qtbot):
    home = window.scene["object.rotation"]
    window.apply({"object.rotation": [10.0, 20.0, 30.0], "object.scale": 2.0})
    qtbot.keyClick(window.viewport, Qt.Key_R)
    assert window.scene["object.rotation"] == home and window.scene["object.scale"] == 1.0
    window.apply({"object.rotation": [10.0, 20.0, 30.0]})
    QApplication.sendEvent(window.viewport, QMouseEvent(QEvent.MouseButtonDblClick, QPointF(50, 50),
                                                        QPointF(50, 50), Qt.LeftButton, Qt.LeftButton,
                                                        Qt.NoModifier))
    assert window.scene["object.rotation"] == home


@pytest.mark.parametrize("key, name, value", [
    (Qt.Key_W, "render.mode", "wireframe"), (Qt.Key_H, "render.mode", "hidden_line"),
    (Qt.Key_E, "render.mode", "shaded_edges"), (Qt.Key_F, "render.shading", "flat"),
    (Qt.Key_G, "render.shading", "gouraud"), (Qt.Key_1, "material.model", "lambert"),
    (Qt.Key_2, "material.model", "phong"), (Qt.Key_3, "material.model", "blinn_phong"),
])
def test_keys(window, qtbot, key, name, value):
    qtbot.keyClick(window.viewport, key)
    assert window.scene[name] == value
    qtbot.keyClick(window.viewport, {"render.mode": Qt.Key_S, "render.shading": Qt.Key_P,
                                     "material.model": Qt.Key_4}[name])
    assert window.scene[name] == {"render.mode": "shaded", "render.shading": "phong",
                                  "material.model": "cook_torrance"}[name]


def test_l_toggles_the_light_marker(window, qtbot):
    window.apply({"light.position": [0.6, 0.5, 2.0]})  # in view
    with_marker = frame(window)
    qtbot.keyClick(window.viewport, Qt.Key_L)
    assert not window.viewport.show_light
    without = frame(window)
    marker_yellow = lambda img: ((img[..., 0] > 240) & (img[..., 1] > 200) & (img[..., 2] < 80)).sum()
    assert marker_yellow(with_marker) > 50 and marker_yellow(without) == 0


def test_dragging_the_marker_moves_the_light(window):
    window.apply({"light.position": [0.6, 0.5, 2.0]})
    frame(window)
    marker = window.viewport._light_on_screen()
    send_drag(window.viewport, Qt.LeftButton, (marker.x(), marker.y()), (marker.x() - 30, marker.y()))
    assert window.scene["light.position"][0] < 0.6
    assert window.scene["object.rotation"] == Scene.default()["object.rotation"]


# ---- the panel ----------------------------------------------------------------------------

CONTEXT = {
    "material.shininess": {"material.model": "phong"},
    "material.blinn_shininess": {"material.model": "blinn_phong"},
    "material.roughness": {}, "material.f0": {"material.fresnel": "schlick"},
    # Schlick with n.v against v.h (the next choice): they part where the light is far
    # from the eye, and show where f0 is small (at the default light they differed by one
    # level at a few pixels, or none: too fine an edge for a test of the control).
    "material.fresnel": {"material.f0": 0.05, "light.position": [5.0, 0.0, 0.0]},
    "render.cull": {"camera.distance": 0.05},
    "tessellation.segments": {"tessellation.segments": 12},
    "tessellation.tolerance": {"tessellation.tolerance": 0.004},
    "material.specular": {"material.model": "blinn_phong", "material.shininess": 8.0},
    # Scale and legend belong to the term views: they change nothing in the colour image.
    "render.show_scale": {"render.show": "D"}, "render.legend": {"render.show": "n_dot_l"},
    # Keys only some body kinds read: shown on a body of such a kind.
    "body.angle": {"body.kind": "cone_sector"}, "body.sides": {"body.kind": "prism"},
    "body.cut": {"body.kind": "spherical_segment"},
    # The next model after Cook-Torrance is "user", which needs a model file (tests of its own).
    "material.model": {"material.model": "phong"},
}


def new_value(editor, name, current):
    from shadelab.viewer.controls import BoolEditor, ChoiceEditor, ColourEditor, VectorEditor

    if isinstance(editor, ChoiceEditor):
        # "user" needs a model file, chosen through the file chooser: test_viewer_user_model.py
        choices = tuple(c for c in editor.key.choices if c != "user")
        return choices[(choices.index(current) + 1) % len(choices)]
    if isinstance(editor, BoolEditor):
        return not current
    if isinstance(editor, ColourEditor):
        return None  # picked through the colour dialog
    if isinstance(editor, VectorEditor):
        v = list(current)
        if name == "body.plane":
            v[3] -= 0.1
        else:
            v[0] += 0.3
        return v
    if name == "tessellation.tolerance":
        return current * 4
    if name == "tessellation.segments":
        return current + 7
    if name in ("material.roughness", "material.f0"):
        return min(1.0, current + 0.3) if current < 0.7 else current - 0.3
    if name == "render.ssaa":
        return 2
    return current * 1.25 + (1 if editor.key.kind == "int" else 0.1)


def test_every_panel_control_changes_the_scene_and_the_image(window, monkeypatch):
    from shadelab.viewer.controls import ColourEditor

    # The Plots dock closed: this test is of the scene and the image, and every material
    # control redrew the curves (matplotlib's constrained layout, most of the test's CPU).
    # The curves' own tests are in test_viewer_instruments.py and test_viewer_probe.py.
    window.plots.close()
    for name, editor in window.panel.editors.items():
        window.set_scene(Scene.default().updated({"tessellation.segments": 32}).updated(CONTEXT.get(name, {})), None)
        if name.startswith("material.") and name not in ("material.model", "material.preset") \
                and name not in ("material.shininess", "material.blinn_shininess", "material.specular"):
            window.apply({"material.model": "cook_torrance"})
        before = frame(window)
        old = window.scene[name] if not name.startswith("material.") or name == "material.model" \
            or name == "material.preset" else getattr(window.scene.material(), name.split(".")[1])
        if isinstance(editor, ColourEditor):
            editor.button.click()
            editor.dialog.setCurrentColor(QColor.fromRgbF(0.2, 0.9, 0.4))
            editor.dialog.accept()
        else:
            value = new_value(editor, name, old if not isinstance(old, tuple) else list(old))
            editor.set_value(value)
            editor._emit()
        now = window.scene[name] if not name.startswith("material.") or name in ("material.model",
                                                                                  "material.preset") \
            else getattr(window.scene.material(), name.split(".")[1])
        assert now != old, f"{name} did not change the scene"
        after = frame(window)
        if name == "render.ssaa":  # what render and export use; the live view refines on its own
            from shadelab.pipeline import Renderer

            h, w = after.shape[:2]
            one = Renderer().render(window.scene.updated({"render.ssaa": 1}), w, h, light_marker=True)
            assert np.array_equal(after, one), np.argwhere(np.any(after != one, axis=2))[:5]
            continue
        assert not np.array_equal(before, after), f"{name} did not change the image"


def test_invalid_value_keeps_the_last_valid_body_and_says_why(window):
    before = frame(window)
    editor = window.panel.editors["body.a"]
    editor.set_value(0.0)
    editor._emit()
    assert window.scene["body.a"] == 1.0
    assert editor.error.isVisibleTo(window) and "body.a" in editor.error.text() and ">= 1e-30" in editor.error.text()
    assert np.array_equal(frame(window), before)
    plane = window.panel.editors["body.plane"]
    plane.set_value([0.0, 0.0, 1.0, 1.0])
    plane._emit()
    assert window.scene["body.plane"] == (0.0, 0.3, 1.0, -1.2)
    assert "below the base" in plane.error.text()
    # A valid value clears the marks.
    editor.set_value(1.2)
    editor._emit()
    assert window.scene["body.a"] == 1.2 and not editor.error.isVisibleTo(window)


def test_editing_one_component_keeps_the_others_exact(window):
    window.apply({"body.plane": [0.012345, 0.3, 1.0, -1.2]})
    plane = window.panel.editors["body.plane"]
    plane.boxes[3].setValue(-1.25)  # as a person typing in D
    assert window.scene["body.plane"] == (0.012345, 0.3, 1.0, -1.25)


def test_rotation_fields_follow_the_mouse(window):
    vp = window.viewport
    send_drag(vp, Qt.LeftButton, (vp.width() / 2, vp.height() / 2), (vp.width() / 2 + 30, vp.height() / 2 + 10))
    shown = window.panel.editors["object.rotation"].value()
    assert np.allclose(shown, window.scene["object.rotation"], atol=1e-4)


def test_a_drag_refreshes_the_panel_per_frame_not_per_move(window, monkeypatch):
    """Each step turns the scene (and asks for its frame) at once; the panel, which only shows
    it, is refreshed when a frame comes back and at the drag's end: 24 moves sent with no
    frame delivered in between refresh it once, at the release, to the final rotation."""
    vp, steps = window.viewport, 24
    refreshed, turned = [], []
    show_scene = window.panel.show_scene
    monkeypatch.setattr(window.panel, "show_scene", lambda *a, **k: (refreshed.append(1), show_scene(*a, **k)))
    vp.moved.connect(lambda changes: turned.append(window.scene["object.rotation"]))
    send_drag(vp, Qt.LeftButton, (vp.width() / 2, vp.height() / 2), (vp.width() / 2 + 60, vp.height() / 2 - 20),
              steps=steps)
    assert len(turned) == steps and len(set(turned)) == steps  # the scene followed every step
    assert len(refreshed) == 1
    assert np.allclose(window.panel.editors["object.rotation"].value(), window.scene["object.rotation"], atol=1e-4)


def test_during_a_gesture_frames_refresh_the_panel_and_status_line_at_most_once_an_interval(window, qtbot):
    """The first frame of a gesture refreshes the panel and the status line at once; frames
    within the interval after it only go on screen; when the interval ends, the latest
    frame's values are shown."""
    vp, rotation = window.viewport, window.panel.editors["object.rotation"]
    frame(window)
    window._gesture_refresh.setInterval(3_600_000)  # the interval ends when the test says so
    window.sizer = FrameSizer()  # nothing measured: the gesture's first frame is at full size
    vp.interacting = True
    window.apply_drag_step({"object.rotation": [10.0, 20.0, 30.0]})
    assert window.render_now()
    assert np.allclose(rotation.value(), [10.0, 20.0, 30.0]) and "reduced" not in window.state_label.text()
    status = window.state_label.text()
    window.apply_drag_step({"object.rotation": [11.0, 21.0, 31.0]})
    window.sizer.observe((4, 4), (4, 4), 100.0)  # slow frames from now on: the next is reduced
    window.sizer.observe((4, 4), (4, 4), 100.0)
    assert window.render_now()
    assert window.viewport._array.shape[1] < vp.full_size()[0]  # that frame is on screen
    assert np.allclose(rotation.value(), [10.0, 20.0, 30.0]) and window.state_label.text() == status
    window._gesture_refresh.start(0)  # the interval ends
    qtbot.waitUntil(lambda: np.allclose(rotation.value(), [11.0, 21.0, 31.0]), timeout=5000)
    assert "reduced while moving" in window.state_label.text()
    vp.interacting = False


def test_accuracy_switch_and_live_counts(window):
    panel = window.panel
    panel.accuracy.setCurrentText("tolerance")
    assert window.scene["tessellation.tolerance"] is not None and window.scene["tessellation.segments"] is None
    frame(window)
    assert "deviation" in panel.stats.text()
    assert f"{window.worker.renderer.mesh.segments:,} segments" in panel.stats.text()
    panel.accuracy.setCurrentText("segments")
    assert window.scene["tessellation.segments"] is not None and window.scene["tessellation.tolerance"] is None


def test_save_and_load_restore_the_scene_exactly(window, tmp_path):
    window.apply({"object.rotation": [12.5, -40.0, 7.0], "material.preset": "copper", "material.roughness": 0.55,
                  "light.specular": [2.0, 1.5, 1.0], "render.mode": "shaded_edges"})
    path = tmp_path / "saved.toml"
    assert window.docs.write_scene(path)
    assert not window.dirty
    assert Scene.load(path).values == window.scene.values
    other = MainWindow(Scene.default())
    other.docs.open_scene(str(path))
    assert other.scene.values == window.scene.values
    other.close()


def test_unsaved_changes_prompt_before_dropping(window, tmp_path, monkeypatch):
    path = tmp_path / "other.toml"
    path.write_text(Scene.default().updated({"body.a": 1.7}).to_toml())
    window.apply({"body.b": 0.5})
    asked = []
    monkeypatch.setattr(QMessageBox, "question", lambda *a, **k: asked.append(1) or QMessageBox.Cancel)
    window.docs.open_scene(str(path))
    assert asked and window.scene["body.b"] == 0.5  # cancelled: nothing lost
    monkeypatch.setattr(QMessageBox, "question", lambda *a, **k: QMessageBox.Discard)
    window.docs.open_scene(str(path))
    assert window.scene["body.a"] == 1.7 and not window.dirty


def test_export_image_and_mesh(window, tmp_path):
    from shadelab.viewer.exports import export_image, export_mesh_file
    from PIL import Image
    out = tmp_path / "big.png"
    assert export_image(window, window.scene.updated({"render.width": 300, "render.height": 200,
                                                      "render.ssaa": 2}), str(out))
    assert Image.open(out).size == (300, 200)
    mesh_out = tmp_path / "m.obj"
    assert export_mesh_file(window, window.worker.renderer.mesh, str(mesh_out))
    assert mesh_out.stat().st_size > 0


def test_layout_and_recent_files_are_remembered(window, tmp_path):
    path = tmp_path / "r.toml"
    window.docs.write_scene(path)
    window.close()
    again = MainWindow(Scene.default())
    assert [a.text() for a in again.docs.recent_menu.actions()][0] == str(path)
    again.close()


# ---- the command line ----------------------------------------------------------------------

@pytest.mark.slow  # the console script in a process of its own
def test_screenshot_option(tmp_path):
    from PIL import Image
    out = tmp_path / "shot.png"
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen")
    r = subprocess.run([SCRIPT, "view", "--screenshot", str(out)], env=env, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    w, h = Image.open(out).size
    assert w >= 640 and h >= 480


@pytest.mark.slow  # processes of their own
def test_no_display_is_one_line_and_status_2():
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "QT_QPA_PLATFORM")}
    for args in ([], ["view"]):  # no arguments is the viewer too
        r = subprocess.run([SCRIPT, *args], env=env, capture_output=True, text=True, timeout=120)
        assert r.returncode == 2
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("shadelab: error: no display")
        assert "shadelab render" in lines[0]
