"""The user model in the viewer (viewer/user_model_panel.py, issue 34): the chooser, the
parameter fields, the reload on a change on disk, a broken file keeping the last good
version, and Save / reopen.

Every picture of a model file is held against the same window drawing the built-in
Blinn-Phong with the exponent the file computes (an independent model in the same
pipeline): the file S = max(0, n.h)^(k b) draws as Blinn-Phong with b' = k b, within a
level, so a test can tell which version of the file is on screen."""
import os
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
from PySide6.QtWidgets import QApplication, QFileDialog

from shadelab import Scene
from shadelab.viewer import user_model_panel
from shadelab.top_level_check import run_top_level
from shadelab.viewer.user_model_panel import USER_ITEM
from shadelab.viewer.window import MainWindow

from viewer_support import isolate

LOAD_S = 300  # a load checks the file in a child process and compiles it: seconds, more under load

MODEL = '''NAME = "Blinn-Phong (test)"
FORMULA = "S = max(0, n.h)^({k} b)"
PARAMETERS = {{"b": ({default}, 0.0, 1000.0, "exponent b of the test's Blinn-Phong")}}


def S(n_dot_l, n_dot_v, n_dot_h, v_dot_h, b):
    return max(n_dot_h, 0.0) ** ({k} * b)
'''
BROKEN = MODEL.replace("return max(", "return max((")  # line 7: an unclosed parenthesis


def model_text(k=1.0, default=16.0) -> str:
    return MODEL.format(k=k, default=default)


@pytest.fixture(autouse=True)
def private_settings_and_no_modal_dialogs(tmp_path, monkeypatch):
    isolate(tmp_path, monkeypatch)
    # The picture compared is the 1 x 1 frame, without the light marker: no refinement.
    monkeypatch.setattr(MainWindow, "_refine_levels", lambda self: [])


@contextmanager
def opened(qtbot, scene):
    """viewer_support.shown_window, with the first frame given LOAD_S: this module's first
    window may compile every kernel cold on the loaded VM (over shown_window's 120 s)."""
    w = MainWindow(scene)
    qtbot.addWidget(w)
    w.resize(640, 480)
    w.show()
    qtbot.waitExposed(w)
    assert w.render_now(timeout=LOAD_S)
    if w.viewport.show_light:
        w.toggle_light()
    try:
        yield w
    finally:
        w.dirty = False
        w.close()


@pytest.fixture
def window(qtbot):
    with opened(qtbot, Scene.default().updated({"tessellation.segments": 24, "material.model": "phong"})) as w:
        yield w


def picture(window) -> np.ndarray:
    assert window.render_now()
    return window.viewport._array.astype(int)


def built_in(window, b: float) -> np.ndarray:
    """The same window's picture under the built-in Blinn-Phong at exponent b, the scene put back after."""
    scene = window.scene
    assert window.apply({"material.model": "blinn_phong", "material.blinn_shininess": b})
    image = picture(window)
    window.scene = scene
    window._show_scene(None, None)
    window.request_render()
    return image


def loaded(qtbot, window, digest_of=None):
    """Wait until the group has no load under way (and, given a file, until that text is on screen)."""
    group = window.user_model

    def done():
        if group._pending is not None:
            return False
        return digest_of is None or (group.model is not None and group.model.digest == digest_of)
    qtbot.waitUntil(done, timeout=LOAD_S * 1000)


def sha(text: str) -> str:
    import hashlib

    return hashlib.sha256(text.encode()).hexdigest()


def choose(qtbot, window, path: Path, monkeypatch):
    """Pick "user model…" in the model choice, answer the file dialog with ``path``."""
    asked = []

    def dialog(parent, title, folder, filters):
        asked.append(folder)
        return str(path), filters
    monkeypatch.setattr(QFileDialog, "getOpenFileName", staticmethod(dialog))
    box = window.panel.editors["material.model"].box
    index = box.findText(USER_ITEM)
    assert index >= 0, [box.itemText(i) for i in range(box.count())]
    box.setCurrentIndex(index)
    box.activated.emit(index)
    qtbot.waitUntil(lambda: bool(asked), timeout=5000)
    loaded(qtbot, window, sha(path.read_text()))
    return asked


def level_difference(a, b) -> int:
    return int(np.abs(a - b).max())


