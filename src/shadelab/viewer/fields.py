"""Number fields that take what the scene takes, and how fields share the keyboard and
the wheel with the viewport.

The range of a value is the scene's business (``Scene.updated`` refuses it with the
reason); a field only has to read a finite number, in plain or scientific notation, of
any sign and magnitude. Qt's spin boxes clamp to their range and round to a number of
decimals, which silently turned ``1e-5`` into 15 and ``1e-7`` into 0: this one does
neither."""
from __future__ import annotations

import math
import re

from PySide6.QtCore import QEvent, QObject, Qt, QTimer, Signal
from PySide6.QtGui import QValidator
from PySide6.QtWidgets import QAbstractSpinBox, QApplication, QComboBox, QDoubleSpinBox, QLineEdit, QWidget

__all__ = ["NumberBox", "format_number", "FieldGuard", "NUMBER_CHARACTERS"]

_BIG = 1e300  # the widget's own bounds: far outside every scene range, so never a clamp
_FULL = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?")
_PARTIAL = re.compile(r"[+-]?(\d+\.?\d*|\.\d*)?([eE][+-]?\d*)?")
# Keys a number is typed with: in a focused field they are text, not shortcuts.
NUMBER_CHARACTERS = frozenset("0123456789.eE+-")


def format_number(value: float, digits: int = 6) -> str:
    """Shortest readable form: '0.002', '-60', '1e-7', '1.5e9'."""
    text = f"{value:.{digits}g}"
    mantissa, _, exponent = text.partition("e")
    if exponent:
        text = f"{mantissa}e{int(exponent)}"
    return text


def _beyond(text: str) -> float | None:
    """The number a complete text means when no float the box can hold is it (``1e400``:
    inf, ``-2e300``), else None."""
    if not _FULL.fullmatch(text):
        return None
    value = float(text)  # the pattern is a float literal: no ValueError
    return value if not math.isfinite(value) or abs(value) >= _BIG else None


class NumberBox(QDoubleSpinBox):
    """A spin box for one float: any finite value, scientific notation, negative input.
    The arrows and the wheel (when focused) step by a tenth of the value's magnitude.

    A number beyond what a float holds (``1e400``) is no value the box can take, but it is
    no typo either: it is kept as typed and sent on by ``beyond(value)`` (inf, say) when the
    edit is committed, so that the scene refuses it with its reason like any other
    out-of-range value, instead of the box putting the old value back unsaid."""

    beyond = Signal(float)

    def __init__(self, digits: int = 6, zero_step: float = 0.1):
        super().__init__()
        self._sent_beyond = None  # the beyond text last sent on (sent once, kept on screen)
        self._digits = digits
        self._zero_step = zero_step
        self._shown = ("", 0.0)
        self.setDecimals(323)  # the most Qt allows: QDoubleSpinBox rounds values to its decimals
        self.setRange(-_BIG, _BIG)
        self.setKeyboardTracking(False)

    def _strip(self, text: str) -> str:
        if self.prefix() and text.startswith(self.prefix()):
            text = text[len(self.prefix()):]
        if self.suffix() and text.endswith(self.suffix()):
            text = text[:-len(self.suffix())]
        return text.strip()

    def textFromValue(self, value: float) -> str:
        text = format_number(value, self._digits)
        # Shown text -> exact value, so committing an untouched field keeps every digit.
        self._shown = (text, value)
        return text

    def valueFromText(self, text: str) -> float:
        s = self._strip(text)
        if s == self._shown[0]:
            return self._shown[1]
        try:
            value = float(s)
        except ValueError:
            return self.value()
        return value if math.isfinite(value) and abs(value) < _BIG else self.value()  # beyond: see _finished

    def validate(self, text: str, pos: int):
        s = self._strip(text)
        if _FULL.fullmatch(s):  # a complete number, one beyond a float's range included (see beyond)
            return QValidator.Acceptable, text, pos
        if _PARTIAL.fullmatch(s):
            return QValidator.Intermediate, text, pos
        return QValidator.Invalid, text, pos

    def fixup(self, text: str) -> str:
        return text

    # The spin box puts its value's text back as it commits (before editingFinished), so
    # a beyond text is read, sent on and put back on screen around the commit itself.
    def keyPressEvent(self, event) -> None:
        if event.key() in (Qt.Key_Return, Qt.Key_Enter):
            self._commit_beyond(lambda: super(NumberBox, self).keyPressEvent(event))
        else:
            super().keyPressEvent(event)

    def focusOutEvent(self, event) -> None:
        self._commit_beyond(lambda: super(NumberBox, self).focusOutEvent(event))

    def _commit_beyond(self, commit) -> None:
        text = self.lineEdit().text()
        value = _beyond(self._strip(text))
        commit()
        if value is None:
            self._sent_beyond = None
            return
        self.lineEdit().setText(text)  # kept as typed, and marked with the scene's reason
        if text != self._sent_beyond:
            self._sent_beyond = text
            self.beyond.emit(value)

    def stepBy(self, steps: int) -> None:
        v = self.value()
        step = 10.0 ** (math.floor(math.log10(abs(v))) - 1) if v else self._zero_step
        self.setValue(v + steps * step)

    def stepEnabled(self):
        return QAbstractSpinBox.StepUpEnabled | QAbstractSpinBox.StepDownEnabled


