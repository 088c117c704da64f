"""The Plots dock: the lobe and the albedo of the current material, kept live.

Curves are computed off the GUI thread (the numba kernels release the GIL), 150 ms after
the last material change; a newer request supersedes an older one, whose result is
dropped. The light angle is the probe's when one is pinned (``set_probe_theta_l``),
else 45 degrees.
"""
from __future__ import annotations

import os

import threading

from matplotlib.backends.backend_qtagg import FigureCanvasQTAgg
from matplotlib.figure import Figure
from PySide6.QtCore import QEvent, QObject, Qt, QTimer, Signal
from PySide6.QtWidgets import QComboBox, QDockWidget, QHBoxLayout, QLabel, QVBoxLayout, QWidget

from ..analysis import albedo, lobe, plots, selection
from ..errors import SceneError
from .latest_job import LatestJob

__all__ = ["PlotsDock"]

_DEBOUNCE_MS = 150
_MODEL_NAMES = {"lambert": "Lambert", "phong": "Phong", "blinn_phong": "Blinn-Phong", "cook_torrance": "Cook-Torrance"}


def model_header(material: dict, models: list[str]) -> str:
    """What the curves are of, with the parameters that those models read only: a Lambert
    lobe under Cook-Torrance's D, G and F said the plots were of another model."""
    def one(model):
        if model == "lambert":  # its S is 0 everywhere: say why its curves lie on the axes
            return "Lambert: no specular lobe, S = 0 at every angle (all its light is kd·(n·l))"
        if model == "phong":
            return f"{_MODEL_NAMES[model]}, shininess a {material.shininess:g}"
        if model == "blinn_phong":
            return f"{_MODEL_NAMES[model]}, blinn_shininess b {material.blinn_shininess:g}"
        if model == "user":  # the file's curves: its name and the values it is drawn with
            values = ", ".join(f"{k} {v:g}" for k, v in material.user_values().items())
            return f"model file {os.path.basename(material.user_model)}" + (f", {values}" if values else "")
        return (f"Cook-Torrance, roughness {material.roughness:g}, f0 {material.f0:g}, "
                f"D {material.distribution}, G {material.geometry}, F {material.fresnel}")
    return "; ".join(one(m) for m in models)


_LOBE_STEP = 1.0  # degrees between lobe samples
_ALBEDO_STEP = 2.0  # degrees between albedo samples (the CLI uses 0.5)


class _WheelNeedsFocus(QObject):
    """A wheel over a combo box that has no focus does nothing (body_chooser.py's twin)."""

    def eventFilter(self, obj, event) -> bool:
        return event.type() == QEvent.Wheel and not obj.hasFocus()


class _Curves(QObject):
    """One background thread computing curves; ``ready(serial, result)`` on the GUI thread."""

    ready = Signal(int, object)

    def __init__(self):
        super().__init__()
        self._slot = LatestJob()
        self._thread = threading.Thread(target=self._loop, name="shadelab-plots", daemon=True)
        self._thread.start()

    def submit(self, serial: int, material: dict, models: list[str], theta_l: float) -> None:
        self._slot.put((serial, material, models, theta_l))

    def _loop(self) -> None:
        while True:
            serial, material, models, theta_l = self._slot.take()  # never stopped: a daemon thread
            try:
                theta_v = lobe.theta_v_signed_grid(_LOBE_STEP)
                lobe_curves = lobe.lobe_curves(selection.lobe_materials(material, models), theta_l, theta_v)
                theta_a = albedo.theta_v_grid(_ALBEDO_STEP)
                albedo_curves = albedo.albedo_curves(selection.albedo_materials(material, models), theta_a)
            except SceneError as e:  # a model file gone or refused (its copy removed as the window closed)
                self.ready.emit(serial, str(e))  # the note says it; the thread lives on for the next
                continue
            self.ready.emit(serial, (material, theta_l, theta_v, lobe_curves, theta_a, albedo_curves))


