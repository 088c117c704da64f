"""The parameter panel: every scene key in groups, each with a tooltip and its range."""
from __future__ import annotations

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import QComboBox, QFormLayout, QGroupBox, QLabel, QScrollArea, QVBoxLayout, QWidget

from ..scene import SCHEMA
from .controls import make_editor

__all__ = ["Panel", "GROUPS"]

GROUPS = [
    ("Body", ["body.a", "body.b", "body.height", "body.plane"]),
    ("Accuracy", ["tessellation.tolerance", "tessellation.segments"]),
    ("Object", ["object.rotation", "object.scale", "object.translation"]),
    ("Camera", ["camera.projection", "camera.fov", "camera.distance"]),
    ("Light", ["light.position", "light.ambient", "light.diffuse", "light.specular"]),
    ("Material", ["material.preset", "material.model", "material.ambient", "material.diffuse",
                  "material.specular", "material.shininess", "material.roughness", "material.f0",
                  "material.distribution", "material.geometry", "material.fresnel", "material.normalization"]),
    ("Render", ["render.shading", "render.mode", "render.background", "render.srgb", "render.cull",
                "render.ssaa"]),
]

# Scene keys the panel leaves out: the one body there is, and the size of `shadelab render`
# and export (the live view takes the window's size). Every other key of the schema is in
# the panel: one not named in GROUPS goes at the end of its section's group.
_NOT_IN_PANEL = frozenset({"body.kind", "render.width", "render.height",
                           "body.preset", "body.planes", "body.file",  # the body chooser has these
                           "material.user_model", "material.user"})  # the user model's own controls (#34)


def _groups():
    named = {k for _, keys in GROUPS for k in keys}
    title_of = {keys[0].split(".")[0]: title for title, keys in GROUPS}
    extra = {}
    for name in SCHEMA:
        if name not in named and name not in _NOT_IN_PANEL:
            extra.setdefault(title_of.get(name.split(".")[0], "Render"), []).append(name)
    return [(title, keys + extra.get(title, [])) for title, keys in GROUPS]


_LABELS = {"tessellation.tolerance": "tolerance", "tessellation.segments": "segments", "body.plane": "plane",
           "light.position": "position", "object.rotation": "rotation (deg)",
           "render.ssaa": "ssaa (export)"}


class Panel(QScrollArea):
    """Emits ``changed({key: value})`` when the user edits a control."""

    changed = Signal(dict)

    def __init__(self):
        super().__init__()
        self.setWidgetResizable(True)
        self.setHorizontalScrollBarPolicy(Qt.ScrollBarAlwaysOff)
        self.setMinimumWidth(200)  # the dock can be narrowed; rows share what width there is
        inner = QWidget()
        column = QVBoxLayout(inner)
        self.editors = {}
        for title, keys in _groups():
            box = QGroupBox(title)
            form = QFormLayout(box)
            if title == "Accuracy":
                self.accuracy = QComboBox()
                self.accuracy.addItems(["tolerance", "segments"])
                self.accuracy.setToolTip("Accuracy by a certified tolerance (model units), or by a fixed "
                                         "number of segments uniform in angle")
                self.accuracy.currentTextChanged.connect(self._switch_accuracy)
                form.addRow("by", self.accuracy)
            for name in keys:
                key = SCHEMA[name]
                editor = make_editor(key)
                editor.edited.connect(lambda value, name=name: self.changed.emit({name: value}))
                label = QLabel(_LABELS.get(name, key.leaf))
                label.setToolTip(editor.toolTip())
                form.addRow(label, editor)
                self.editors[name] = editor
            if title == "Accuracy":
                self.stats = QLabel()
                self.stats.setWordWrap(True)  # a long line wraps instead of widening the dock
                self.stats.setToolTip("The certified maximum deviation achieved, and the polyhedron's counts")
                form.addRow(self.stats)
            column.addWidget(box)
        column.addStretch(1)
        self.setWidget(inner)

    def _switch_accuracy(self, which: str):
        name = f"tessellation.{which}"
        self.changed.emit({name: self.editors[name].value()})

    def show_scene(self, scene, skip=(), only=None) -> None:
        """Put the scene's values into every control (or those in ``only``), but those in
        ``skip`` (the one being edited, and refused ones, which keep what the user typed)."""
        material = scene.material()
        for name, editor in self.editors.items():
            if name in skip or (only is not None and name not in only):
                continue
            if name.startswith("material.") and name != "material.preset":
                value = getattr(material, name.split(".", 1)[1])
            elif name == "tessellation.tolerance" and scene[name] is None:
                value = SCHEMA[name].default  # ready for the switch back to a tolerance
            else:
                value = scene[name]
            if value is not None:
                editor.set_value(list(value) if isinstance(value, tuple) else value)
        by_segments = scene["tessellation.segments"] is not None
        self.accuracy.blockSignals(True)
        self.accuracy.setCurrentText("segments" if by_segments else "tolerance")
        self.accuracy.blockSignals(False)
        self.editors["tessellation.segments"].setEnabled(by_segments)
        self.editors["tessellation.tolerance"].setEnabled(not by_segments)

    def show_mesh(self, mesh) -> None:
        segments = self.editors["tessellation.segments"]
        if not segments.isEnabled():  # show what the tolerance needed, ready to switch
            segments.set_value(mesh.segments)
        self.stats.setText(f"deviation {mesh.max_deviation:.3g} · {mesh.segments:,} segments · "
                           f"{len(mesh.triangles):,} triangles")

    def show_refusals(self, refused: dict) -> None:
        """Mark each refused key in place with its reason; clear the marks of the others."""
        for name, editor in self.editors.items():
            editor.show_error(refused.get(name))
