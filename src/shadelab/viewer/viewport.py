"""The viewport: shows the latest frame and turns mouse gestures into scene changes.

Left-drag: arcball (two degrees of freedom). Right-drag: roll about the view axis (the
third). Wheel: scale, within limits. Middle-drag or Shift+left-drag: move the object.
Ctrl+drag, or a drag that starts on the light marker: move the light. Ctrl+Shift+click
(or Alt+click, where the window manager passes it on): pin a probe. Double-click:
reset the view. Before the first frame it shows what is being prepared; over a frame,
a banner while a panel value is refused.
"""
from __future__ import annotations

import math
import time

import numpy as np
from PySide6.QtCore import QPointF, QRectF, QSize, Qt, QTimer, Signal
from PySide6.QtGui import QColor, QFont, QImage, QPainter
from PySide6.QtWidgets import QSizePolicy, QWidget

from ..linalg import Quaternion, window_from_ndc
from .compile_watch import compiles_so_far
from .interaction import arcball, roll, sphere_point, view_plane_delta, zoomed

__all__ = ["Viewport", "Preparation"]

_MARKER_GRAB = 14.0  # pixels: a press this close to the light marker drags the light
_SETTLE_MS = 180  # after the last gesture event, draw the full-size frame


class Preparation:
    """What the renderer is preparing, for the viewport to show: the first start's compile
    steps (before any frame), or later, the kernels a requested frame waits for (a model,
    interpolation, mode or term view drawn for the first time in this process)."""

    def __init__(self, waiting_for: str | None = None, compiling: bool = True):
        self.start = time.monotonic()
        self._compiles_at_start = compiles_so_far()[1]
        self.done, self.total, self.what, self.cold = 0, 0, "", True
        self.waiting_for = waiting_for  # None: the first start
        self.compiling = compiling  # numba compiles (rather than loads from its disk cache)

    def lines(self) -> list[str]:
        elapsed = time.monotonic() - self.start
        if self.waiting_for is not None:
            # numba says whether it compiles now (a load from its disk cache fires no event).
            compiling = self.compiling or compiles_so_far()[1] > self._compiles_at_start
            head = ("Compiling the rendering kernels: first use only" if compiling
                    else "Loading the rendering kernels")
            return [head, f"for {self.waiting_for}", f"{elapsed:.0f} s elapsed",
                    "numba compiles each kernel once and caches it on disk; the next frame follows",
                    "The panel can be used meanwhile."]
        head = ("Compiling the rendering kernels: first run only" if self.cold
                else "Loading the rendering kernels")
        step = f"step {min(self.done + 1, self.total)} of {self.total}: {self.what}" if self.total else "starting"
        tail = ("numba compiles them once and caches them on disk; later starts take a second or two"
                if self.cold else "from numba's cache on disk")
        return [head, step, f"{elapsed:.0f} s elapsed", tail, "The panel can be used meanwhile."]


