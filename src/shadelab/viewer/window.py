"""The main window: the scene being edited, its viewport, panel, menus and files."""
from __future__ import annotations

import time
from pathlib import Path

from PySide6.QtCore import QSettings, Qt
from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import QApplication, QDockWidget, QFileDialog, QLabel, QMainWindow, QMessageBox

from ..errors import SceneError
from ..files import write_atomic
from ..scene import Scene
from .exports import ExportImageDialog, export_image, export_mesh_dialog
from .panel import Panel
from .plots_dock import PlotsDock
from .probe_dock import install_probe
from .reference import ReferenceCompare
from .render_worker import RenderRequest, RenderWorker
from .term_view_dock import install_term_views
from .viewport import Viewport

__all__ = ["MainWindow"]

_VIEW_KEYS = ("object.rotation", "object.scale", "object.translation")
_MAX_RECENT = 8

# Single keys of the View menu: (key, scene key, value, menu text).
_KEYS = [
    ("S", "render.mode", "shaded", "Shaded"), ("W", "render.mode", "wireframe", "Wireframe"),
    ("H", "render.mode", "hidden_line", "Hidden lines removed"), ("E", "render.mode", "shaded_edges",
                                                                  "Shaded with edges"),
    ("F", "render.shading", "flat", "Flat shading"), ("G", "render.shading", "gouraud", "Gouraud shading"),
    ("P", "render.shading", "phong", "Phong shading (per pixel)"),
    ("1", "material.model", "lambert", "Lambert"), ("2", "material.model", "phong", "Phong model"),
    ("3", "material.model", "blinn_phong", "Blinn-Phong model"),
    ("4", "material.model", "cook_torrance", "Cook-Torrance model"),
]


def settings() -> QSettings:
    return QSettings(QSettings.IniFormat, QSettings.UserScope, "shadelab", "shadelab")


