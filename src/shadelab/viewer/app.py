"""Starting the viewer: the display check, the application, the screenshot mode."""
from __future__ import annotations

import os
import sys

from ..errors import SceneError, quote
from .display import MissingLibraries, display_problem

__all__ = ["run_viewer", "has_display", "prepare_process", "quiet_qt_messages"]

_ALTERNATIVE = "render headless with 'shadelab render [SCENE] -o out.png', or run the viewer under xvfb-run"


def has_display() -> bool:
    """Whether Qt has somewhere to open a window (checked before Qt can abort on it)."""
    return display_problem() is None


def prepare_process() -> None:
    """Process-wide settings the viewer wants, made before numba starts its threads.

    OpenMP's worker threads (numba's "omp" threading layer) spin between parallel loops
    by default, so that the next loop starts at once. In the viewer that spinning takes
    the cores from the GUI thread and from the render thread's Python between its kernels:
    dragging the default scene on the 2-core VM, in alternated processes (10 pairs at
    1920 x 1080 / 512 segments, 4 at 800 x 600), it showed 15-19 and 28-34 frames a second
    spinning, 19-25 and 33-42 with OMP_WAIT_POLICY=PASSIVE (the threads sleep at once).
    OpenMP reads the variable once, when numba first loads it: this must run before any
    parallel kernel. A value the user set is kept; the other threading layers (tbb,
    workqueue) ignore it."""
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")


def _qt_message(mode, context, message) -> None:
    """Qt's own debug and warning lines (the offscreen plugin's "This plugin does not support
    propagateSizeHints()" on every screenshot) are not the user's business: shadelab's
    stderr holds only its own lines. SHADELAB_QT_MESSAGES=1 shows them, for debugging."""
    if os.environ.get("SHADELAB_QT_MESSAGES"):
        sys.stderr.write(f"qt: {message}\n")


def quiet_qt_messages() -> None:
    """Route Qt's messages through _qt_message (before the application is made)."""
    from PySide6.QtCore import qInstallMessageHandler

    qInstallMessageHandler(_qt_message)


def run_viewer(scene, scene_path: str | None = None, screenshot: str | None = None) -> int:
    prepare_process()  # in case the caller did not (the command line does, before the scene is loaded)
    problem = display_problem()
    if problem:
        # Missing libraries: the message ends with the one apt-get command (and says what
        # works meanwhile); xvfb-run gives a display, not the libraries, so it is not suggested.
        raise SceneError(problem if isinstance(problem, MissingLibraries) else f"{problem}; {_ALTERNATIVE}")
    from ..pipeline.warmup import start_companion

    # A cold cache: the second process starts compiling the first frame's shading now, while
    # Qt loads and the window is built (jit/companion.py); the render thread finds it started.
    start_companion(scene)
    from PySide6.QtWidgets import QApplication

    from .window import MainWindow

    quiet_qt_messages()
    app = QApplication.instance() or QApplication(sys.argv[:1])
    app.setApplicationName("shadelab")
    app.setOrganizationName("shadelab")
    # A screenshot is one picture and the process ends: warming the kernels of frames it will
    # never draw cost 2-4 CPU-s and put "preparing the other kernels" in its status line.
    window = MainWindow(scene, scene_path, background_warmup=False if screenshot else None)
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
        raise SceneError(f"--screenshot {quote(path)}: unknown extension; allowed is .png")
    window.resize(max(window.width(), 1200), max(window.height(), 800))
    window.dirty = False  # nothing to save on the way out
    if not window.render_now(refined=True):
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
