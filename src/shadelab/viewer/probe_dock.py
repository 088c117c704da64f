"""The probe tool: pin a probe on the body (Ctrl+Shift+click, or click with the toolbar's
Probe tool on), see every term of that pixel in a dock, kept live as anything changes.

The pinned point is kept in model space, so it stays on the body as the body turns: each
shown frame re-projects it with the frame's matrices and probes the pixel it falls on
(ProbeWorker, the same code as ``shadelab probe``). Where the body hides the point, the
table shows the pixel in front of it and says so; the arrows are then dashed."""
from __future__ import annotations

import math

import numpy as np
from PySide6.QtCore import QObject, QPointF, Qt, Signal
from PySide6.QtGui import QAction
from PySide6.QtWidgets import (QDockWidget, QHeaderView, QLabel, QTableWidget, QTableWidgetItem, QVBoxLayout,
                               QWidget)

from ..linalg import window_from_ndc
from ..probe import record_rows
from ..shading.term_kernel import TERM_ROWS
from .probe_overlay import draw_probe, draw_ring
from .probe_worker import ProbeJob, ProbeWorker, model_from_world

__all__ = ["ProbeDock", "ProbeTool", "install_probe"]

_HIDDEN_TOLERANCE = 1e-3  # window depth: the pinned point counts as seen within this


class ProbeDock(QDockWidget):
    """The table: one row per value of the probe record, then the formulas."""

    def __init__(self, parent=None):
        super().__init__("Probe", parent)
        self.setObjectName("probe")
        body = QWidget()
        layout = QVBoxLayout(body)
        self.status = QLabel("Ctrl+Shift+click the body (or click it with the Probe tool on) to pin a probe.")
        self.status.setWordWrap(True)
        self.table = QTableWidget(0, 2)
        self.table.setHorizontalHeaderLabels(["term", "value"])
        self.table.horizontalHeader().setSectionResizeMode(1, QHeaderView.Stretch)
        self.table.verticalHeader().setVisible(False)
        self.table.setEditTriggers(QTableWidget.NoEditTriggers)
        layout.addWidget(self.status)
        layout.addWidget(self.table)
        self.setWidget(body)

    def show_record(self, record: dict | None, note: str = "") -> None:
        rows = [] if record is None else record_rows(record, with_formulas=False)
        if record is not None:
            rows += [(f"formula {k}", v) for k, v in record.get("formulas", {}).items()]
        self.table.setRowCount(len(rows))
        for i, (key, text) in enumerate(rows):
            self.table.setItem(i, 0, QTableWidgetItem(key))
            item = QTableWidgetItem(text)
            item.setToolTip(text)
            self.table.setItem(i, 1, item)
        self.status.setText(note)

    def value(self, key: str) -> str | None:
        """The shown text of ``key`` (tests)."""
        for i in range(self.table.rowCount()):
            if self.table.item(i, 0).text() == key:
                return self.table.item(i, 1).text()
        return None


