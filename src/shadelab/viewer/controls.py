"""One editor widget per scene key, made from the key's schema: its type, range and doc.

Every editor has the same small contract: ``value()``, ``set_value(v)`` (without
emitting), the ``edited`` signal, and ``show_error(text | None)``, which marks it in
place with the reason a value was refused."""
from __future__ import annotations

from PySide6.QtCore import QPoint, QRect, Qt, Signal
from PySide6.QtGui import QColor
from PySide6.QtWidgets import (QCheckBox, QColorDialog, QComboBox, QGridLayout, QHBoxLayout, QLabel, QPushButton, QSizePolicy,
                               QSpinBox, QVBoxLayout, QWidget)

from ..scene import Key
from .fields import NumberBox

__all__ = ["make_editor", "Editor", "place_beside"]

_INT_BOUND = 2 ** 31 - 1  # QSpinBox's own limit; the scene says what is allowed inside it


def tooltip(key: Key) -> str:
    return f"{key.name}: {key.doc}.\nAllowed: {key.allowed()}."


def words(key: Key) -> str:
    """The parameter in words, for titles: 'Material: diffuse reflectance kd'."""
    doc = key.doc.split(" (")[0]
    if doc.startswith(key.section + " "):  # "light ambient intensity Ia" under "Light:"
        doc = doc[len(key.section) + 1:]
    return f"{key.section.capitalize()}: {doc}"


