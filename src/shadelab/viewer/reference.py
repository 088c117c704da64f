"""Pin as reference: freeze the frame on screen and its scene, then compare the live view
with it -- a wipe (live left of the split, pinned right of it) or the difference map --
with PSNR and CIEDE2000 in the status bar (analysis.compare, the CLI's own measures).

The pinned scene is kept so that when the live frame has another size (the window was
resized, or a gesture draws it smaller), the reference is re-rendered at that size from
its scene rather than resampled: compared pixels are always rendered pixels.
"""
from __future__ import annotations

import threading

import numpy as np
from matplotlib import colormaps
from PySide6.QtCore import QObject, Qt, QTimer, Signal
from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import QCheckBox, QLabel, QPushButton, QSlider, QToolBar

from ..analysis.compare import delta_e, difference_levels, psnr
from ..analysis.plots import DIFFERENCE_CMAP
from ..pipeline import Renderer

__all__ = ["ReferenceCompare", "difference_image", "wipe_image"]

_METRICS_DELAY_MS = 250  # measures after the frames settle: CIEDE2000 is ~0.1-0.5 s a frame
_SPLIT_STEPS = 1000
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
        return cls(window)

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
        self.split.setToolTip("Wipe: the live view left of the line, the pinned reference right of it")
        self.split.valueChanged.connect(lambda _: self.refresh())
        self.difference = QCheckBox("Difference (D)")
        self.difference.setToolTip("Show |live - reference| in false colour (magma: black = equal)")
        self.difference.toggled.connect(lambda _: (self._enable(), self.refresh()))
        self.legend = QLabel()
        for w in (self.pin_button, self.clear_button, QLabel(" live "), self.split, QLabel(" reference  "),
                  self.difference, self.legend):
            bar.addWidget(w)
        self.window.addToolBar(Qt.TopToolBarArea, bar)
        self.toolbar = bar
        for text, slot, key in (("Pin as reference", self.pin, "Ctrl+Shift+P"),
                                ("Difference map", self.difference.toggle, "D")):
            action = QAction(text, self.window)
            action.setShortcut(QKeySequence(key))
            action.triggered.connect(slot)
            self.window.addAction(action)
        self._enable()

    def _enable(self):
        on = self.pinned is not None
        for w in (self.clear_button, self.difference):
            w.setEnabled(on)
        self.split.setEnabled(on and not self.difference.isChecked())  # the map has no split

    # ---- pinning ------------------------------------------------------------------
    def pin(self) -> None:
        if self.live is None:
            return
        self.pinned = self.live.copy()
        self.pinned_scene = self.live_scene
        self._pinned_by_size = {self.pinned.shape: self.pinned}
        self._enable()
        self.refresh()

    def clear(self) -> None:
        self.pinned = self.pinned_scene = None
        self._pinned_by_size = {}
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
            image = self._renderer.render(self.pinned_scene, shape[1], shape[0],
                                          light_marker=self.window.viewport.show_light).copy()
            if len(self._pinned_by_size) > 4:
                self._pinned_by_size.clear()
            self._pinned_by_size[shape] = image
        return image

    # ---- the frame on screen ----------------------------------------------------
    def compose(self, image: np.ndarray, scene) -> np.ndarray:
        """What the viewport shows for the live frame ``image`` drawn from ``scene``."""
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
        self._timer.start()
        return self.shown

    def refresh(self) -> None:
        """Recompose the last live frame (a slider or toggle changed; no re-render)."""
        if self.live is not None:
            self.window.viewport.show_frame(self.compose(self.live, self.live_scene))

    # ---- measures ---------------------------------------------------------------------
    def _measure(self) -> None:
        if self.pinned is None or self.live is None:
            return
        self._serial += 1
        self._measures.start(self._serial, self.live, self.pinned)

    def _measured(self, serial: int, value, de_mean: float, de_max: float) -> None:
        if serial != self._serial or self.pinned is None:
            return
        self.measures = (value, de_mean, de_max)
        shown = "identical" if value is None else f"PSNR {value:.2f} dB"
        self.status.setText(f"vs reference: {shown} · ΔE00 mean {de_mean:.3f}, max {de_max:.3f}")
