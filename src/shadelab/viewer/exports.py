"""Exporting from the viewer: an image at a chosen size (with a progress dialog), a mesh
in the form chosen in the file dialog, with the scene's material."""
from __future__ import annotations

import threading

from PySide6.QtCore import QObject, Qt, Signal
from PySide6.QtWidgets import (QApplication, QCheckBox, QDialog, QDialogButtonBox, QFileDialog, QFormLayout,
                               QMessageBox, QProgressDialog, QSpinBox)

from ..errors import SceneError
from ..files import write_atomic
from ..geometry import MeshForm, PbrMaterial, export_mesh
from ..image_io import encode_png
from ..pipeline import Renderer
from ..scene import MAX_SIZE

__all__ = ["ExportImageDialog", "export_image", "export_mesh_file", "export_mesh_dialog", "MESH_FILTERS"]


class ExportImageDialog(QDialog):
    """Width, height and supersampling of the exported image: the width and ssaa from the
    scene's [render], the height from the viewport's aspect (so the export frames what is
    on screen); changing either size keeps that aspect while "keep the viewport's aspect"
    is ticked."""

    def __init__(self, scene, aspect: float | None = None, parent=None, remembered=None):
        super().__init__(parent)
        self.scene = scene
        self.setWindowTitle("Export image")
        # No viewport to follow (a dialog on its own): the scene's own size and aspect.
        self.aspect = aspect if aspect else scene["render.width"] / scene["render.height"]
        form = QFormLayout(self)
        self.width_box, self.height_box, self.ssaa_box = QSpinBox(), QSpinBox(), QSpinBox()
        for box, key, hi, tip in ((self.width_box, "render.width", MAX_SIZE, "image width in pixels"),
                                  (self.height_box, "render.height", MAX_SIZE, "image height in pixels"),
                                  (self.ssaa_box, "render.ssaa", 8, "k x k samples per pixel")):
            box.setRange(1, hi)
            box.setValue(scene[key])
            box.setToolTip(f"{key}: {tip}, 1 to {hi}")
            form.addRow(key.split(".")[1], box)
        self.keep = QCheckBox("keep the viewport's aspect")
        self.keep.setChecked(True)
        form.addRow(self.keep)
        self._following = False
        self.width_box.valueChanged.connect(lambda v: self._follow(self.height_box, v / self.aspect))
        self.height_box.valueChanged.connect(lambda v: self._follow(self.width_box, v * self.aspect))
        self._restore(remembered)
        self._follow(self.height_box, self.width_box.value() / self.aspect)
        buttons = QDialogButtonBox(QDialogButtonBox.Ok | QDialogButtonBox.Cancel)
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        form.addRow(buttons)

    def remembered(self) -> str:
        """What the next export offers again: "width height ssaa keep" (QSettings text)."""
        return " ".join(str(v) for v in (self.width_box.value(), self.height_box.value(), self.ssaa_box.value(),
                                         int(self.keep.isChecked())))

    def _restore(self, text) -> None:
        """The last export's choices (``remembered``); anything unreadable is ignored."""
        try:
            width, height, ssaa, keep = (int(v) for v in str(text).split())
        except (TypeError, ValueError):
            return
        self.keep.setChecked(bool(keep))
        for box, value in ((self.width_box, width), (self.height_box, height), (self.ssaa_box, ssaa)):
            if box.minimum() <= value <= box.maximum():
                box.blockSignals(True)
                box.setValue(value)
                box.blockSignals(False)

    def _follow(self, box, value):
        if self._following or not self.keep.isChecked():
            return
        self._following = True
        box.setValue(max(1, min(MAX_SIZE, round(value))))
        self._following = False

    def accept(self):
        """Closes only on a size the scene accepts (the schema's sample limit, as everywhere)."""
        try:
            self.scene.updated(self.changes())
        except SceneError as e:
            QMessageBox.warning(self, "Export image", str(e))
            return
        super().accept()

    def changes(self) -> dict:
        return {"render.width": self.width_box.value(), "render.height": self.height_box.value(),
                "render.ssaa": self.ssaa_box.value()}


class _Progress(QObject):
    step = Signal(int, int)
    done = Signal(object)


def export_image(parent, scene, path: str) -> bool:
    """Render ``scene`` at its [render] size in a thread, tile by tile, with a progress
    dialog that can cancel; write the PNG atomically. True when written."""
    dialog = QProgressDialog("Rendering...", "Cancel", 0, 1, parent)
    dialog.setWindowTitle("Export image")
    dialog.setWindowModality(Qt.WindowModal)
    dialog.setMinimumDuration(300)
    relay = _Progress()
    relay.step.connect(lambda done, total: (dialog.setMaximum(total), dialog.setValue(done)))
    outcome = {}
    relay.done.connect(lambda result: outcome.setdefault("result", result))

    def work():
        try:
            image = Renderer().render(scene, progress=lambda d, t: (relay.step.emit(d, t),
                                                                     not dialog.wasCanceled())[1])
            relay.done.emit(image)
        except Exception as e:  # shown to the user, never a crash of the window
            relay.done.emit(e)

    thread = threading.Thread(target=work, daemon=True)
    thread.start()
    while "result" not in outcome:
        QApplication.processEvents()
        thread.join(0.01)
    dialog.close()
    result = outcome["result"]
    if isinstance(result, Exception):
        QMessageBox.warning(parent, "Export failed", str(result))
        return False
    if result is None:  # cancelled
        return False
    try:
        write_atomic(path, encode_png(result))
    except SceneError as e:
        QMessageBox.warning(parent, "Export failed", str(e))
        return False
    return True


# The file dialog's type filters double as the choice of form (what `shadelab mesh` takes
# as --closed and --polygons), so the export needs no dialog of its own.
MESH_FILTERS = {
    "Meshes with normals, sharp rims (*.obj *.ply *.glb *.stl)": MeshForm(),
    "Closed meshes: shared vertices, no normals (*.obj *.ply *.glb *.stl)": MeshForm(closed=True),
    "Polygons: caps and side quads (*.obj *.ply)": MeshForm(polygons=True),
}


def export_mesh_file(parent, mesh, path: str, form: MeshForm = MeshForm(),
                     material: PbrMaterial | None = None) -> bool:
    try:
        export_mesh(mesh, path, form, material)
    except SceneError as e:
        QMessageBox.warning(parent, "Export failed", str(e))
        return False
    return True


def export_mesh_dialog(parent, mesh, scene, start: str = "cone.glb") -> str | None:
    """Ask for a file (starting at ``start``) and a form, then write ``mesh`` with ``scene``'s
    material. The path written, or None (cancelled or failed, the latter said in a box)."""
    path, chosen = QFileDialog.getSaveFileName(parent, "Export mesh", start, ";;".join(MESH_FILTERS))
    if not path:
        return None
    done = export_mesh_file(parent, mesh, path, MESH_FILTERS.get(chosen, MeshForm()), PbrMaterial.from_scene(scene))
    return path if done else None
