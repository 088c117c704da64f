"""The body chooser: a dock with the lab variant (body preset), the body kind, a mesh file,
and the list of further cutting planes (body.planes) to add, remove and edit.

Each edit goes to the window as a scene change, like the parameter panel's, so it is
validated (and refused with the reason) the same way. A plane row reads "A, B, C, D" and
keeps A x + B y + C z + D <= 0.
"""
from __future__ import annotations

from PySide6.QtCore import QEvent, QObject, Qt, Signal
from PySide6.QtWidgets import (QComboBox, QDockWidget, QFileDialog, QFormLayout, QHBoxLayout, QLabel, QListWidget,
                               QListWidgetItem, QPushButton, QVBoxLayout, QWidget)

from ..scene import SCHEMA

__all__ = ["BodyChooser", "install_body_chooser"]

_KEEP = "(choose a lab variant)"


def _row_text(plane) -> str:
    return ", ".join(f"{c:g}" for c in plane)


def parse_row(text: str):
    """[A, B, C, D] from "A, B, C, D" (commas or spaces), or None."""
    parts = [p for p in text.replace(",", " ").replace("[", " ").replace("]", " ").split() if p]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        return None
    return values if len(values) == 4 else None


class _WheelNeedsFocus(QObject):
    """A wheel over a combo box that has no focus does nothing (Qt's combo box takes the
    focus and changes its choice: a wheel passing over "variant" replaced the body)."""

    def eventFilter(self, obj, event) -> bool:
        return event.type() == QEvent.Wheel and not obj.hasFocus()


class BodyChooser(QWidget):
    """Emits ``changed({key: value})`` for body.preset, body.kind, body.file and body.planes."""

    changed = Signal(dict)

    def __init__(self):
        super().__init__()
        form = QFormLayout()
        self.preset = QComboBox()
        self.preset.addItems([_KEEP] + [c for c in SCHEMA["body.preset"].choices if c != "none"])
        self.preset.setToolTip("A lab variant's body: sets every body key (kind, sizes, planes)")
        self.preset.activated.connect(self._preset_chosen)
        form.addRow("variant", self.preset)
        self.kind = QComboBox()
        self.kind.addItems(list(SCHEMA["body.kind"].choices))
        self.kind.setToolTip(SCHEMA["body.kind"].doc)
        self.kind.activated.connect(lambda _: self.changed.emit({"body.kind": self.kind.currentText()}))
        form.addRow("kind", self.kind)
        self.open_mesh = QPushButton("Mesh file…")
        self.open_mesh.setToolTip("Draw a mesh file (OBJ, PLY, STL, glTF) as the body")
        self.open_mesh.clicked.connect(self._choose_file)
        form.addRow("", self.open_mesh)
        column = QVBoxLayout(self)
        column.addLayout(form)
        caption = QLabel("Cutting planes: A, B, C, D keeps A·x + B·y + C·z + D ≤ 0")
        caption.setWordWrap(True)  # on one line it held the dock (and the window) 357 px wide
        column.addWidget(caption)
        self.planes = QListWidget()
        self.planes.setToolTip("Double-click a plane to edit it")
        self.planes.itemChanged.connect(lambda _: self._send_planes())
        column.addWidget(self.planes)
        buttons = QHBoxLayout()
        self.add = QPushButton("Add plane")
        self.add.clicked.connect(self._add_plane)
        self.remove = QPushButton("Remove")
        self.remove.clicked.connect(self._remove_plane)
        buttons.addWidget(self.add)
        buttons.addWidget(self.remove)
        column.addLayout(buttons)
        self.problem = QLabel()
        self.problem.setStyleSheet("color: #e0443e;")
        self.problem.setWordWrap(True)
        column.addWidget(self.problem)
        column.addStretch(1)
        self._height = 2.0
        self._wheel_guard = _WheelNeedsFocus(self)
        for combo in (self.preset, self.kind):
            combo.setFocusPolicy(Qt.StrongFocus)  # not WheelFocus: a wheel passing over it takes no focus
            combo.installEventFilter(self._wheel_guard)

    # ---- from the scene ------------------------------------------------------------------
    def show_scene(self, scene) -> None:
        self.kind.setCurrentText(scene["body.kind"])
        self._height = float(scene["body.height"])
        self.planes.blockSignals(True)
        self.planes.clear()
        for plane in scene["body.planes"] or ():
            self._append(plane)
        self.planes.blockSignals(False)
        self.problem.clear()

    # ---- to the scene ------------------------------------------------------------------
    def _append(self, plane):
        item = QListWidgetItem(_row_text(plane))
        item.setFlags(item.flags() | Qt.ItemIsEditable)
        self.planes.addItem(item)

    def _preset_chosen(self, index: int):
        name = self.preset.itemText(index)
        if name != _KEEP:
            self.changed.emit({"body.preset": name})

    def _choose_file(self):
        path, _ = QFileDialog.getOpenFileName(self, "Mesh file", "", "Meshes (*.obj *.ply *.stl *.glb *.gltf *.off)")
        if path:
            self.changed.emit({"body.kind": "mesh", "body.file": path})

    def _add_plane(self):
        self._append([0.0, 0.0, 1.0, -0.5 * self._height])  # a cut halfway up: keeps the lower half
        self._send_planes()

    def _remove_plane(self):
        for item in self.planes.selectedItems():
            self.planes.takeItem(self.planes.row(item))
        self._send_planes()

    def rows(self):
        """The planes as typed: a list of [A, B, C, D], or None where a row does not parse."""
        out = []
        for i in range(self.planes.count()):
            row = parse_row(self.planes.item(i).text())
            if row is None:
                self.problem.setText(f"plane {i + 1}: \"{self.planes.item(i).text()}\" is not four numbers A, B, C, D")
                return None
            out.append(row)
        self.problem.clear()
        return out

    def _send_planes(self):
        rows = self.rows()
        if rows is not None:
            self.changed.emit({"body.planes": rows})


def install_body_chooser(window) -> BodyChooser:
    """The chooser in its own dock beside the parameters; it follows every scene the
    parameter panel is shown (a refused change leaves the window's scene, so the chooser
    shows what is in effect)."""
    chooser = BodyChooser()
    chooser.changed.connect(lambda changes: window.apply(changes, from_panel=True))
    dock = QDockWidget("Body", window)
    dock.setObjectName("body_chooser")
    dock.setWidget(chooser)
    dock.setFeatures(QDockWidget.DockWidgetMovable | QDockWidget.DockWidgetFloatable | QDockWidget.DockWidgetClosable)
    window.addDockWidget(Qt.RightDockWidgetArea, dock)
    window.tabifyDockWidget(window.parameters_dock, dock)
    window.parameters_dock.raise_()
    show = window.panel.show_scene

    def show_both(scene, *args, **kwargs):
        show(scene, *args, **kwargs)
        chooser.show_scene(scene)

    window.panel.show_scene = show_both
    chooser.show_scene(window.scene)
    return chooser
