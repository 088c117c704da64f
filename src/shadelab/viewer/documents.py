"""The window's files: open, save (asking first while a value is refused), recent files,
and the image and mesh exports with their remembered names."""
from __future__ import annotations

from pathlib import Path

from PySide6.QtWidgets import QFileDialog, QMessageBox

from ..errors import SceneError
from ..files import write_atomic
from ..scene import Scene, foreign_tables_text
from .exports import ExportImageDialog, export_image, export_mesh_dialog

__all__ = ["Documents"]

_MAX_RECENT = 8


class Documents:
    """Files of one MainWindow (``window``): its scene path, recent files, exports."""

    def __init__(self, window, path: str | None):
        self.window = window
        self.path = Path(path) if path else None
        self.recent_menu = None

    def _settings(self):
        from .window import settings

        return settings()

    # ---- recent files ---------------------------------------------------------------
    def refresh_recent(self):
        self.recent_menu.clear()
        for p in self._settings().value("recent", [], list) or []:
            action = self.recent_menu.addAction(p)
            action.triggered.connect(lambda _=False, p=p: self.open_scene(p))

    def remember(self, path: Path):
        s = self._settings()
        recent = [str(path)] + [p for p in (s.value("recent", [], list) or []) if p != str(path)]
        s.setValue("recent", recent[:_MAX_RECENT])
        self.refresh_recent()

    # ---- scenes ----------------------------------------------------------------------
    def maybe_keep_changes(self) -> bool:
        """True when it is fine to drop the current scene (saved, discarded, or unchanged)."""
        if not self.window.dirty:
            return True
        answer = QMessageBox.question(self.window, "Unsaved changes", "The scene has unsaved changes. Save them?",
                                      QMessageBox.Save | QMessageBox.Discard | QMessageBox.Cancel)
        if answer == QMessageBox.Save:
            return self.save_scene()
        return answer == QMessageBox.Discard

    def new_scene(self):
        """File -> New: the default scene, untitled."""
        if self.maybe_keep_changes():
            self.window.set_scene(Scene.default(), None)

    def open_scene(self, path: str | None = None):
        if not self.maybe_keep_changes():
            return
        if not path:
            path, _ = QFileDialog.getOpenFileName(self.window, "Open scene", str(self.path or ""), "Scenes (*.toml)")
            if not path:
                return
        try:
            scene = Scene.load(path)
        except SceneError as e:
            QMessageBox.warning(self.window, "Cannot open scene", str(e))
            return
        self.window.set_scene(scene, path)
        self.remember(Path(path))

    def refused_ok(self) -> bool:
        """While a value is refused, the scene saved would not be what the panel shows: say
        which values, and save the last valid scene only if the user says so."""
        refused = self.window.refused
        if not refused:
            return True
        listed = "\n".join(f"• {m}" for m in refused.values())
        answer = QMessageBox.question(
            self.window, "Refused values",
            f"These values were refused and are not part of the scene:\n\n{listed}\n\n"
            "Save the last valid scene (with the values from before them)?",
            QMessageBox.Save | QMessageBox.Cancel, QMessageBox.Cancel)
        return answer == QMessageBox.Save

    def save_scene(self) -> bool:
        if self.path is None:
            return self.save_scene_as()
        return self.refused_ok() and self.write_scene(self.path)

    def save_scene_as(self) -> bool:
        if not self.refused_ok():
            return False
        path, _ = QFileDialog.getSaveFileName(self.window, "Save scene", str(self.path or "scene.toml"),
                                              "Scenes (*.toml)")
        if not path:
            return False
        if not path.endswith(".toml"):
            path += ".toml"
        return self.write_scene(Path(path))

    def scene_text(self, path: Path) -> str:
        """The TOML written at ``path``: the scene (``text_of_scene``: user_model_panel
        names the model file itself there, not the window's copy), then the tables of the
        file it came from that are not the scene ([report]: scene.FOREIGN_TABLES)."""
        text = self.text_of_scene(self.window.scene, Path(path).parent)
        return text + foreign_tables_text(self.path)

    @staticmethod
    def text_of_scene(scene, folder: Path) -> str:
        return scene.to_toml()

    def write_scene(self, path: Path) -> bool:
        try:
            write_atomic(path, self.scene_text(Path(path)).encode("utf-8"))
        except SceneError as e:
            QMessageBox.warning(self.window, "Cannot save scene", str(e))
            return False
        self.path = path
        self.window.mark_saved()
        self.remember(path)
        self.window._update_title()
        return True

    # ---- exports -----------------------------------------------------------------------
    def _export_path(self, key: str, default: str, title: str, filters: str) -> str:
        """Ask for a file name, starting from the last one used for this export."""
        last = self._settings().value(key, "") or str(Path.cwd() / default)
        path, _ = QFileDialog.getSaveFileName(self.window, title, last, filters)
        if path:
            self._settings().setValue(key, path)
        return path

    def export_image(self):
        w, h = self.window.viewport.full_size()
        settings = self._settings()
        dialog = ExportImageDialog(self.window.scene, w / h, self.window, remembered=settings.value("export/size"))
        if not dialog.exec():
            self.window.statusBar().showMessage("Export image cancelled", 5000)
            return
        path = self._export_path("export/image", "shadelab.png", "Export image", "PNG images (*.png)")
        if not path:
            self.window.statusBar().showMessage("Export image cancelled", 5000)
            return
        changes = dialog.changes()
        settings.setValue("export/size", dialog.remembered())  # offered again next time
        done = export_image(self.window, self.window.scene.updated(changes), path)
        size = f"{changes['render.width']}×{changes['render.height']}"
        self.window.statusBar().showMessage(f"Exported a {size} image to {path}" if done
                                            else "Export image cancelled or failed: nothing written", 8000)

    def export_mesh(self):
        """The file dialog's type chooses the form (sharp rims, closed, polygons)."""
        # The default: a glTF binary, which every glTF viewer opens with its normals and the
        # scene's material (a .ply of the default form has open, split rims there).
        last = self._settings().value("export/mesh", "") or str(Path.cwd() / "cone.glb")
        path = export_mesh_dialog(self.window, self.window.worker.renderer.mesh, self.window.scene, last)
        if path:
            self._settings().setValue("export/mesh", path)
        self.window.statusBar().showMessage(f"Exported the mesh to {path}" if path
                                            else "Export mesh cancelled or failed: nothing written", 8000)