def _field_of(widget):
    """The spin box or combo box a widget belongs to (its line edit, say), or None."""
    while widget is not None:
        if isinstance(widget, (QAbstractSpinBox, QComboBox)):
            return widget
        widget = widget.parentWidget()
    return None


class FieldGuard(QObject):
    """One event filter for the fields of ``scroller`` (the panel):

    - shortcuts fire wherever the focus is, except that a focused text field keeps the
      keys a number is typed and edited with (digits, '.', 'e', signs, the cursor keys);
    - Enter in a field commits it and Escape abandons the edit, and both give the focus
      back to ``home`` (the viewport), so the next key is a shortcut again;
    - a wheel over a field that has no focus scrolls ``scroller`` (the panel), instead of
      changing the value under the pointer."""

    def __init__(self, home, scroller):
        super().__init__(home)
        self.home, self.scroller = home, scroller
        # The panel's fields and their line edits only (all made with the panel), not the
        # whole application's events: an application filter is a Python call, with the
        # GIL, for every event anywhere (3,500 a second while a drag draws 80 frames), and
        # the render thread needs the GIL between its kernels.
        for widget in scroller.findChildren(QWidget):
            if isinstance(widget, (QLineEdit, QAbstractSpinBox, QComboBox)):
                widget.installEventFilter(self)
            if isinstance(widget, (QAbstractSpinBox, QComboBox)):
                # Qt's default for a combo box is WheelFocus: a wheel passing over it took the
                # focus first, so the check below saw a focused field and let the wheel change it.
                widget.setFocusPolicy(Qt.StrongFocus)

    def eventFilter(self, obj, event) -> bool:
        kind = event.type()
        if kind == QEvent.ShortcutOverride:
            return self._shortcut_override(obj, event)
        if kind == QEvent.KeyPress and event.key() in (Qt.Key_Return, Qt.Key_Enter, Qt.Key_Escape):
            field = _field_of(obj) if isinstance(obj, (QLineEdit, QAbstractSpinBox, QComboBox)) else None
            if field is not None and self.scroller.isAncestorOf(field):
                if event.key() == Qt.Key_Escape and isinstance(field, QAbstractSpinBox):
                    # Back to the committed value, so that losing the focus commits nothing new.
                    field.lineEdit().setText(field.prefix() + field.textFromValue(field.value()) + field.suffix())
                # After the field has handled Enter (and committed its value).
                QTimer.singleShot(0, lambda: self.home.setFocus(Qt.OtherFocusReason))
            return False
        if kind == QEvent.Wheel:
            field = _field_of(obj)
            if field is not None and not field.hasFocus() and self.scroller.isAncestorOf(field):
                QApplication.sendEvent(self.scroller.verticalScrollBar(), event)
                return True
        return False

    def _shortcut_override(self, obj, event) -> bool:
        """True (the override is swallowed, so the shortcut fires) or False (the widget decides)."""
        if not isinstance(obj, (QLineEdit, QAbstractSpinBox)) or not self.scroller.isAncestorOf(obj):
            return False  # a dialog's text field (a file name, say) keeps every key
        mods = event.modifiers() & ~(Qt.KeypadModifier | Qt.ShiftModifier)
        if mods & (Qt.ControlModifier | Qt.AltModifier | Qt.MetaModifier):
            return True  # Ctrl+E exports, it does not move the cursor to the end of the line
        text = event.text()
        if Qt.Key_F1 <= event.key() <= Qt.Key_F35:
            return True
        return bool(text) and text.isprintable() and text not in NUMBER_CHARACTERS and text != " "