class ProbeTool(QObject):
    """The pinned point and its probe; the window feeds it frames, it feeds the dock."""

    updated = Signal(object)  # the latest probe record (or None): the Plots dock's hook

    def __init__(self, window):
        super().__init__(window)
        self.window = window
        self.dock = ProbeDock(window)
        self.worker = ProbeWorker()
        self.worker.finished.connect(self._done)
        self.p_model: np.ndarray | None = None  # the pinned point, model space
        self.pin_pixel: tuple[int, int] | None = None  # a pin waiting for its first probe
        self.record: dict | None = None
        self.frame = None
        self.hidden = False
        self._serial = 0
        self.action = QAction("Probe", window, checkable=True)
        self.action.setToolTip("Probe tool: click the body to pin a probe (also Ctrl+Shift+click)")

    # ---- pinning ---------------------------------------------------------------------
    def pin_at(self, pos: QPointF) -> None:
        """Pin at a viewport position (widget pixels)."""
        w, h = self._size()
        vp = self.window.viewport
        x = min(w - 1, max(0, int(pos.x() * w / max(vp.width(), 1))))
        y = min(h - 1, max(0, int(pos.y() * h / max(vp.height(), 1))))
        self.p_model, self.pin_pixel = None, (x, y)
        self._submit((x, y))

    def unpin(self) -> None:
        self.p_model = self.pin_pixel = self.record = None
        self.dock.show_record(None, "No probe pinned.")
        self.updated.emit(None)
        self.window.viewport.update()

    def _size(self) -> tuple[int, int]:
        return self.window.viewport.full_size()

    def _submit(self, pixel) -> None:
        self._serial += 1
        w, h = self._size()
        self.worker.submit(ProbeJob(self._serial, self.window.scene, w, h, pixel))

    def frame_shown(self, frame) -> None:
        """A new frame is on screen: re-project the pinned point and probe it again."""
        if self.p_model is None or frame is None:
            return
        w, h = self._size()
        p_world = frame.world_from_model @ np.array([*self.p_model, 1.0])
        c = frame.clip_from_world @ p_world
        if c[3] <= 1e-9:
            return
        x, y, _ = window_from_ndc(c[0] / c[3], c[1] / c[3], c[2] / c[3], w, h)
        if not (0 <= x < w and 0 <= y < h):
            self.dock.show_record(self.record, "The pinned point is outside the view.")
            return
        self._submit((int(math.floor(x)), int(math.floor(y))))

    # ---- results ---------------------------------------------------------------------
    def _done(self, result) -> None:
        if result.job.serial != self._serial:
            return  # a newer probe is on its way
        if result.record is None:
            self.dock.show_record(None, f"probe failed: {result.error}")
            return
        record, frame = result.record, result.frame
        if self.pin_pixel is not None:  # the first probe of a new pin
            self.pin_pixel = None
            if not record["hit"]:
                self.p_model = self.record = None
                self.dock.show_record(record, "Nothing of the body at that pixel: no probe pinned.")
                self.updated.emit(None)
                return
            self.p_model = model_from_world(frame, record["position"])
        note = "Pinned at pixel ({}, {}); the point stays on the body as it turns.".format(*record["pixel"])
        self.hidden = False
        if record["hit"] and self.p_model is not None:
            c = frame.clip_from_world @ (frame.world_from_model @ np.array([*self.p_model, 1.0]))
            z_window = (c[2] / c[3] + 1.0) * 0.5
            self.hidden = result.depth_window is not None and result.depth_window < z_window - _HIDDEN_TOLERANCE
        if self.hidden or not record["hit"]:
            note = "The pinned point is hidden: the table shows what is in front of it."
        self.record, self.frame = record, frame
        self.dock.show_record(record, note)
        self.updated.emit(record)
        self.window.viewport.update()

    def arrows_current(self) -> bool:
        """Whether the probe on hand was made for the frame on screen (the same matrices).
        (Not the projection: the light marker widens the live frame's depth range.)"""
        shown = self.window.last_frame
        return (shown is not None and self.frame is not None
                and np.array_equal(shown.world_from_model, self.frame.world_from_model)
                and np.array_equal(shown.view_from_world, self.frame.view_from_world)
                and np.array_equal(shown.light.position, self.frame.light.position))

    def carried(self, shown) -> dict | None:
        """The probe's arrows for the frame on screen while the probe itself is frames
        behind (a drag): the pinned point where ``shown`` puts it, its normal turned with
        the body (a point pinned on the surface keeps its model-space normal), and L, V and
        H of that point and normal from ``shown``'s own shader (Shader.term_points, the
        kernel the float buffers are read with), R = 2 (n.l) n - L as probe.py has it.
        None where the shader differs from the probed frame's (its kernel may not be
        compiled yet: the probe catches up instead)."""
        # (A hidden point's record is the pixel in front of it: nothing of the point to carry.)
        if self.record is None or not self.record.get("hit") or self.frame is None or self.p_model is None \
                or self.hidden or shown is None or shown.shader.key != self.frame.shader.key:
            return None
        n_model = self.frame.world_from_model[:3, :3].T @ np.asarray(self.record["normal"], float)
        n = np.linalg.solve(shown.world_from_model[:3, :3], np.eye(3)).T @ n_model  # the normal matrix
        length = float(np.linalg.norm(n))
        if not length > 0.0:
            return None
        n /= length
        p = (shown.world_from_model @ np.array([*self.p_model, 1.0]))[:3]
        terms = shown.shader.term_points(n[None, :], p[None, :])[:, 0]
        l, v, h = (terms[TERM_ROWS[k][0]:TERM_ROWS[k][0] + 3] for k in ("L", "V", "H"))
        return {"position": p, "normal": n, "L": l, "V": v, "H": h, "R": 2.0 * float(n @ l) * n - l}

    def paint(self, painter, viewport) -> None:
        """The viewport's overlay hook: the ring and arrows of the pinned probe, for the
        frame on screen. While the probe is behind that frame (during a drag), the arrows
        follow the pinned point as that frame places it (``carried``); the table catches
        up when the probe of the frame comes in."""
        if self.record is None or not self.record.get("hit") or self.frame is None or self.p_model is None:
            return
        if self.arrows_current():
            draw_probe(painter, self.frame, self.record, viewport.width(), viewport.height(), self.hidden)
            return
        shown = self.window.last_frame
        arrows = self.carried(shown)
        if arrows is not None:
            draw_probe(painter, shown, arrows, viewport.width(), viewport.height(), self.hidden)
            return
        p_world = (shown.world_from_model @ np.array([*self.p_model, 1.0]))[:3]
        draw_ring(painter, shown, p_world, viewport.width(), viewport.height())

    def stop(self) -> None:
        self.worker.stop()


def install_probe(window) -> ProbeTool:
    """Add the probe tool to the window: dock, toolbar toggle and the viewport's hooks."""
    tool = ProbeTool(window)
    # Left of the view: the right holds the parameters, the bottom the plots, and the
    # table needs the height (about 35 rows).
    window.addDockWidget(Qt.LeftDockWidgetArea, tool.dock)
    window.resizeDocks([tool.dock], [330], Qt.Horizontal)
    toolbar = window.addToolBar("Tools")
    toolbar.setObjectName("tools")
    toolbar.addAction(tool.action)
    unpin = QAction("Unpin probe", window)
    unpin.setToolTip("Remove the pinned probe")
    unpin.triggered.connect(tool.unpin)
    toolbar.addAction(unpin)
    window.viewport.overlays.append(tool.paint)
    window.viewport.probe_requested.connect(tool.pin_at)
    window.viewport.probe_tool_active = tool.action.isChecked
    return tool
