"""One editor widget per scene key, made from the key's schema: its type, range and doc.

Every editor has the same small contract: ``value()``, ``set_value(v)`` (without
emitting), the ``edited`` signal, and ``show_error(text | None)``, which marks it in
place with the reason a value was refused."""
from __future__ import annotations

from PySide6.QtCore import Signal
from PySide6.QtGui import QColor
from PySide6.QtWidgets import (QCheckBox, QColorDialog, QComboBox, QDoubleSpinBox, QHBoxLayout, QLabel,
                               QPushButton, QSizePolicy, QSpinBox, QVBoxLayout, QWidget)

from ..scene import Key

__all__ = ["make_editor", "Editor"]

_BIG = 1e9  # spin box bound where a key has none


def tooltip(key: Key) -> str:
    return f"{key.name}: {key.doc}.\nAllowed: {key.allowed()}."


def _spin(key: Key, lo=None, hi=None) -> QDoubleSpinBox:
    box = QDoubleSpinBox()
    # Open bounds are allowed in the box so that a refused value is explained, not hidden.
    box.setRange(lo if lo is not None else (key.lo if key.lo is not None else -_BIG),
                 hi if hi is not None else (key.hi if key.hi is not None else _BIG))
    box.setDecimals(6 if key.name in ("tessellation.tolerance", "material.roughness") else 4)
    box.setStepType(QDoubleSpinBox.AdaptiveDecimalStepType)
    box.setKeyboardTracking(False)
    box.setToolTip(tooltip(key))
    # Share the row's width instead of asking for room for +-1e9 at full precision.
    box.setSizePolicy(QSizePolicy.Ignored, QSizePolicy.Fixed)
    box.setMinimumWidth(56)
    return box


class Editor(QWidget):
    """A row: the input widget(s) and, under them, the reason a value was refused."""

    edited = Signal(object)

    def __init__(self, key: Key):
        super().__init__()
        self.key = key
        self.setToolTip(tooltip(key))
        outer = QVBoxLayout(self)
        outer.setContentsMargins(0, 0, 0, 0)
        outer.setSpacing(1)
        self.row = QHBoxLayout()
        self.row.setContentsMargins(0, 0, 0, 0)
        outer.addLayout(self.row)
        self.error = QLabel()
        self.error.setWordWrap(True)
        self.error.setStyleSheet("color: #e0443e;")
        self.error.hide()
        outer.addWidget(self.error)
        self._setting = False

    def show_error(self, text: str | None) -> None:
        self.error.setText(text or "")
        self.error.setVisible(bool(text))
        self.setStyleSheet("QAbstractSpinBox, QComboBox { border: 1px solid #e0443e; }" if text else "")

    def _emit(self, *_):
        if not self._setting:
            self.edited.emit(self.value())

    def set_value(self, value) -> None:
        self._setting = True
        try:
            self._set(value)
        finally:
            self._setting = False


class NumberEditor(Editor):
    def __init__(self, key: Key):
        super().__init__(key)
        if key.kind == "int":
            self.box = QSpinBox()
            self.box.setRange(int(key.lo if key.lo is not None else -2 ** 31 + 1),
                              int(key.hi if key.hi is not None else 2 ** 31 - 1))
            self.box.setKeyboardTracking(False)
            self.box.setToolTip(tooltip(key))
        else:
            self.box = _spin(key)
        self.box.valueChanged.connect(self._emit)
        self.row.addWidget(self.box)

    def value(self):
        return self.box.value()

    def _set(self, value):
        if value is not None:
            self.box.setValue(value)


