"""Frames are rendered off the GUI thread; requests made while one renders are coalesced
(only the latest is drawn next, stale ones are skipped)."""
from __future__ import annotations

import threading
import time
import traceback
from dataclasses import dataclass

from PySide6.QtCore import QObject, Signal

from ..pipeline import Renderer

__all__ = ["RenderRequest", "RenderResult", "RenderWorker"]


@dataclass(frozen=True)
class RenderRequest:
    serial: int
    scene: object
    width: int
    height: int
    light_marker: bool
    interactive: bool  # drawn at reduced size during a gesture


@dataclass(frozen=True)
class RenderResult:
    request: RenderRequest
    image: object  # (h, w, 3) uint8, or None on error
    ms: float
    mesh: object
    frame: object = None  # the pipeline's Frame: matrices the viewport maps gestures with
    error: str | None = None
    legend: object = None  # the term view's legend (pipeline.term_views.Legend), None for the colour image


class RenderWorker(QObject):
    """One background thread and one Renderer; ``finished`` is delivered on the GUI thread."""

    finished = Signal(object)

    def __init__(self):
        super().__init__()
        self.renderer = Renderer()
        self._cv = threading.Condition()
        self._pending: RenderRequest | None = None
        self._stopping = False
        self.busy = False
        self._thread = threading.Thread(target=self._loop, name="shadelab-render", daemon=True)
        self._thread.start()

    def submit(self, request: RenderRequest) -> None:
        with self._cv:
            self._pending = request  # replaces any request not yet started
            self._cv.notify()

    def stop(self) -> None:
        with self._cv:
            self._stopping = True
            self._cv.notify()
        self._thread.join(timeout=30)

    def _loop(self) -> None:
        while True:
            with self._cv:
                while self._pending is None and not self._stopping:
                    self._cv.wait()
                if self._stopping:
                    return
                request, self._pending = self._pending, None
                self.busy = True
            start = time.perf_counter()
            try:
                image = self.renderer.render(request.scene, request.width, request.height,
                                             light_marker=request.light_marker)
                result = RenderResult(request, image, 1000 * (time.perf_counter() - start), self.renderer.mesh,
                                      self.renderer.frame, legend=self.renderer.legend)
            except Exception as e:  # a bug, not a user error: keep the window alive and say so
                traceback.print_exc()
                result = RenderResult(request, None, 0.0, None, None, f"{e.__class__.__name__}: {e}")
            self.busy = False
            self.finished.emit(result)
