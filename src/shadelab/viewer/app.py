"""Starting the viewer: the display check, the application, the screenshot mode."""
from __future__ import annotations

import sys

from ..errors import SceneError
from .display import display_problem

__all__ = ["run_viewer", "has_display"]

_ALTERNATIVE = "render headless with 'shadelab render [SCENE] -o out.png', or run the viewer under xvfb-run"


def has_display() -> bool:
    """Whether Qt has somewhere to open a window (checked before Qt can abort on it)."""
    return display_problem() is None


def run_viewer(scene, scene_path: str | None = None, screenshot: str | None = None) -> int:
    problem = display_problem()
    if problem:
        raise SceneError(f"{problem}; {_ALTERNATIVE}")
    from PySide6.QtWidgets import QApplication

    from .window import MainWindow

    app = QApplication.instance() or QApplication(sys.argv[:1])
    app.setApplicationName("shadelab")
    app.setOrganizationName("shadelab")
    window = MainWindow(scene, scene_path)
    window.show()
    if screenshot:
        return save_screenshot(window, screenshot)
    return app.exec()


def save_screenshot(window, path: str) -> int:
    """Render, grab the whole window (at least 640 x 480) and write it atomically."""
    from PySide6.QtCore import QBuffer, QIODevice
    from PySide6.QtWidgets import QApplication

    from ..files import write_atomic

    if not path.lower().endswith(".png"):
        raise SceneError(f"--screenshot {path!r}: unknown extension; allowed is .png")
    window.resize(max(window.width(), 1200), max(window.height(), 800))
    window.dirty = False  # nothing to save on the way out
    if not window.render_now():
        raise SceneError("--screenshot: the first frame did not arrive in time")
    window.plots.wait_drawn()
    QApplication.processEvents()
    pixmap = window.grab()
    buf = QBuffer()
    buf.open(QIODevice.WriteOnly)
    pixmap.save(buf, "PNG")
    write_atomic(path, bytes(buf.data()))
    window.close()
    return 0
