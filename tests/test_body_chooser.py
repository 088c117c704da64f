"""The viewer's body chooser (viewer/body_chooser.py): what it sends to the window."""
from shadelab import Scene
from shadelab.viewer.body_chooser import BodyChooser, parse_row


def test_rows_parse_four_numbers_only():
    assert parse_row("0, 0.3, 1, -1.2") == [0.0, 0.3, 1.0, -1.2]
    assert parse_row("[1 2 3 4]") == [1.0, 2.0, 3.0, 4.0]
    assert parse_row("1, 2, 3") is None and parse_row("a, b, c, d") is None


def test_chooser_adds_edits_removes_planes_and_picks_presets(qtbot):
    chooser = BodyChooser()
    qtbot.addWidget(chooser)
    sent = []
    chooser.changed.connect(sent.append)
    chooser.show_scene(Scene.default().updated({"body.planes": [[1.0, 0.0, 0.0, -0.5]]}))
    assert chooser.planes.count() == 1 and chooser.kind.currentText() == "truncated_elliptic_cone"
    chooser.add.click()
    assert sent[-1] == {"body.planes": [[1.0, 0.0, 0.0, -0.5], [0.0, 0.0, 1.0, -1.0]]}  # halfway up height 2
    # The new planes are a valid scene change: the body is cut there.
    scene = Scene.default().updated(sent[-1])
    assert scene["body.planes"] == ((1.0, 0.0, 0.0, -0.5), (0.0, 0.0, 1.0, -1.0))
    chooser.planes.item(1).setText("not a plane")
    assert "plane 2" in chooser.problem.text() and len(sent) == 1
    chooser.planes.item(1).setText("0, 0, 1, -0.8")
    assert sent[-1]["body.planes"][1] == [0.0, 0.0, 1.0, -0.8]
    chooser.planes.setCurrentRow(0)
    chooser.planes.item(0).setSelected(True)
    chooser.remove.click()
    assert sent[-1] == {"body.planes": [[0.0, 0.0, 1.0, -0.8]]}
    index = chooser.preset.findText("cone_sector")
    chooser.preset.activated.emit(index)
    assert sent[-1] == {"body.preset": "cone_sector"}