def test_choosing_a_file_shows_its_parameters_and_draws_it(qtbot, window, tmp_path, monkeypatch):
    path = tmp_path / "mine" / "blinn_test.py"
    path.parent.mkdir()
    path.write_text(model_text(k=1.0, default=16.0))
    before = picture(window)  # Phong
    asked = choose(qtbot, window, path, monkeypatch)
    group = window.user_model
    scene = window.scene
    assert scene["material.model"] == "user" and group.error is None
    assert Path(scene["material.user_model"]).read_text() == path.read_text()  # the version loaded
    assert group.isVisible() and group.file_label.text() == "blinn_test.py"
    assert window.panel.editors["material.model"].box.currentText() == USER_ITEM
    field = group.fields["b"]
    assert field.value() == 16.0  # the file's default
    assert "exponent b of the test's Blinn-Phong" in field.toolTip() and "1000" in field.toolTip()
    assert group.formula.text() == "S = max(0, n.h)^(1.0 b)"  # the file's FORMULA line
    shown = picture(window)
    assert level_difference(shown, built_in(window, 16.0)) <= 1
    assert level_difference(shown, before) > 8  # not Phong's picture any more
    # The chooser opens where the last file was found.
    assert asked[0] != str(path.parent)
    assert choose(qtbot, window, path, monkeypatch) == [str(path.parent)]


def test_a_parameter_edit_redraws_and_an_out_of_range_one_is_refused(qtbot, window, tmp_path, monkeypatch):
    path = tmp_path / "blinn_test.py"
    path.write_text(model_text(k=1.0, default=16.0))
    choose(qtbot, window, path, monkeypatch)
    group = window.user_model
    at_16 = picture(window)
    group.fields["b"].box.setValue(4.0)  # as typed and committed
    assert window.scene.material().user_values() == {"b": 4.0}
    at_4 = picture(window)
    assert level_difference(at_4, built_in(window, 4.0)) <= 1
    assert level_difference(at_4, at_16) > 8
    group.fields["b"].box.setValue(5000.0)  # over the file's 1000
    assert window.scene.material().user_values() == {"b": 4.0}  # the last valid value stays
    message = window.refused.get("material.user.b", "")
    assert "material.user.b = 5000" in message and "[0, 1000]" in message, window.refused
    assert group.fields["b"].error.isVisibleTo(group) and "[0, 1000]" in group.fields["b"].error.text()
    assert level_difference(picture(window), at_4) == 0


def test_an_edit_on_disk_reloads_a_broken_one_keeps_the_last_good_and_a_fix_recovers(qtbot, window, tmp_path,
                                                                                       monkeypatch):
    checked = []  # the texts the load checked in a child process

    def in_child(copy, **options):
        checked.append(Path(copy).read_text())
        return run_top_level(copy, **options)
    monkeypatch.setattr(user_model_panel, "run_top_level", in_child)
    path = tmp_path / "blinn_test.py"
    path.write_text(model_text(k=1.0, default=16.0))
    choose(qtbot, window, path, monkeypatch)
    group = window.user_model
    group.fields["b"].box.setValue(10.0)
    # Saved in place: the watcher reads it again, and the picture is the new exponent's,
    # with the value given in the field kept.
    doubled = model_text(k=2.0, default=16.0)
    path.write_text(doubled)
    loaded(qtbot, window, sha(doubled))
    assert window.scene.material().user_values() == {"b": 10.0} and group.fields["b"].value() == 10.0
    at_20 = picture(window)
    assert level_difference(at_20, built_in(window, 20.0)) <= 1
    # A broken save, by rename as many editors do (the watched file is replaced).
    tmp = path.with_suffix(".swp")
    tmp.write_text(BROKEN.format(k=2.0, default=16.0))
    os.replace(tmp, path)
    qtbot.waitUntil(lambda: group.error is not None and group._pending is None, timeout=LOAD_S * 1000)
    assert group.error.startswith(f"{path}:7: ") and "syntax" in group.error, group.error
    assert group.problem.isVisibleTo(group) and group.error in group.problem.text()
    assert "error" in group.status_note.text()
    assert group.model.digest == sha(doubled)  # the last good version is the scene's
    assert level_difference(picture(window), at_20) == 0
    # Turning the body still draws (the scene names the good version, not the broken file).
    window.apply({"object.rotation": [10.0, 20.0, 0.0]})
    assert window.render_now() and not window.refused
    window.apply({"object.rotation": list(Scene.default()["object.rotation"])})
    # Fixed, saved by rename again: the watcher was given the path back, the new version
    # loads (the first text again: another version than the one on screen, one this process
    # has compiled, so that nothing but the reload itself is tried here).
    fixed = model_text(k=1.0, default=16.0)
    assert checked[-2:] == [doubled, BROKEN.format(k=2.0, default=16.0)]  # new texts: checked in a child
    del checked[:]
    tmp.write_text(fixed)
    os.replace(tmp, path)
    loaded(qtbot, window, sha(fixed))
    assert checked == []  # a text loaded in this process before: no child started for it again
    assert group.error is None and not group.problem.isVisibleTo(group) and not group.status_note.text()
    assert window.scene.material().user_values() == {"b": 10.0}
    at_10 = picture(window)
    assert level_difference(at_10, built_in(window, 10.0)) <= 1 and level_difference(at_10, at_20) > 8


