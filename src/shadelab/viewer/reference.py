"""Pin as reference: freeze the frame on screen and its scene, then compare the live view
with it -- a wipe (live left of the split, pinned right of it) or the difference map --
with PSNR and CIEDE2000 in the status bar (analysis.compare, the CLI's own measures).

The pinned scene is kept so that when the live frame has another size (the window was
resized, or a gesture draws it smaller), the reference is re-rendered at that size from
its scene rather than resampled: compared pixels are always rendered pixels.

Only the shading is compared. The reference is drawn from its scene (never grabbed from
the screen, which may hold a refined 3 x 3 frame) at one sample per pixel, as the live
view is drawn while a reference is pinned, and neither has the light marker in its
pixels: while comparing, the window draws the marker as a painted overlay, like the
probe's arrows, over the composed picture. So an unchanged scene reads "identical".
"""
from __future__ import annotations

import threading

import numpy as np
from matplotlib import colormaps
from PySide6.QtCore import QObject, QPointF, QRectF, Qt, QTimer, Signal
from PySide6.QtGui import QAction, QColor, QKeySequence, QPainter, QPen
from PySide6.QtWidgets import QCheckBox, QLabel, QPushButton, QSlider, QToolBar

from ..analysis.compare import delta_e, difference_levels, psnr
from ..analysis.plots import DIFFERENCE_CMAP
from ..linalg import window_from_ndc
from ..pipeline import Renderer

__all__ = ["ReferenceCompare", "difference_image", "wipe_image"]

_METRICS_DELAY_MS = 250  # measures after the frames settle: CIEDE2000 is ~0.1-0.5 s a frame
_SPLIT_STEPS = 1000
_LABEL_PAD = 5  # pixels each side of a wipe label's word
_LINE = np.array([255, 255, 255], dtype=np.uint8)


def wipe_image(live: np.ndarray, pinned: np.ndarray, split: float) -> np.ndarray:
    """Live left of column round(split * W), pinned from there on, a white line between."""
    out = live.copy()
    x = int(round(split * live.shape[1]))
    out[:, x:] = pinned[:, x:]
    if 0 < x < live.shape[1]:
        out[:, x] = _LINE
    return out


def difference_image(live: np.ndarray, pinned: np.ndarray) -> tuple[np.ndarray, int]:
    """|live - pinned| (max over channels) in false colour, scaled to its maximum (at
    least one level), and that maximum: the legend."""
    diff = difference_levels(live, pinned)
    top = max(1, int(diff.max()))
    rgb = colormaps[DIFFERENCE_CMAP](diff / top)[..., :3]
    return np.round(rgb * 255).astype(np.uint8), top


class _Measures(QObject):
    """PSNR and CIEDE2000 off the GUI thread; ``ready(serial, psnr, de_mean, de_max)``."""

    ready = Signal(int, object, float, float)

    def start(self, serial: int, live: np.ndarray, pinned: np.ndarray) -> None:
        def run():
            de = delta_e(live, pinned)
            self.ready.emit(serial, psnr(live, pinned), float(de.mean()), float(de.max()))
        threading.Thread(target=run, name="shadelab-measures", daemon=True).start()