class Viewport(QWidget):
    """Draws frames from the controller's renderer; emits ``changed`` with scene updates,
    ``moved`` with a drag's steps (dozens a second, each absolute from the scene the drag
    started on: the controller need only show the latest) and ``released`` at its end."""

    changed = Signal(dict)
    moved = Signal(dict)
    released = Signal()
    reset_requested = Signal()
    probe_requested = Signal(QPointF)  # Ctrl+Shift+click (Alt+click), or a click with the probe tool on

    def __init__(self, controller, parent=None):
        super().__init__(parent)
        self.controller = controller
        self.setSizePolicy(QSizePolicy.Expanding, QSizePolicy.Expanding)
        self.setMinimumSize(320, 200)  # with every dock open the window still shrinks to 800 x 500
        self.setFocusPolicy(Qt.StrongFocus)
        self.setMouseTracking(False)
        # paintEvent covers every pixel, so Qt need not fill the parent's background first:
        # at 1920 x 1080 that fill took about 2 ms a frame on the GUI thread. QPainter holds
        # Python's GIL while it paints, and the render thread needs the GIL between its
        # kernels: every millisecond of painting can stall the next frame as long.
        self.setAttribute(Qt.WA_OpaquePaintEvent, True)
        self.image: QImage | None = None
        self._array = None  # keeps the pixels the QImage points at alive
        self.show_light = True
        self.banner: str | None = None  # why the picture is not the panel's (a refused value)
        self.preparation: Preparation | None = Preparation()
        self.waiting: Preparation | None = None  # a later compile the next frame waits for
        self._tick = QTimer(self, interval=250)  # the elapsed time while preparing
        self._tick.timeout.connect(self.update)
        self._tick.start()
        self._gesture = None  # (kind, start position, start scene)
        self.interacting = False
        self._settle = QTimer(self, singleShot=True, interval=_SETTLE_MS)
        self._settle.timeout.connect(self._end_interaction)
        self.overlays = []  # callables (painter, viewport) drawn over the frame (the probe's arrows)
        self.probe_tool_active = lambda: False

    # ---- frames -------------------------------------------------------------------
    def show_frame(self, image: np.ndarray) -> None:
        self._array = np.ascontiguousarray(image)
        h, w, _ = self._array.shape
        self.image = QImage(self._array.data, w, h, 3 * w, QImage.Format_RGB888)
        if (w, h) != self.full_size():
            # To be enlarged when painted: QPainter's smooth scaling holds the GIL about 5 ms
            # at 1920 x 1080 from 24-bit pixels, 3.3 from 32-bit ones, which this conversion
            # makes in 0.35 ms (1530 x 860, offscreen; a reduced frame is a new array, so
            # the copy is the QImage's own).
            self.image = self.image.convertToFormat(QImage.Format_RGB32)
        self.image.setDevicePixelRatio(self.devicePixelRatioF())  # drawn at a point: one pixel a device pixel
        self.update()

    def show_preparation(self, done: int, total: int, what: str, cold: bool) -> None:
        p = self.preparation
        if p is None:
            return
        if total and done >= total:
            self.preparation = None
            if self.waiting is None:
                self._tick.stop()
        else:
            p.done, p.total, p.what, p.cold = done, total, what, cold
        self.update()

    def show_waiting(self, what: str | None, compiling: bool = True) -> None:
        """Over the frame on screen, the same preparation overlay as the first start's, for
        the kernels the next frame waits for (``what``, in words); None takes it away."""
        if what is None:
            if self.waiting is not None:
                self.waiting = None
                if self.preparation is None:
                    self._tick.stop()
                self.update()
            return
        if self.waiting is None or self.waiting.waiting_for != what:
            self.waiting = Preparation(what, compiling)
        self.waiting.compiling = compiling
        if not self._tick.isActive():
            self._tick.start()
        self.update()

    def full_size(self) -> tuple[int, int]:
        ratio = self.devicePixelRatioF()
        return max(1, round(self.width() * ratio)), max(1, round(self.height() * ratio))

    def paintEvent(self, event):
        painter = QPainter(self)
        if self.image is not None:  # it covers the whole widget: no fill under it
            if self.image.size() == QSize(*self.full_size()):
                # One image pixel a device pixel: a plain copy. The same image drawn into
                # the widget's rectangle took QPainter's scaling path, about 1.3 ms more
                # a 1920 x 1080 frame, holding the GIL as every paint does (see __init__).
                painter.drawImage(QPointF(0.0, 0.0), self.image)
            else:  # a reduced frame (or the widget resized since): enlarged bilinearly, not as blocks
                painter.setRenderHint(QPainter.SmoothPixmapTransform, True)
                painter.drawImage(QRectF(self.rect()), self.image)
            for overlay in self.overlays:
                overlay(painter, self)
            if self.waiting is not None:
                painter.fillRect(self.rect(), QColor(0, 0, 0, 170))  # the old frame, dimmed, under the words
                self._paint_preparation(painter, self.waiting)
        else:
            painter.fillRect(self.rect(), Qt.black)
            if self.preparation is not None:
                self._paint_preparation(painter)
        if self.banner:
            self._paint_banner(painter)
        painter.end()

    def _paint_preparation(self, painter: QPainter, p: Preparation | None = None) -> None:
        p = p or self.preparation
        lines = p.lines()
        font = QFont(painter.font())
        font.setPointSizeF(font.pointSizeF() * 1.3)
        painter.setFont(font)
        metrics = painter.fontMetrics()
        # Each line wraps within the viewport (a narrow window, a long kernel name).
        width = max(40.0, self.width() - 24.0)
        flags = int(Qt.AlignHCenter | Qt.AlignTop | Qt.TextWordWrap)
        heights = [metrics.boundingRect(QRectF(0, 0, width, 1e4).toRect(), flags, line).height() + metrics.height() * 0.5
                   for line in lines]
        top = max(4.0, self.height() / 2 - sum(heights) / 2)
        y = top
        for k, (line, height) in enumerate(zip(lines, heights)):
            painter.setPen(QColor(240, 240, 240) if k == 0 else QColor(170, 170, 175))
            painter.drawText(QRectF(12, y, width, height), flags, line)
            y += height
        top = y - 6
        # Progress: the steps done so far, of all of them.
        bar = QRectF(self.width() * 0.25, top + 6, self.width() * 0.5, 8)
        painter.setPen(QColor(90, 90, 95))
        painter.drawRect(bar)
        if p.waiting_for is not None:  # one compile of unknown length: a bar that sweeps
            x = (time.monotonic() - p.start) * 0.5 % 1.0
            painter.fillRect(QRectF(bar.x() + bar.width() * x * 0.8, bar.y(), bar.width() * 0.2, bar.height()),
                             QColor(230, 190, 60))
        elif p.total:
            painter.fillRect(QRectF(bar.x(), bar.y(), bar.width() * p.done / p.total, bar.height()),
                             QColor(230, 190, 60))

    def _paint_banner(self, painter: QPainter) -> None:
        metrics = painter.fontMetrics()
        rect = QRectF(0, 0, self.width(), metrics.height() * 2.2)
        painter.fillRect(rect, QColor(150, 30, 25, 220))
        painter.setPen(QColor(255, 255, 255))
        text = metrics.elidedText(self.banner, Qt.ElideRight, self.width() - 16)
        painter.drawText(rect.adjusted(8, 0, -8, 0), Qt.AlignVCenter | Qt.AlignLeft, text)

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
        # Ctrl+Shift+click: window managers leave it to the window (openbox, Xfce, MATE,
        # Cinnamon and LXDE move the window on Alt+drag, so Alt+click never arrives there).
        probe_keys = (mods & Qt.ControlModifier and mods & Qt.ShiftModifier) or mods & Qt.AltModifier
        if button == Qt.LeftButton and (probe_keys or self.probe_tool_active()):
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
            self.moved.emit({"object.rotation": list((q * q0).to_euler_xyz())})
        else:
            key = "light.position" if kind == "light" else "object.translation"
            p = np.array(scene[key])
            depth = scene["camera.distance"] - p[2]
            d = view_plane_delta(pos.x() - start.x(), pos.y() - start.y(), depth, scene["camera.fov"], h,
                                 scene["camera.projection"], scene["camera.distance"])
            self.moved.emit({key: list(p + d)})
        self._settle.stop()
        event.accept()

    def mouseReleaseEvent(self, event):
        if self._gesture is not None:
            self._gesture = None
            self.released.emit()
            self._settle.start()
        event.accept()

    def mouseDoubleClickEvent(self, event):
        self.reset_requested.emit()
        event.accept()

    def wheelEvent(self, event):
        steps = event.angleDelta().y() / 120.0
        if steps:
            self._begin_interaction()
            scale = self.controller.scene["object.scale"]
            self.changed.emit({"object.scale": zoomed(scale, steps, self.controller.zoom_limits())})
            self._settle.start()
        event.accept()

    def _begin_interaction(self):
        self.interacting = True
        self._settle.stop()
        self.controller.cancel_refinement()

    def _end_interaction(self):
        if self._gesture is None:
            self.interacting = False
            self.controller.request_render()
