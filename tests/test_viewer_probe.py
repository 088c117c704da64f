"""The viewer's probe tool and term views, offscreen (pytest-qt)."""
import numpy as np
import pytest
from PySide6.QtCore import QEvent, QPointF, Qt
from PySide6.QtGui import QMouseEvent
from PySide6.QtWidgets import QApplication

from shadelab import Scene
from shadelab.probe import probe_pixel
from test_viewer import private_settings_and_no_modal_dialogs  # noqa: F401 - autouse fixture
from viewer_support import shown_window


@pytest.fixture
def window(qtbot):
    with shown_window(qtbot, Scene.default().updated({"tessellation.segments": 32, "object.scale": 1.5})) as w:
        yield w


def alt_click(widget, x, y):
    p = QPointF(x, y)
    for kind in (QEvent.MouseButtonPress, QEvent.MouseButtonRelease):
        QApplication.sendEvent(widget, QMouseEvent(kind, p, QPointF(widget.mapToGlobal(p.toPoint())), Qt.LeftButton,
                                                   Qt.LeftButton if kind == QEvent.MouseButtonPress else Qt.NoButton,
                                                   Qt.AltModifier))


def body_centre(window):
    """A widget position on the body: the centroid of the body's pixels in the frame."""
    image = window.viewport._array
    bg = np.round(np.asarray(window.scene["render.background"]) * 255)
    ys, xs = np.nonzero((np.abs(image.astype(float) - bg) > 3).any(axis=2))
    sx, sy = window.viewport.width() / image.shape[1], window.viewport.height() / image.shape[0]
    return xs.mean() * sx, ys.mean() * sy


def test_pinned_probe_follows_material_changes_and_matches_the_cli_probe(window, qtbot):
    tool = window.probe
    before_rotation = window.scene["object.rotation"]
    alt_click(window.viewport, *body_centre(window))
    assert window.scene["object.rotation"] == before_rotation  # Alt+click pins, it does not turn the body
    qtbot.waitUntil(lambda: tool.record is not None and tool.record["hit"], timeout=60000)
    assert tool.p_model is not None
    assert window.probe.dock.value("formula D").startswith("D = exp(")
    assert window.plots.theta_l == tool.record["theta_l"] != 45.0  # the Plots dock's lobe uses the probe's angle
    s_before = window.probe.dock.value("S")

    window.apply({"material.model": "phong"})
    qtbot.waitUntil(lambda: tool.dock.value("formula S") is not None
                    and tool.dock.value("formula S").startswith("S = min(max(0, r.v), 1)^a"), timeout=60000)
    assert tool.dock.value("D").startswith("none") and tool.dock.value("S") != s_before

    # The table is the library's probe of the same scene, size and pixel.
    x, y = tool.record["pixel"]
    w, h = window.viewport.full_size()
    r = window.probe.worker.renderer
    scene = window.scene
    want, _ = probe_pixel(r, r.frame_for(scene, w, h), x, y)
    assert want == tool.record


def test_pinned_point_stays_on_the_body_as_it_turns(window, qtbot):
    tool = window.probe
    alt_click(window.viewport, *body_centre(window))
    qtbot.waitUntil(lambda: tool.record is not None and tool.record["hit"], timeout=60000)
    p_model, first = tool.p_model.copy(), tool.record["pixel"]
    rx, ry, rz = window.scene["object.rotation"]
    window.apply({"object.rotation": [rx, ry, rz + 12.0]})
    window.render_now()
    qtbot.waitUntil(lambda: tool.record["pixel"] != first, timeout=60000)
    # Same model point, new pixel: the probed world position is the pinned point, turned.
    frame = tool.frame
    p_world = (frame.world_from_model @ np.array([*p_model, 1.0]))[:3]
    pixel_world = 2 * 5.0 * np.tan(np.radians(35 / 2)) / frame.height
    assert np.linalg.norm(np.asarray(tool.record["position"]) - p_world) < 2 * pixel_world
    assert np.allclose(tool.p_model, p_model)


def test_t_cycles_term_views_and_shows_the_legend(window, qtbot):
    assert window.scene["render.show"] == "colour" and not window.term_views.dock.isVisible()
    window.term_views.cycle(1)
    assert window.scene["render.show"] == "normal"
    assert window.render_now()
    assert window.term_views.dock.isVisible() and window.term_views.legend.title.startswith("normal")
    window.term_views.cycle(-1)
    assert window.render_now()
    assert window.scene["render.show"] == "colour" and not window.term_views.dock.isVisible()


def test_unpin_clears_the_table_and_the_plots_angle(window, qtbot):
    tool = window.probe
    alt_click(window.viewport, *body_centre(window))
    qtbot.waitUntil(lambda: tool.record is not None and tool.record["hit"], timeout=60000)
    tool.unpin()
    assert tool.dock.table.rowCount() == 0 and window.plots.theta_l_probe is None
