"""The viewport: shows the latest frame and turns mouse gestures into scene changes.

Left-drag: arcball (two degrees of freedom). Right-drag: roll about the view axis (the
third). Wheel: scale. Middle-drag or Shift+left-drag: move the object. Ctrl+drag, or a
drag that starts on the light marker: move the light. Double-click: reset the view.
"""
from __future__ import annotations

import math

import numpy as np
from PySide6.QtCore import QPointF, QRectF, Qt, QTimer, Signal
from PySide6.QtGui import QImage, QPainter
from PySide6.QtWidgets import QSizePolicy, QWidget

from ..linalg import Quaternion, window_from_ndc
from .interaction import arcball, roll, sphere_point, view_plane_delta

__all__ = ["Viewport"]

_MARKER_GRAB = 14.0  # pixels: a press this close to the light marker drags the light
_INTERACTIVE_BUDGET_MS = 16.0  # aim for 60 frames per second while the user drags
_REFINE_DELAY_MS = 180  # after the last gesture event, draw the full-size frame


class Viewport(QWidget):
    """Draws frames from the controller's renderer; emits ``changed`` with scene updates."""

    changed = Signal(dict)
    reset_requested = Signal()
    probe_requested = Signal(QPointF)  # Alt+click, or a click with the probe tool on

    def __init__(self, controller, parent=None):
        super().__init__(parent)
        self.controller = controller
        self.setSizePolicy(QSizePolicy.Expanding, QSizePolicy.Expanding)
        self.setMinimumSize(320, 240)
        self.setFocusPolicy(Qt.StrongFocus)
        self.setMouseTracking(False)
        self.image: QImage | None = None
        self._array = None  # keeps the pixels the QImage points at alive
        self.show_light = True
        self._gesture = None  # (kind, start position, start scene)
        self.interacting = False
        self._refine = QTimer(self, singleShot=True, interval=_REFINE_DELAY_MS)
        self._refine.timeout.connect(self._end_interaction)
        self.overlays = []  # callables (painter, viewport) drawn over the frame (the probe's arrows)
        self.probe_tool_active = lambda: False

    # ---- frames -------------------------------------------------------------------
    def show_frame(self, image: np.ndarray) -> None:
        self._array = np.ascontiguousarray(image)
        h, w, _ = self._array.shape
        self.image = QImage(self._array.data, w, h, 3 * w, QImage.Format_RGB888)
        self.update()

    def render_size(self, last_ms: float | None) -> tuple[int, int]:
        """Full size in device pixels, or reduced while interacting if frames are slow."""
        ratio = self.devicePixelRatioF()
        w, h = max(1, round(self.width() * ratio)), max(1, round(self.height() * ratio))
        if self.interacting and last_ms and last_ms > _INTERACTIVE_BUDGET_MS:
            f = max(0.25, min(1.0, math.sqrt(_INTERACTIVE_BUDGET_MS / last_ms)))
            w, h = max(1, int(w * f)), max(1, int(h * f))
        return w, h

    def paintEvent(self, event):
        painter = QPainter(self)
        painter.fillRect(self.rect(), Qt.black)
        if self.image is not None:
            painter.setRenderHint(QPainter.SmoothPixmapTransform, True)
            painter.drawImage(QRectF(self.rect()), self.image)
        for overlay in self.overlays:
            overlay(painter, self)
        painter.end()

    def resizeEvent(self, event):
        self.controller.request_render()

    # ---- gestures -----------------------------------------------------------------
    def _light_on_screen(self):
        """Window position of the light in this widget's pixels, or None."""
        frame = self.controller.last_frame
        if frame is None:
            return None
        c = frame.clip_from_world @ np.array([*frame.light.position, 1.0])
        if c[3] <= 0:
            return None
        x, y, _ = window_from_ndc(c[0] / c[3], c[1] / c[3], c[2] / c[3], self.width(), self.height())
        return QPointF(x, y)

    def mousePressEvent(self, event):
        pos, mods, button = event.position(), event.modifiers(), event.button()
        kind = None
        if button == Qt.LeftButton and (mods & Qt.AltModifier or self.probe_tool_active()):
            self.probe_requested.emit(pos)
            event.accept()
            return
        if button == Qt.LeftButton:
            marker = self._light_on_screen() if self.show_light else None
            on_marker = marker is not None and math.hypot(pos.x() - marker.x(), pos.y() - marker.y()) < _MARKER_GRAB
            if mods & Qt.ControlModifier or on_marker:
                kind = "light"
            elif mods & Qt.ShiftModifier:
                kind = "pan"
            else:
                kind = "rotate"
        elif button == Qt.RightButton:
            kind = "roll"
        elif button == Qt.MiddleButton:
            kind = "pan"
        if kind:
            self._gesture = (kind, pos, self.controller.scene)
            self._begin_interaction()
        event.accept()

    def mouseMoveEvent(self, event):
        if self._gesture is None:
            return
        kind, start, scene = self._gesture
        pos = event.position()
        w, h = self.width(), self.height()
        if kind in ("rotate", "roll"):
            if kind == "rotate":
                q = arcball(sphere_point(start.x(), start.y(), w, h), sphere_point(pos.x(), pos.y(), w, h))
            else:
                q = roll(start.x(), start.y(), pos.x(), pos.y(), w, h)
            # View axes are world axes here, so the gesture's rotation is applied in world space.
            q0 = Quaternion.from_euler_xyz(scene["object.rotation"])
            self.changed.emit({"object.rotation": list((q * q0).to_euler_xyz())})
        else:
            key = "light.position" if kind == "light" else "object.translation"
            p = np.array(scene[key])
            depth = scene["camera.distance"] - p[2]
            d = view_plane_delta(pos.x() - start.x(), pos.y() - start.y(), depth, scene["camera.fov"], h,
                                 scene["camera.projection"], scene["camera.distance"])
            self.changed.emit({key: list(p + d)})
        self._refine.stop()
        event.accept()

    def mouseReleaseEvent(self, event):
        if self._gesture is not None:
            self._gesture = None
            self._refine.start()
        event.accept()

    def mouseDoubleClickEvent(self, event):
        self.reset_requested.emit()
        event.accept()

    def wheelEvent(self, event):
        steps = event.angleDelta().y() / 120.0
        if steps:
            self._begin_interaction()
            self.changed.emit({"object.scale": self.controller.scene["object.scale"] * 1.1 ** steps})
            self._refine.start()
        event.accept()

    def _begin_interaction(self):
        self.interacting = True
        self._refine.stop()

    def _end_interaction(self):
        if self._gesture is None:
            self.interacting = False
            self.controller.request_render()