class MainWindow(QMainWindow):
    def __init__(self, scene: Scene, path: str | None = None):
        super().__init__()
        self.scene = scene
        self.path = Path(path) if path else None
        self.dirty = False
        self.view_home = {k: scene[k] for k in _VIEW_KEYS}
        self.last_frame = None
        self.last_ms = None  # predicted time of a full-size frame
        self._frames_shown = 0
        self.shown_serial = 0
        self._serial = 0
        self.worker = RenderWorker()
        self.worker.finished.connect(self._frame_done)
        self.viewport = Viewport(self)
        self.viewport.changed.connect(self.apply)
        self.viewport.reset_requested.connect(self.reset_view)
        self.setCentralWidget(self.viewport)
        self.panel = Panel()
        self.panel.changed.connect(lambda changes: self.apply(changes, from_panel=True))
        dock = QDockWidget("Parameters", self)
        dock.setObjectName("parameters")
        dock.setWidget(self.panel)
        dock.setFeatures(QDockWidget.DockWidgetMovable | QDockWidget.DockWidgetFloatable)
        self.addDockWidget(Qt.RightDockWidgetArea, dock)
        self.status = QLabel()
        self.statusBar().addPermanentWidget(self.status, 1)
        self.plots = PlotsDock.install(self)  # lobe and albedo of the material on screen
        self.reference = ReferenceCompare.install(self)  # pin, wipe, difference map, PSNR / dE
        self._build_menus()
        self.probe = install_probe(self)
        # The Plots dock draws its lobe at the pinned probe's light angle.
        self.probe.updated.connect(lambda r: self.plots.set_probe_theta_l(r["theta_l"] if r and r["hit"] else None))
        self.panel.show_scene(scene)
        self.resize(1200, 800)
        self._restore_layout()
        self._update_title()
        self.request_render()

    # ---- the scene ------------------------------------------------------------------
    def apply(self, changes: dict, from_panel: bool = False) -> bool:
        """Validate and apply; on a refused value keep the last valid scene, say why in place.
        from_panel: the change came from one of its controls, which is left as the user has it."""
        try:
            scene = self.scene.updated(changes)
        except SceneError as e:
            message = str(e)
            named = message.split(" ", 1)[0]
            target = named if named in self.panel.editors else next(iter(changes))
            self.panel.show_error(target, message)
            self.statusBar().showMessage(message, 8000)
            return False
        self.scene = scene
        self.dirty = True
        edited = next(iter(changes)) if from_panel and len(changes) == 1 else None
        # A gesture changes a key or two, dozens of times a second: refresh just those.
        only = None if from_panel or "material.preset" in changes else set(changes)
        self.panel.show_scene(scene, skip=edited if edited != "material.preset" else None, only=only)
        self._update_title()
        self.request_render()
        return True

    def reset_view(self):
        self.apply(dict(self.view_home))

    def set_scene(self, scene: Scene, path: str | None):
        self.scene = scene
        self.path = Path(path) if path else None
        self.dirty = False
        self.view_home = {k: scene[k] for k in _VIEW_KEYS}
        self.panel.show_scene(scene)
        self._update_title()
        self.request_render()

    # ---- frames ---------------------------------------------------------------------
    def request_render(self):
        self._serial += 1
        w, h = self.viewport.render_size(self.last_ms)
        self.worker.submit(RenderRequest(self._serial, self.scene, w, h, self.viewport.show_light,
                                         self.viewport.interacting))

    def _frame_done(self, result):
        if result.request.serial < self.shown_serial:
            return
        self.shown_serial = result.request.serial
        if result.image is None:
            self.statusBar().showMessage(f"render failed: {result.error}", 10000)
            return
        self.viewport.show_frame(self.reference.compose(result.image, result.request.scene))
        self.plots.scene_shown(result.request.scene)
        self.last_frame = result.frame
        self.term_views.frame_shown(result.legend)
        self.probe.frame_shown(result.frame)
        if self._frames_shown:  # the first frame also loads the kernels: no guide to speed
            # Predict a full-size frame from this one, whatever size it was drawn at.
            full = self.viewport.render_size(None)
            predicted = result.ms * (full[0] * full[1]) / (result.image.shape[0] * result.image.shape[1])
            # Smoothed, so that one slow frame does not throw the next one to a quarter size.
            self.last_ms = predicted if self.last_ms is None else 0.7 * self.last_ms + 0.3 * predicted
        self._frames_shown += 1
        mesh = result.mesh
        self.panel.show_mesh(mesh)
        fps = 1000.0 / result.ms if result.ms > 0 else float("inf")
        size = f"{result.image.shape[1]}x{result.image.shape[0]}"
        self.status.setText(f"{result.ms:.1f} ms ({fps:.0f} fps) at {size} · {len(mesh.triangles):,} triangles · "
                            f"deviation {mesh.max_deviation:.3g}")

    def render_now(self, timeout: float = 120.0) -> bool:
        """Render the current state and wait until it is on screen (tests, screenshots)."""
        self.request_render()
        target = self._serial
        end = time.monotonic() + timeout
        while self.shown_serial < target and time.monotonic() < end:
            QApplication.processEvents()
            time.sleep(0.002)
        return self.shown_serial >= target

    # ---- menus ------------------------------------------------------------------------
    def _action(self, menu, text, slot, shortcut=None, tip=None):
        action = QAction(text, self)
        if shortcut:
            action.setShortcut(QKeySequence(shortcut))
        if tip:
            action.setToolTip(tip)
            action.setStatusTip(tip)
        action.triggered.connect(slot)
        menu.addAction(action)
        return action

    def _build_menus(self):
        bar = self.menuBar()
        file = bar.addMenu("&File")
        self._action(file, "&Open scene...", self.open_scene, QKeySequence.Open)
        self.recent_menu = file.addMenu("Open &recent")
        self._action(file, "&Save scene", self.save_scene, QKeySequence.Save)
        self._action(file, "Save scene &as...", self.save_scene_as, QKeySequence("Ctrl+Shift+S"))
        file.addSeparator()
        self._action(file, "&Export image...", self.export_image, QKeySequence("Ctrl+E"))
        self._action(file, "Export &mesh...", self.export_mesh, QKeySequence("Ctrl+M"))
        file.addSeparator()
        self._action(file, "&Quit", self.close, QKeySequence.Quit)
        view = bar.addMenu("&View")
        for key, name, value, text in _KEYS:
            self._action(view, text, lambda _=False, n=name, v=value: self.apply({n: v}), key,
                         f"{name} = \"{value}\"")
        view.addSeparator()
        self.term_views = install_term_views(self, view)
        self._action(view, "Show/hide the &light marker", self.toggle_light, "L")
        self._action(view, "&Reset view", self.reset_view, "R", "Back to the scene's own rotation, scale and "
                                                                "translation (also: double-click)")
        self._refresh_recent()

    def toggle_light(self):
        self.viewport.show_light = not self.viewport.show_light
        self.request_render()

    # ---- files ----------------------------------------------------------------------------
    def _update_title(self):
        name = self.path.name if self.path else "untitled"
        self.setWindowTitle(f"{name}{' *' if self.dirty else ''} — shadelab")

    def _settings(self):
        return settings()

    def _refresh_recent(self):
        self.recent_menu.clear()
        for p in self._settings().value("recent", [], list) or []:
            self._action(self.recent_menu, p, lambda _=False, p=p: self.open_scene(p))

    def _remember(self, path: Path):
        s = self._settings()
        recent = [str(path)] + [p for p in (s.value("recent", [], list) or []) if p != str(path)]
        s.setValue("recent", recent[:_MAX_RECENT])
        self._refresh_recent()

    def maybe_keep_changes(self) -> bool:
        """True when it is fine to drop the current scene (saved, discarded, or unchanged)."""
        if not self.dirty:
            return True
        answer = QMessageBox.question(self, "Unsaved changes", "The scene has unsaved changes. Save them?",
                                      QMessageBox.Save | QMessageBox.Discard | QMessageBox.Cancel)
        if answer == QMessageBox.Save:
            return self.save_scene()
        return answer == QMessageBox.Discard

    def open_scene(self, path: str | None = None):
        if not self.maybe_keep_changes():
            return
        if not path:
            path, _ = QFileDialog.getOpenFileName(self, "Open scene", str(self.path or ""), "Scenes (*.toml)")
            if not path:
                return
        try:
            scene = Scene.load(path)
        except SceneError as e:
            QMessageBox.warning(self, "Cannot open scene", str(e))
            return
        self.set_scene(scene, path)
        self._remember(Path(path))

    def save_scene(self) -> bool:
        if self.path is None:
            return self.save_scene_as()
        return self._write_scene(self.path)

    def save_scene_as(self) -> bool:
        path, _ = QFileDialog.getSaveFileName(self, "Save scene", str(self.path or "scene.toml"), "Scenes (*.toml)")
        if not path:
            return False
        if not path.endswith(".toml"):
            path += ".toml"
        return self._write_scene(Path(path))

    def _write_scene(self, path: Path) -> bool:
        try:
            write_atomic(path, self.scene.to_toml().encode("utf-8"))
        except SceneError as e:
            QMessageBox.warning(self, "Cannot save scene", str(e))
            return False
        self.path, self.dirty = path, False
        self._remember(path)
        self._update_title()
        return True

    def export_image(self):
        dialog = ExportImageDialog(self.scene, self)
        if dialog.exec():
            path, _ = QFileDialog.getSaveFileName(self, "Export image", "shadelab.png", "PNG images (*.png)")
            if path:
                export_image(self, self.scene.updated(dialog.changes()), path)

    def export_mesh(self):
        export_mesh_dialog(self, self.worker.renderer.mesh, self.scene)

    # ---- layout -------------------------------------------------------------------------
    def _restore_layout(self):
        s = self._settings()
        geometry, state = s.value("geometry"), s.value("state")
        if geometry is not None:
            self.restoreGeometry(geometry)
        if state is not None:
            self.restoreState(state)

    def closeEvent(self, event):
        if not self.maybe_keep_changes():
            event.ignore()
            return
        s = self._settings()
        s.setValue("geometry", self.saveGeometry())
        s.setValue("state", self.saveState())
        self.worker.stop()
        self.probe.stop()
        event.accept()