class ReferenceCompare(QObject):
    """The Compare toolbar and what the viewport shows while a reference is pinned."""

    def __init__(self, window):
        super().__init__(window)
        self.window = window
        self.pinned: np.ndarray | None = None  # the reference at the live frame's size
        self.pinned_scene = None
        self._pinned_by_size: dict = {}
        self._renderer = None  # re-renders the pinned scene at other sizes
        self.live: np.ndarray | None = None
        self.shown: np.ndarray | None = None
        self.difference_top = 0
        self._comparable = True
        self.measures = None  # (psnr or None, delta_e mean, delta_e max) of the frame on screen
        self._serial = 0
        self._measures = _Measures()
        self._measures.ready.connect(self._measured)
        self._timer = QTimer(self, singleShot=True, interval=_METRICS_DELAY_MS)
        self._timer.timeout.connect(self._measure)
        self._build_toolbar()
        self.status = QLabel()
        window.statusBar().addPermanentWidget(self.status)

    @classmethod
    def install(cls, window) -> "ReferenceCompare":
        compare = cls(window)
        window.viewport.overlays.append(compare.paint_marker)
        window.viewport.overlays.append(compare.paint_wipe_labels)
        return compare

    def wipe_labels(self, width: float, height: float, text_width) -> list[tuple[str, QRectF]]:
        """Where the wipe's two sides are named in the picture: "live" just left of the line,
        "reference" just right of it, at the bottom (a refusal's banner has the top); a side narrower than its word is not named
        (at the slider's ends one side fills the view). text_width(text) -> pixels."""
        if self.pinned is None or self.difference.isChecked():
            return []
        x = round(self.split.value() / _SPLIT_STEPS * self.pinned.shape[1]) * width / self.pinned.shape[1]
        out = []
        for text, left in (("live", True), ("reference", False)):
            w = text_width(text) + 2 * _LABEL_PAD
            top = height - 24
            rect = QRectF(x - 4 - w, top, w, 18) if left else QRectF(x + 4, top, w, 18)
            if rect.left() >= 0 and rect.right() <= width:
                out.append((text, rect))
        return out

    def paint_wipe_labels(self, painter, viewport) -> None:
        """The wipe's sides named over the picture (the slider's end labels say which end
        shows which, but not which half of the picture is which)."""
        metrics = painter.fontMetrics()
        for text, rect in self.wipe_labels(viewport.width(), viewport.height(), metrics.horizontalAdvance):
            painter.fillRect(rect, QColor(0, 0, 0, 150))
            painter.setPen(QColor(235, 235, 235))
            painter.drawText(rect, Qt.AlignCenter, text)

    def paint_marker(self, painter, viewport) -> None:
        """While comparing, the light marker as a painted overlay (a ring at the light, a
        line to the origin): over the picture, never in the compared pixels."""
        frame = self.window.last_frame
        if self.pinned is None or not viewport.show_light or frame is None:
            return
        w, h = viewport.width(), viewport.height()
        ends = []
        for p_world in (frame.light.position, (0.0, 0.0, 0.0)):
            c = frame.clip_from_world @ np.array([*p_world, 1.0])
            if c[3] <= 1e-9:
                return
            x, y, _ = window_from_ndc(c[0] / c[3], c[1] / c[3], c[2] / c[3], w, h)
            ends.append(QPointF(x, y))
        painter.setRenderHint(QPainter.Antialiasing, True)
        painter.setPen(QPen(QColor(255, 214, 0, 150), 1.0, Qt.DashLine))
        painter.drawLine(ends[0], ends[1])
        painter.setPen(QPen(QColor(40, 40, 40), 1.5))
        painter.setBrush(QColor(255, 214, 0))
        painter.drawEllipse(ends[0], 6.0, 6.0)

    def _build_toolbar(self):
        """A toolbar, not a dock: a button, a slider and a toggle need no column of their own."""
        bar = QToolBar("Compare", self.window)
        bar.setObjectName("compare")
        self.pin_button = QPushButton("Pin as reference")
        self.pin_button.setToolTip("Freeze the frame on screen and its scene, to compare the live view with "
                                   "(Ctrl+Shift+P)")
        self.pin_button.clicked.connect(self.pin)
        self.clear_button = QPushButton("Unpin")
        self.clear_button.clicked.connect(self.clear)
        self.split = QSlider(Qt.Horizontal)
        self.split.setRange(0, _SPLIT_STEPS)
        self.split.setValue(_SPLIT_STEPS // 2)
        self.split.setFixedWidth(220)
        self.split.setToolTip("Wipe: the live view left of the line, the pinned reference right of it "
                              "(slide right for more of the live view)")
        self.split.valueChanged.connect(lambda _: self.refresh())
        self.difference = QCheckBox("Difference (D)")
        self.difference.setToolTip("Show |live - reference| in false colour (magma: black = equal)")
        self.difference.toggled.connect(lambda _: (self._enable(), self.refresh()))
        self.legend = QLabel()
        # Each end of the slider is labelled with what fills the view when the line is there:
        # at the left end the whole view is the reference, at the right end all of it is live.
        self.split_labels = (QLabel(" reference "), QLabel(" live  "))
        for w in (self.pin_button, self.clear_button, self.split_labels[0], self.split, self.split_labels[1],
                  self.difference, self.legend):
            bar.addWidget(w)
        self.window.addToolBar(Qt.TopToolBarArea, bar)
        self.toolbar = bar
        for text, slot, key in (("Pin as reference", self.pin, "Ctrl+Shift+P"),
                                ("Difference map", self.difference.toggle, "D")):
            action = QAction(text, self.window)
            if key == "D":
                slot = self.toggle_difference
            action.setShortcut(QKeySequence(key))
            action.triggered.connect(slot)
            self.window.addAction(action)
        self._enable()

    def toggle_difference(self) -> None:
        """D: the difference map on or off; without a reference there is nothing to take the
        difference with, and the status bar says so (the box stays as it is)."""
        if self.pinned is None:
            self.window.statusBar().showMessage(
                "D shows the difference from a pinned reference, and none is pinned: pin one first "
                "(Ctrl+Shift+P, or Pin as reference)", 8000)
            return
        self.difference.toggle()

    def _enable(self):
        on = self.pinned is not None
        for w in (self.clear_button, self.difference):
            w.setEnabled(on)
        self.split.setEnabled(on and not self.difference.isChecked())  # the map has no split

    # ---- pinning ------------------------------------------------------------------
    def pin(self) -> None:
        if self.live is None:
            return
        self.pinned_scene = self.live_scene
        self._pinned_by_size = {}
        self.pinned = self._pinned_at(self.live.shape)
        self._enable()
        # The live view is drawn again as it is compared: one sample per pixel, no marker.
        self.window.request_render()

    def clear(self) -> None:
        self.pinned = self.pinned_scene = None
        self._pinned_by_size = {}
        self.difference.setChecked(False)
        self.window.request_render()  # with the light marker in its pixels again
        self.measures = None
        self.status.setText("")
        self.legend.setText("")
        self._enable()
        self.refresh()

    def _pinned_at(self, shape) -> np.ndarray:
        image = self._pinned_by_size.get(shape)
        if image is None:
            if self._renderer is None:
                self._renderer = Renderer()
            # As the live view is drawn while a reference is pinned: 1 x 1, no light marker.
            scene = self.pinned_scene
            if scene["render.ssaa"] != 1:
                scene = scene.updated({"render.ssaa": 1})
            image = self._renderer.render(scene, shape[1], shape[0]).copy()
            if len(self._pinned_by_size) > 4:
                self._pinned_by_size.clear()
            self._pinned_by_size[shape] = image
        return image

    # ---- the frame on screen ----------------------------------------------------
    def compose(self, image: np.ndarray, scene, comparable: bool = True) -> np.ndarray:
        """What the viewport shows for the live frame ``image`` drawn from ``scene``;
        ``comparable``: drawn as the reference is (1 x 1, no marker), else not measured (a
        frame asked for before the pin, still on its way)."""
        # Kept as it is: every frame is a new array (Framebuffer.begin), which nothing writes
        # to afterwards; a copy cost the GUI thread 1-2 ms a frame at 1920 x 1080.
        self.live, self.live_scene = image, scene
        if self.pinned is None:
            self.shown = image
            return image
        self.pinned = self._pinned_at(image.shape)
        # Until this frame's are in; and a measure still running for an earlier frame is
        # dropped when it lands (a slow render let the pinned frame's "identical" arrive
        # after the next frame was on screen, and stand as that frame's).
        self.measures = None
        self._serial += 1
        if self.difference.isChecked():
            self.shown, self.difference_top = difference_image(image, self.pinned)
            self.legend.setText(f"  black = equal … brightest = {self.difference_top} levels (max over R, G, B)")
        else:
            self.shown = wipe_image(image, self.pinned, self.split.value() / _SPLIT_STEPS)
            self.legend.setText("")
        self._comparable = comparable
        if comparable:
            self._timer.start()
        else:
            self.status.setText("vs reference: waiting for a frame drawn as the reference is")
        return self.shown

    def refresh(self) -> None:
        """Recompose the last live frame (a slider or toggle changed; no re-render)."""
        if self.live is not None:
            self.window.viewport.show_frame(self.compose(self.live, self.live_scene, self._comparable))

    # ---- measures ---------------------------------------------------------------------
    def _measure(self) -> None:
        if self.pinned is None or self.live is None or not self._comparable:
            return
        self._serial += 1
        self._measures.start(self._serial, self.live, self.pinned)

    def _measured(self, serial: int, value, de_mean: float, de_max: float) -> None:
        if serial != self._serial or self.pinned is None:
            return
        self.measures = (value, de_mean, de_max)
        shown = "identical" if value is None else f"PSNR {value:.2f} dB"
        self.status.setText(f"vs reference: {shown} · ΔE00 mean {de_mean:.3f}, max {de_max:.3f}")
