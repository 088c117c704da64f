"""Issue 9 in the viewer: its controls and dialogs use the schema's limits, so a value the
command line refuses is refused there too, explained rather than crashing a slot."""
import pytest
from PySide6.QtWidgets import QMessageBox

from shadelab import MAX_SEGMENTS, Scene
from shadelab.scene import SCHEMA


def test_the_segments_control_stops_at_the_schema_bound(qtbot):
    from shadelab.viewer.controls import make_editor

    editor = make_editor(SCHEMA["tessellation.segments"])
    qtbot.addWidget(editor)
    assert editor.box.maximum() == MAX_SEGMENTS and editor.box.minimum() == 3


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