class PlotsDock(QDockWidget):
    """Lobe (polar) and albedo side by side, for the material of the frame on screen.
    It sits below the viewport: the polar half-disc is twice as wide as it is high."""

    def __init__(self, parent=None):
        super().__init__("Plots", parent)
        self.setObjectName("plots")
        self.setFeatures(QDockWidget.DockWidgetMovable | QDockWidget.DockWidgetFloatable
                         | QDockWidget.DockWidgetClosable)
        body = QWidget()
        column = QVBoxLayout(body)
        column.setContentsMargins(4, 2, 4, 2)
        top = QHBoxLayout()
        self.models = QComboBox()
        self.models.addItems(["this model", "all models"])
        self.models.setToolTip("Curves of the scene's model only, or of all four (Cook-Torrance's albedo is "
                               "always shown under both normalisations)")
        self.models.currentIndexChanged.connect(lambda _: self._schedule())
        # As every editor of the window: a wheel passing over it, unfocused, changes nothing
        # (Qt's default WheelFocus took the focus and switched the curves).
        self.models.setFocusPolicy(Qt.StrongFocus)
        self._wheel_guard = _WheelNeedsFocus(self)
        self.models.installEventFilter(self._wheel_guard)
        self.note = QLabel("computing the lobe and albedo...")
        self.note.setStyleSheet("color: #555")
        # Wrapped: on one line its width was the window's minimum (1065 px with the dock open).
        self.note.setWordWrap(True)
        self.note.setMinimumWidth(40)
        top.addWidget(self.models)
        top.addWidget(self.note, 1)
        column.addLayout(top)
        self.figure = Figure(figsize=(8.0, 2.8), layout="constrained")
        self.canvas = FigureCanvasQTAgg(self.figure)
        self.canvas.setMinimumSize(240, 90)  # the window shrinks to 800 x 500 with the dock open
        column.addWidget(self.canvas, 1)
        self.setWidget(body)
        self.theta_l_probe: float | None = None
        self.material: dict | None = None  # the material of the curves on screen
        self.shown = None  # (material, theta_l, models) the curves on screen were made for
        self._wanted: dict | None = None
        self._serial = 0
        self._models_asked: list[str] = []
        self._worker = _Curves()
        self._worker.ready.connect(self._draw)
        self._timer = QTimer(self, singleShot=True, interval=_DEBOUNCE_MS)
        self._timer.timeout.connect(self._compute)
        # draw_idle only schedules the Agg draw: it runs later in the event loop, and the
        # first one took 1.3 s (constrained layout, mathtext). wait_drawn waits for it.
        self._drawn = 0  # self._serial of the curves last drawn on the canvas
        self._drawing = 0  # self._serial of the curves handed to draw_idle
        self.canvas.mpl_connect("draw_event", self._canvas_drawn)

    @classmethod
    def install(cls, window) -> "PlotsDock":
        dock = cls(window)
        window.addDockWidget(Qt.BottomDockWidgetArea, dock)
        return dock

    # ---- inputs -----------------------------------------------------------------
    def scene_shown(self, scene) -> None:
        """The frame on screen was drawn from ``scene``: follow its material."""
        material = scene.material()
        if material != self._wanted:
            self._wanted = material
            self._schedule()

    def set_probe_theta_l(self, theta_l_deg: float | None) -> None:
        """The hook for the pixel probe: its light angle (degrees from the normal), or
        None when no probe is pinned (45 degrees is used)."""
        self.theta_l_probe = theta_l_deg
        self._schedule()

    @property
    def theta_l(self) -> float:
        return lobe.DEFAULT_THETA_L if self.theta_l_probe is None else float(self.theta_l_probe)

    def wanted_models(self) -> list[str]:
        scene_model = self._wanted.model if self._wanted is not None else "cook_torrance"
        return selection.parse_models("all" if self.models.currentIndex() == 1 else None, scene_model)

    def wait_drawn(self, timeout: float = 120.0) -> bool:
        """Process events until the curves asked for are on screen, drawn by matplotlib
        (screenshots, tests, the viewer benchmark: whose drag must not pay for the draw)."""
        import time

        from PySide6.QtWidgets import QApplication

        end = time.monotonic() + timeout
        while time.monotonic() < end and not self._on_screen():
            QApplication.processEvents()
            time.sleep(0.005)
        return self._on_screen()

    def _on_screen(self) -> bool:
        # A canvas out of sight (the dock closed) draws when it is next painted, not now.
        visible = self.canvas.isVisible() and self.canvas.width() > 0 and self.canvas.height() > 0
        return (not self._timer.isActive() and self.material == self._wanted
                and (self._drawn == self._drawing or not visible))

    def _canvas_drawn(self, _event) -> None:
        self._drawn = self._drawing

    # ---- computing and drawing ------------------------------------------------------
    def _schedule(self) -> None:
        if self._wanted is not None:
            self._timer.start()

    def _compute(self) -> None:
        self._serial += 1
        # Said at once: the first curves take seconds (their kernels compile on first use).
        # The figure is cleared, so that no curves of another material stand under it meanwhile.
        # (Before the first curves there is nothing to clear: no draw of an empty figure.)
        if self.material is not None and (self.material != self._wanted
                                          or self.models.currentIndex() != getattr(self, "_drawn_index", None)):
            self.figure.clear()
            self.canvas.draw_idle()
        self.note.setText(f"computing the lobe and albedo of {model_header(self._wanted, self.wanted_models())}...")
        self._worker.submit(self._serial, self._wanted, self.wanted_models(), self.theta_l)
        self._models_asked = self.wanted_models()

    def _draw(self, serial: int, result) -> None:
        if serial != self._serial:
            return  # a newer request is on its way
        if isinstance(result, str):
            self.note.setText(f"no curves: {result}")
            return
        material, theta_l, theta_v, lobe_curves, theta_a, albedo_curves = result
        self.figure.clear()
        grid = self.figure.add_gridspec(1, 2, width_ratios=(1.25, 1))
        polar = self.figure.add_subplot(grid[0], projection="polar")
        axes = self.figure.add_subplot(grid[1])
        plots.draw_lobe(polar, None, theta_l, theta_v, lobe_curves)
        polar.set_title("")  # the note above the canvas says what the lobe is
        polar.legend(fontsize=7, loc="upper left", bbox_to_anchor=(-0.12, 1.12), frameon=False)
        plots.draw_albedo(axes, theta_a, albedo_curves)
        for ax in (polar, axes):
            ax.tick_params(labelsize=7)
        for text in (axes.xaxis.label, axes.yaxis.label):
            text.set_fontsize(8)
        self._drawing = serial
        self.canvas.draw_idle()
        self.material = material
        self._drawn_index = self.models.currentIndex()
        self.shown = (material, theta_l, list(lobe_curves))
        self.lobe_curves, self.albedo_curves = lobe_curves, albedo_curves
        source = "the probe's" if self.theta_l_probe is not None else "default"
        self.note.setText(f"lobe: S in the plane of incidence, light at θ_L = {theta_l:g}° ({source}) · "
                          f"albedo: (1/π)∫S dω_L · {model_header(material, self._models_asked)}")
