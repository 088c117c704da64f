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
