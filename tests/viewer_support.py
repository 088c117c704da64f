"""What the viewer tests share: settings of their own, no modal boxes, a shown window."""
from contextlib import contextmanager

import pytest
from PySide6.QtCore import QSettings
from PySide6.QtWidgets import QMessageBox

from shadelab.viewer.window import MainWindow


def isolate(tmp_path, monkeypatch, warnings_fail: bool = True) -> None:
    """QSettings in tmp_path; a modal question answered "discard" (a box would wait for a
    person; tests that care about the answer set their own); a warning box fails the test."""
    QSettings.setPath(QSettings.IniFormat, QSettings.UserScope, str(tmp_path / "settings"))
    # No background warm-up: each window would draw every kernel (tests of it turn it on).
    monkeypatch.setattr(MainWindow, "background_warmup", False)
    monkeypatch.setattr(QMessageBox, "question", lambda *a, **k: QMessageBox.Discard)
    if warnings_fail:
        monkeypatch.setattr(QMessageBox, "warning", lambda *a, **k: pytest.fail(f"unexpected warning {a[1:]}"))


@contextmanager
def shown_window(qtbot, scene, size=(900, 640)):
    """A MainWindow on ``scene``, shown, its first frame on screen; closed unasked after."""
    w = MainWindow(scene)
    qtbot.addWidget(w)
    if size is not None:
        w.resize(*size)
    w.show()
    qtbot.waitExposed(w)
    assert w.render_now()
    yield w
    w.dirty = False
    w.close()