def test_a_top_level_that_never_ends_is_stopped_and_the_scene_kept(qtbot, window, tmp_path, monkeypatch):
    monkeypatch.setattr("shadelab.top_level_check.TOP_LEVEL_TIMEOUT_S", 3.0)
    path = tmp_path / "endless.py"
    path.write_text("while True:\n    pass\n" + model_text())
    before = picture(window)
    choose_started = time.monotonic()
    monkeypatch.setattr(QFileDialog, "getOpenFileName", staticmethod(lambda *a: (str(path), "")))
    window.user_model.choose_file()
    loaded(qtbot, window)
    group = window.user_model
    assert time.monotonic() - choose_started < 60
    assert group.error.startswith(f"{path}:0: ") and "did not finish within 3 s" in group.error
    assert window.scene["material.model"] == "phong" and group.model is None
    assert window.panel.editors["material.model"].box.currentText() == "phong"
    assert group.isVisible()  # the message is shown although the scene's model is not the file
    assert level_difference(picture(window), before) == 0


def test_save_writes_the_file_and_its_values_and_the_scene_reopens_with_them(qtbot, window, tmp_path, monkeypatch):
    folder = tmp_path / "lab"
    folder.mkdir()
    path = folder / "blinn_test.py"
    path.write_text(model_text(k=1.0, default=16.0))
    choose(qtbot, window, path, monkeypatch)
    window.user_model.fields["b"].box.setValue(8.0)
    shown = picture(window)
    assert window.dirty
    scene_file = folder / "scene.toml"
    assert window.docs.write_scene(scene_file)
    assert not window.dirty
    text = scene_file.read_text()
    assert 'user_model = "blinn_test.py"' in text  # the file itself, next to the scene: not the window's copy
    reopened = Scene.load(scene_file)
    assert reopened["material.model"] == "user" and Path(reopened["material.user_model"]) == path
    assert reopened.material().user_values() == {"b": 8.0}
    window.dirty = False
    with opened(qtbot, reopened) as again:
        loaded(qtbot, again, sha(path.read_text()))
        assert again.user_model.fields["b"].value() == 8.0 and not again.dirty
        assert level_difference(picture(again), shown) == 0


def test_the_report_from_the_viewer_names_the_users_file_not_the_windows_copy(qtbot, window, tmp_path, monkeypatch):
    """File → Report…'s request: the scene text it shows and the model file's section name
    the file the user chose, never the window's copy (which holds the same text)."""
    from shadelab.report.content import _scene_text, shown_user_info
    from shadelab.viewer.report_action import report_request

    path = tmp_path / "lab" / "blinn_test.py"
    path.parent.mkdir()
    path.write_text(model_text(k=1.0, default=16.0))
    choose(qtbot, window, path, monkeypatch)
    copy = window.scene["material.user_model"]
    assert Path(copy) != path and Path(copy).read_text() == path.read_text()  # the window draws a copy
    request = report_request(window, str(tmp_path / "report.pdf"), "en")
    text, kind = _scene_text(request)
    assert kind in ("edited", "default") and str(copy) not in text and f'user_model = "{path}"' in text
    info = shown_user_info(request)
    assert info["path"] == str(path) and info["file"] == "blinn_test.py"
    assert info["digest"] == sha(path.read_text())