def _spin(key: Key) -> NumberBox:
    box = NumberBox()
    box.setFocusPolicy(Qt.StrongFocus)  # a wheel passing over it must not take the focus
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
        self._error: str | None = None

    def show_error(self, text: str | None) -> None:
        # Called for every control on every gesture step (up to 120 a second), and
        # setStyleSheet re-polishes the widget even when the sheet is the same: only
        # changes are worth that. (The GUI thread's load during a drag slows the render
        # thread, which needs the GIL between kernels.)
        if (text or None) == self._error:
            return
        self._error = text or None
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
            # The widest range the widget has: an out-of-range count is refused with the
            # reason by the scene, never clamped here.
            self.box.setRange(-_INT_BOUND, _INT_BOUND)
            self.box.setKeyboardTracking(False)
            self.box.setFocusPolicy(Qt.StrongFocus)
            self.box.setToolTip(tooltip(key))
        else:
            self.box = _spin(key)
            self.box.beyond.connect(self.edited.emit)  # refused by the scene, with its reason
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
        # As many components a row as show their numbers whole (re-laid as the panel's width
        # or the numbers change): in one row at the panel's default width each box cut its
        # number ("D -1.2" shown as "D -1.", "X -123.457" as "X -12").
        self.grid = QGridLayout()
        self.grid.setContentsMargins(0, 0, 0, 0)
        self.grid.setSpacing(4)
        self.row.addLayout(self.grid)
        self._per_row = 0
        for k, label in enumerate(labels):
            box = _spin(key)
            box.setPrefix(f"{label} ")
            box.valueChanged.connect(lambda v, k=k: self._component(k, v))
            box.beyond.connect(lambda v, k=k: self.edited.emit([v if i == k else c for i, c in enumerate(self._values)]))
            box.lineEdit().textEdited.connect(lambda _: self._relayout())
            self.boxes.append(box)
        self._relayout()

    def resizeEvent(self, event):
        super().resizeEvent(event)
        self._relayout()

    def _relayout(self) -> None:
        edit = self.boxes[0].lineEdit()
        # the widest number, its prefix and the arrows' room (the spin box's frame and buttons)
        need = max(edit.fontMetrics().horizontalAdvance(b.lineEdit().text()) for b in self.boxes) + 34
        per_row = max(1, min(len(self.boxes), (self.width() + 4) // (need + 4)))
        if per_row == self._per_row:
            return
        self._per_row = per_row
        for box in self.boxes:
            self.grid.removeWidget(box)
        for k, box in enumerate(self.boxes):
            self.grid.addWidget(box, k // per_row, k % per_row)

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
        self._relayout()


class ChoiceEditor(Editor):
    def __init__(self, key: Key):
        super().__init__(key)
        self.box = QComboBox()
        self.box.setFocusPolicy(Qt.StrongFocus)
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
    """A colour button (Qt's colour picker, previewed live) and, for light intensities that
    may exceed 1, a multiplier: value = colour * intensity."""

    def __init__(self, key: Key):
        super().__init__(key)
        self.button = QPushButton()
        self.button.setToolTip(tooltip(key))
        self.button.setMinimumWidth(64)
        self.button.clicked.connect(self.pick)
        self.row.addWidget(self.button)
        self.colour = (1.0, 1.0, 1.0)
        self.dialog: QColorDialog | None = None
        self.intensity = None
        if key.kind == "rgb_hdr":
            self.intensity = NumberBox(digits=4)
            self.intensity.setFocusPolicy(Qt.StrongFocus)
            self.intensity.setPrefix("x ")
            self.intensity.setToolTip(f"{key.name}: intensity multiplier of the colour (>= 0, may exceed 1)")
            self.intensity.valueChanged.connect(self._emit)
            self.intensity.beyond.connect(lambda v: self.edited.emit([c * v if c else 0.0 for c in self.colour]))
            self.row.addWidget(self.intensity)

    def pick(self):
        """Open the colour dialog (window-modal, not blocking): every colour tried is applied
        at once, so the picture previews it; Cancel puts the colour back."""
        before = self.colour
        dialog = self.dialog = QColorDialog(QColor.fromRgbF(*self.colour), self)
        dialog.setWindowTitle(words(self.key))
        dialog.currentColorChanged.connect(lambda c: self._try((c.redF(), c.greenF(), c.blueF())))

        def finished(accepted):
            if accepted:
                chosen = dialog.selectedColor()
                self._try((chosen.redF(), chosen.greenF(), chosen.blueF()))
            elif self.colour != before:
                self._try(before)
            self.dialog = None
            dialog.deleteLater()

        dialog.finished.connect(finished)
        dialog.open()
        self._place(dialog)

    def _place(self, dialog) -> None:
        """Beside the picture it previews, not over it (Qt centres it on the window)."""
        viewport = getattr(self.window(), "viewport", None)
        screen = self.screen()
        if viewport is None or screen is None:
            return
        avoid = QRect(viewport.mapToGlobal(QPoint(0, 0)), viewport.size())
        size = dialog.frameGeometry().size().expandedTo(dialog.sizeHint())
        dialog.move(place_beside(size, avoid, screen.availableGeometry()))

    def _try(self, rgb):
        rgb = tuple(float(c) for c in rgb)
        if rgb != self.colour:
            self.set_colour(rgb)
            self._emit()

    def set_colour(self, rgb):
        self.colour = tuple(float(c) for c in rgb)
        r, g, b = (round(255 * c) for c in self.colour)
        # Black or white text, whichever stands out more from the colour (WCAG luminance).
        ink = "#000000" if _relative_luminance(self.colour) > 0.179 else "#ffffff"
        self.button.setStyleSheet(f"background-color: rgb({r}, {g}, {b}); color: {ink};")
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


def place_beside(size, avoid: QRect, screen: QRect) -> QPoint:
    """Top-left corner for a window of ``size`` inside ``screen`` that keeps clear of
    ``avoid`` (global coordinates): right of it, else left, below, above; where none is
    clear, the one that covers least of it."""
    w, h = size.width(), size.height()

    def clamp(x, y):
        return QPoint(max(screen.left(), min(x, screen.right() - w + 1)),
                      max(screen.top(), min(y, screen.bottom() - h + 1)))

    candidates = [clamp(avoid.right() + 1, avoid.top()), clamp(avoid.left() - w, avoid.top()),
                  clamp(avoid.left(), avoid.bottom() + 1), clamp(avoid.left(), avoid.top() - h)]

    def covered(p):
        r = QRect(p, size).intersected(avoid)
        return r.width() * r.height() if r.isValid() else 0
    return min(candidates, key=covered)  # min keeps the first of equals: right of it first


def _relative_luminance(rgb) -> float:
    """WCAG 2 relative luminance of an sRGB colour given in [0, 1]."""
    lin = [c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4 for c in rgb]
    return 0.2126 * lin[0] + 0.7152 * lin[1] + 0.0722 * lin[2]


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
