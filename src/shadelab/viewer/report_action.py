"""File -> Report...: the lab report of the scene on screen (what ``shadelab report``
writes), made on a thread of its own behind a progress dialog whose Cancel stops it
between steps; nothing is written unless it completes (the file is renamed into place)."""
from __future__ import annotations

import threading
from pathlib import Path

from PySide6.QtCore import QObject, Qt, Signal
from PySide6.QtGui import QAction
from PySide6.QtWidgets import QFileDialog, QInputDialog, QMessageBox, QProgressDialog

__all__ = ["ReportJob", "install_report", "start_report", "report_request"]

_LANGS = (("English", "en"), ("Русский", "ru"))


class ReportJob(QObject):
    """One report: ``progressed(done, total)`` while it runs, then ``finished(error)`` on the
    GUI thread: None when written, "cancelled", or the error's one line."""

    progressed = Signal(int, int)
    finished = Signal(object)

    def __init__(self, request, path: str):
        super().__init__()
        self.request, self.path = request, path
        self.cancel = threading.Event()

    def start(self) -> None:
        threading.Thread(target=self._run, name="shadelab-report", daemon=True).start()

    def _progress(self, done: int, total: int) -> bool:
        self.progressed.emit(done, total)
        return not self.cancel.is_set()

    def _run(self) -> None:
        from ..errors import SceneError, one_line
        from ..files import write_atomic
        from ..report import Cancelled, make_report

        try:
            data = make_report(self.request, Path(self.path).suffix.lower(), self._progress)
            if self.cancel.is_set():
                raise Cancelled
            write_atomic(self.path, data)
            error = None
        except Cancelled:
            error = "cancelled"
        except SceneError as e:
            error = one_line(str(e))
        except Exception as e:  # noqa: BLE001 - shown in a message box, never lost on a thread
            error = f"internal error: {e.__class__.__name__}: {e}"
        self.finished.emit(error)


def install_report(window) -> QAction:
    """Add Report... to the window's File menu, before Quit."""
    file_menu = window.menuBar().actions()[0].menu()
    action = QAction("&Report...", window)
    action.setStatusTip("Write the lab report of this scene (HTML or PDF, English or Russian)")
    action.triggered.connect(lambda: start_report(window))
    quit_action = file_menu.actions()[-1]
    file_menu.insertAction(quit_action, action)
    file_menu.insertSeparator(quit_action)
    return action


def report_request(window, path: str, lang: str):
    """The ReportRequest of the window's scene, written to ``path`` in ``lang``."""
    from ..report import ReportRequest

    # The window's scene names a copy of a model file (user_model_panel.py): the report
    # shows the user's own file, in the scene text as Save writes it and in the model's section.
    folder = Path(window.path).parent if window.path else None
    model_file_of = getattr(window.docs, "model_file_of", None)
    shown = model_file_of(window.scene) if model_file_of is not None else None
    return ReportRequest(window.scene, window.path, (), None,
                         f"shadelab view {window.path or ''}".rstrip() + f", File → Report… → {Path(path).name}",
                         lang, scene_edited=bool(window.dirty),
                         scene_text_shown=window.docs.text_of_scene(window.scene, folder) if shown else None,
                         model_file_shown=str(shown) if shown else None)


def start_report(window, path: str | None = None, lang: str | None = None) -> ReportJob | None:
    """Ask for the file and the language (unless given), then make the report behind a
    progress dialog. Returns the job (None if the user backed out)."""

    if path is None:
        path, _ = QFileDialog.getSaveFileName(window, "Report", "report.pdf",
                                              "PDF, A4 (*.pdf);;HTML, one file (*.html)")
        if not path:
            return None
        if Path(path).suffix.lower() not in (".pdf", ".html"):
            path += ".pdf"
    if lang is None:
        names = [name for name, _ in _LANGS]
        name, ok = QInputDialog.getItem(window, "Report", "Language of the report:", names, 0, False)
        if not ok:
            return None
        lang = dict(_LANGS)[name]
    request = report_request(window, path, lang)
    job = ReportJob(request, path)
    dialog = QProgressDialog("Writing the report...", "Cancel", 0, 1, window)
    dialog.setWindowTitle("Report")
    dialog.setWindowModality(Qt.WindowModal)
    dialog.setMinimumDuration(0)
    dialog.setValue(0)

    def progressed(done, total):
        dialog.setMaximum(total)
        dialog.setValue(min(done, total - 1))  # the last step is the file: the dialog closes on finished

    def finished(error):
        dialog.reset()
        dialog.close()
        window.report_job = None
        if error is None:
            window.statusBar().showMessage(f"Report written to {path}", 8000)
        elif error != "cancelled":
            QMessageBox.warning(window, "Report", f"The report was not written: {error}")
        else:
            window.statusBar().showMessage("Report cancelled; nothing written", 8000)

    job.progressed.connect(progressed)
    job.finished.connect(finished)
    dialog.canceled.connect(job.cancel.set)
    window.report_job = job  # kept alive while it runs
    job.start()
    return job
