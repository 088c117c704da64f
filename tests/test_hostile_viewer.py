"""Issue 9 in the viewer: its controls and dialogs use the schema's limits, so a value the
command line refuses is refused there too, explained rather than crashing a slot."""
from PySide6.QtWidgets import QMessageBox

from shadelab import MAX_SEGMENTS, Scene

from test_viewer import private_settings_and_no_modal_dialogs, window  # noqa: F401 (fixtures)


def test_a_segment_count_over_the_schema_bound_is_refused_with_the_bound(window):
    """The field does not clamp (issue 10: refused with the reason, never silently clamped):
    the scene refuses the count, names the bound, and nothing is tessellated."""
    editor = window.panel.editors["tessellation.segments"]
    editor.setEnabled(True)
    editor.box.setValue(MAX_SEGMENTS + 1)
    assert editor.box.value() == MAX_SEGMENTS + 1  # what was typed stays in the field
    assert window.scene["tessellation.segments"] == 32
    assert str(MAX_SEGMENTS) in window.refused["tessellation.segments"]
    assert editor.error.isVisibleTo(window)


def test_the_export_dialog_refuses_sizes_over_the_sample_limit(qtbot, monkeypatch):
    from shadelab.viewer.exports import ExportImageDialog

    said = []
    monkeypatch.setattr(QMessageBox, "warning", lambda parent, title, text: said.append(text))
    dialog = ExportImageDialog(Scene.default())
    qtbot.addWidget(dialog)
    dialog.width_box.setValue(16384)
    dialog.height_box.setValue(16384)
    dialog.ssaa_box.setValue(8)
    dialog.accept()
    assert dialog.result() != dialog.DialogCode.Accepted and len(said) == 1 and "2^28" in said[0]
    dialog.ssaa_box.setValue(1)  # exactly 2^28 samples: allowed
    dialog.accept()
    assert dialog.result() == dialog.DialogCode.Accepted and len(said) == 1


# Issue 33: the viewer headless --------------------------------------------------------------------
def test_a_term_view_is_final_at_once_so_a_screenshot_does_not_wait(qtbot):
    """A term view is never refined (one sample a pixel by definition): waiting for the
    refined frame must end with its first frame, not at the timeout."""
    import time

    from viewer_support import shown_window

    scene = Scene.default().updated({"tessellation.segments": 16, "render.show": "normal"})
    with shown_window(qtbot, scene, size=(420, 320)) as w:
        start = time.monotonic()
        assert w.render_now(timeout=20, refined=True)
        assert time.monotonic() - start < 15  # well before the timeout (the old wait: 120 s)
        assert w.shown_level == 1


def test_refinement_at_a_large_export_size_stays_within_the_sample_limit(qtbot, capfd):
    """render.width x height of 8192 x 4096 (33.5 Mpx, over 2^28 samples at 3 x 3): the
    window's own frame is what is refined, to its last level, with no SceneError traceback."""
    from shadelab.viewer.window import REFINE_LEVELS
    from viewer_support import shown_window

    scene = Scene.default().updated({"tessellation.segments": 16, "render.width": 8192, "render.height": 4096})
    with shown_window(qtbot, scene, size=(420, 320)) as w:
        assert w.render_now(timeout=60, refined=True)
        assert w.shown_level == REFINE_LEVELS[-1]
    err = capfd.readouterr().err
    assert "Traceback" not in err and "SceneError" not in err, err


def test_qt_messages_do_not_reach_stderr(capfd, monkeypatch):
    """Qt's own warnings (the offscreen plugin's 'This plugin does not support
    propagateSizeHints()') go through shadelab's handler, which keeps them off stderr
    unless SHADELAB_QT_MESSAGES asks for them."""
    from PySide6.QtCore import qInstallMessageHandler, qWarning

    from shadelab.viewer.app import quiet_qt_messages

    monkeypatch.delenv("SHADELAB_QT_MESSAGES", raising=False)
    quiet_qt_messages()
    try:
        qWarning("This plugin does not support propagateSizeHints()")
        assert capfd.readouterr().err == ""
        monkeypatch.setenv("SHADELAB_QT_MESSAGES", "1")
        qWarning("shown on request")
        assert "shown on request" in capfd.readouterr().err
    finally:
        qInstallMessageHandler(None)