class VectorEditor(Editor):
    """Three or four components in a row. The full-precision values are kept, and an edit
    replaces only its own component: the boxes show three decimals, and editing X must
    not round Y and Z to what is shown."""

    def __init__(self, key: Key, labels):
        super().__init__(key)
        self.boxes = []
        self._values = [0.0] * len(labels)
        for k, label in enumerate(labels):
            box = _spin(key, -_BIG, _BIG)
            box.setDecimals(3)  # three or four to a row: keep them readable
            box.setPrefix(f"{label} ")
            box.valueChanged.connect(lambda v, k=k: self._component(k, v))
            self.row.addWidget(box)
            self.boxes.append(box)

    def _component(self, k, v):
        if not self._setting:
            self._values[k] = v
            self._emit()

    def value(self):
        return list(self._values)

    def _set(self, value):
        self._values = [float(v) for v in value]
        for b, v in zip(self.boxes, value):
            b.setValue(v)


class ChoiceEditor(Editor):
    def __init__(self, key: Key):
        super().__init__(key)
        self.box = QComboBox()
        self.box.addItems(list(key.choices))
        self.box.setToolTip(tooltip(key))
        self.box.currentTextChanged.connect(self._emit)
        self.row.addWidget(self.box)

    def value(self):
        return self.box.currentText()

    def _set(self, value):
        self.box.setCurrentText(value)


class BoolEditor(Editor):
    def __init__(self, key: Key):
        super().__init__(key)
        self.box = QCheckBox()
        self.box.setToolTip(tooltip(key))
        self.box.toggled.connect(self._emit)
        self.row.addWidget(self.box)

    def value(self):
        return self.box.isChecked()

    def _set(self, value):
        self.box.setChecked(bool(value))


class ColourEditor(Editor):
    """A colour button (Qt's colour picker) and, for light intensities that may exceed 1,
    a multiplier: value = colour * intensity."""

    def __init__(self, key: Key):
        super().__init__(key)
        self.button = QPushButton()
        self.button.setToolTip(tooltip(key))
        self.button.setMinimumWidth(64)
        self.button.clicked.connect(self._pick)
        self.row.addWidget(self.button)
        self.colour = (1.0, 1.0, 1.0)
        self.intensity = None
        if key.kind == "rgb_hdr":
            self.intensity = QDoubleSpinBox()
            self.intensity.setRange(0.0, _BIG)
            self.intensity.setDecimals(3)
            self.intensity.setSingleStep(0.1)
            self.intensity.setPrefix("x ")
            self.intensity.setKeyboardTracking(False)
            self.intensity.setToolTip(f"{key.name}: intensity multiplier of the colour (>= 0, may exceed 1)")
            self.intensity.valueChanged.connect(self._emit)
            self.row.addWidget(self.intensity)

    def _pick(self):
        chosen = QColorDialog.getColor(QColor.fromRgbF(*self.colour), self, self.key.name)
        if chosen.isValid():
            self.set_colour((chosen.redF(), chosen.greenF(), chosen.blueF()))
            self._emit()

    def set_colour(self, rgb):
        self.colour = tuple(float(c) for c in rgb)
        r, g, b = (round(255 * c) for c in self.colour)
        self.button.setStyleSheet(f"background-color: rgb({r}, {g}, {b});")
        self.button.setText(f"{self.colour[0]:.2f} {self.colour[1]:.2f} {self.colour[2]:.2f}")

    def value(self):
        k = self.intensity.value() if self.intensity is not None else 1.0
        return [c * k for c in self.colour]

    def _set(self, value):
        peak = max(value)
        if self.intensity is not None and peak > 1.0:
            self.intensity.setValue(peak)
            self.set_colour([c / peak for c in value])
        else:
            if self.intensity is not None:
                self.intensity.setValue(1.0)
            self.set_colour(value)


def make_editor(key: Key) -> Editor:
    if key.kind in ("float", "int"):
        return NumberEditor(key)
    if key.kind == "enum":
        return ChoiceEditor(key)
    if key.kind == "bool":
        return BoolEditor(key)
    if key.kind in ("rgb", "rgb_hdr"):
        return ColourEditor(key)
    labels = ("A", "B", "C", "D") if key.kind == "plane" else ("X", "Y", "Z")
    return VectorEditor(key, labels)
