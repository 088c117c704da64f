"""Frames are rendered off the GUI thread; requests made while one renders are coalesced
(only the latest is drawn next, stale ones are skipped).

Before the first frame the worker runs the kernels' compile steps (``pipeline.warmup``)
and reports each one, so the window can say what is being prepared. A refinement (a
supersampled copy of the frame on screen) is drawn in strips of rows and abandoned at
the next strip boundary as soon as any new request arrives."""
from __future__ import annotations

import sys
import threading
import time
import traceback
from dataclasses import dataclass, replace

import numpy as np
from PySide6.QtCore import QObject, Signal

from ..jit import companion
from ..pipeline import Renderer
from ..pipeline.renderer import FrameRequest
from ..pipeline.warmup import cache_is_warm, compile_steps, start_companion
from .compile_watch import CompileWatch, on_compile_in_this_thread
from .latest_job import LatestJob

__all__ = ["RenderRequest", "RenderResult", "RenderWorker", "STRIP_ROWS"]

_SWITCH_INTERVAL_S = 0.0005  # the GIL's hand-over interval while the render thread runs (see start)

STRIP_ROWS = 128  # output rows per refinement strip: the most a cancel waits for. Narrower strips
# cost more than they save: at 880 x 720, 3 x 3, strips of 32 rows took 3 times as long as one
# whole frame (each pass has a fixed cost per call), strips of 128 rows about as long.


@dataclass(frozen=True)
class RenderRequest:
    serial: int
    scene: object
    width: int
    height: int
    light_marker: float  # 0: none; else the marker's size factor (frame pixels per screen pixel)
    interactive: bool  # drawn at reduced size during a gesture
    samples: int = 1  # k: k x k samples per pixel; k > 1 is a refinement, drawn in strips
    waits_for: frozenset = frozenset()  # kernel uses (kernel_uses.py) not drawn yet when it was asked for
    coarse_segments: int | None = None  # during a gesture on a heavy mesh: this coarser tessellation instead


@dataclass(frozen=True)
class RenderResult:
    request: RenderRequest
    image: object  # (h, w, 3) uint8, or None on error or when cancelled
    ms: float
    mesh: object
    frame: object = None  # the pipeline's Frame: matrices the viewport maps gestures with
    error: str | None = None
    cancelled: bool = False
    legend: object = None  # the term view's legend (pipeline.term_views.Legend), None for the colour image
    compiled: int = 0  # kernels numba compiled for this frame: then ``ms`` is no frame time
    compiled_elsewhere: int = 0  # compiles in other threads meanwhile (one this frame may have waited for)


_GESTURE_KEYS = ("object.", "light.")  # what a gesture changes (the coarse scene follows them cheaply)


class RenderWorker(QObject):
    """One background thread and one Renderer; signals are delivered on the GUI thread.

    ``preparing(done, total, what, cold)`` before each compile step and once more with
    done == total when all are done; ``finished(RenderResult)`` for every frame."""

    finished = Signal(object)
    preparing = Signal(int, int, str, bool)
    # (serial, kernel name): a frame after the first start began compiling a kernel (the
    # first of the frame; a compile no use of kernel_uses.py foresaw gets the overlay too)
    compiling = Signal(int, str)

    def __init__(self, scene=None):
        super().__init__()
        self.renderer = Renderer()
        # The coarse tessellation drawn during gestures on heavy meshes, kept in a Renderer of
        # its own: one Renderer re-tessellated the full mesh (seconds at 250k triangles) after
        # every gesture.
        self.coarse_renderer = Renderer()
        self._coarse_base = None  # ((body key, segments), the scene at those segments)
        self._slot = LatestJob()  # the RenderRequest to draw next
        self._cancelled = False
        self.busy = False
        self.ready = False  # the compile steps are done
        self.defer_marker = False  # the first frame is drawn without the light marker
        self.companion = True  # a cold first frame compiles its shading in a second process
        self._first_scene = scene
        self._current = self._told = None  # the frame being drawn, and the last one told as compiling
        self._thread = threading.Thread(target=self._loop, name="shadelab-render", daemon=True)
        self._switch_interval = None  # Python's, while the thread runs (see start)

    def start(self) -> None:
        """Start the thread (after the signals are connected, so no report is lost)."""
        # The render thread and the GUI thread share the GIL. At Python's default 5 ms switch
        # interval, a render thread coming back from a kernel (several times a frame) waits
        # up to 5 ms for the GUI thread's Python (mouse moves, painting) to hand it over.
        # Dragging at 1920 x 1080 / 512 segments, 5 interleaved runs on the 2-core VM:
        # 13-17 frames/s shown at 5 ms, 17-31 at 0.5 ms (1 ms and 0.2 ms were in between).
        self._switch_interval = sys.getswitchinterval()  # process-wide: put back on stop
        sys.setswitchinterval(min(self._switch_interval, _SWITCH_INTERVAL_S))
        self._thread.start()

    def submit(self, request: RenderRequest) -> None:
        self._slot.put(request)  # replaces any request not yet started, cancels a refinement

    def cancel(self) -> None:
        """Abandon a refinement, under way (at its next strip) or waiting, without asking for a frame."""
        slot = self._slot
        with slot.cond:
            if slot.job is not None and slot.job.samples > 1:
                slot.job = None
            self._cancelled = True

    def stop(self) -> None:
        companion.stop()  # a window closed before its first frame: the second process too
        self._slot.stop()
        if self._thread.is_alive():
            self._thread.join(timeout=30)
        if self._switch_interval is not None:
            sys.setswitchinterval(self._switch_interval)
            self._switch_interval = None

    def _interrupted(self) -> bool:
        return self._slot.job is not None or self._slot.stopping or self._cancelled

    def _prepare(self) -> None:
        if self._first_scene is None:
            self.ready = True
            return
        cold = cache_is_warm() is not True
        if cold and self.companion:  # the first frame's shading compiled on the other core meanwhile
            start_companion(self._first_scene)
        # The first frame is one sample per pixel, without the light marker: the refinement's
        # resolve pass and the marker are left to the background warm-up (background_warmup.py),
        # like every other first use, unless the window draws the marker at once.
        skipped = {"supersampling", "light marker"} if self.defer_marker else {"supersampling"}
        steps = [s for s in compile_steps(self._first_scene, self.renderer) if s[0] not in skipped]
        for done, (what, step) in enumerate(steps):
            if self._slot.stopping:
                return
            self.preparing.emit(done, len(steps), what, cold)
            try:
                step()
            except Exception:  # a bug: the first frame will say so; never leave the window waiting
                traceback.print_exc()
                break
        self.ready = True
        self.preparing.emit(len(steps), len(steps), "", cold)

    def _loop(self) -> None:
        self._prepare()
        on_compile_in_this_thread(self._compiling)
        while True:
            request = self._slot.take(self._taken)
            if request is None:
                return
            self._told = None
            self._current = request.serial
            with CompileWatch() as watch:
                result = self._render(request)
            if watch.anywhere:
                result = replace(result, compiled=watch.here, compiled_elsewhere=watch.anywhere - watch.here)
            self.busy = False
            self.finished.emit(result)

    def _compiling(self, name: str) -> None:
        """numba starts compiling ``name`` in the render thread: the first of a frame is told
        to the window (the render thread's own call, from numba's compile event)."""
        serial = self._current
        if serial is not None and self._told != serial:
            self._told = serial
            self.compiling.emit(serial, name)

    def _taken(self, request: RenderRequest) -> None:
        self._cancelled = False  # under the slot's lock: a cancel() after this one counts
        self.busy = True

    def _render(self, request: RenderRequest) -> RenderResult:
        start = time.perf_counter()
        try:
            renderer = self.renderer
            if request.samples > 1:
                image = self._refine(request)
                if image is None:
                    return RenderResult(request, None, 0.0, renderer.mesh, cancelled=True)
                frame = legend = None  # the same frame as the one on screen
            else:
                # render.ssaa is what `shadelab render` and export use; the live view's
                # samples are the request's (1, then the refinement levels).
                scene = request.scene
                if scene["render.ssaa"] != 1:
                    scene = scene.updated({"render.ssaa": 1})
                if request.coarse_segments:
                    scene = self._coarse_scene(scene, request.coarse_segments)
                    renderer = self.coarse_renderer
                frame = renderer.frame_for(scene, request.width, request.height, None, request.light_marker)
                result = renderer.render_frame(frame, FrameRequest())
                image, legend = result.image, result.legend
            return RenderResult(request, image, 1000 * (time.perf_counter() - start), renderer.mesh, frame,
                                legend=legend)
        except Exception as e:  # a bug, not a user error: keep the window alive and say so
            traceback.print_exc()
            return RenderResult(request, None, 0.0, None, None, f"{e.__class__.__name__}: {e}")

    def _coarse_scene(self, scene, segments: int):
        """``scene`` at ``segments``. Scene.updated re-validates the body when its accuracy
        changes (46 ms for the 250k-triangle cone on the loaded VM, every frame of a drag
        before): that is done once for everything but what gestures change (the object's
        place and the light), which is then applied to it, cheaply, each frame."""
        rest = tuple(sorted((k, repr(v)) for k, v in scene.values.items() if not k.startswith(_GESTURE_KEYS)))
        if self._coarse_base is None or self._coarse_base[0] != (rest, segments):
            self._coarse_base = ((rest, segments), scene.updated({"tessellation.segments": segments}))
        base = self._coarse_base[1]
        names = {k for k in (*scene.values, *base.values) if k.startswith(_GESTURE_KEYS)}
        changes = {k: scene[k] for k in names if base[k] != scene[k]}
        return base.updated(changes) if changes else base

    def _refine(self, request: RenderRequest):
        """The request's frame at k x k samples, strip by strip (render_frame's tiles); None
        once interrupted. A term view is one sample per pixel whatever k is: drawn once."""
        r, w, h = self.renderer, request.width, request.height
        # The sample limit is about what is drawn: the window's frame, not the scene's export
        # size (8192 x 4096 at 3 x 3 is over it; the window at 3 x 3 is not).
        scene = request.scene.updated({"render.ssaa": request.samples, "render.width": w, "render.height": h})
        frame = r.frame_for(scene, w, h, None, request.light_marker)
        if frame.settings.show != "colour":
            return None if self._interrupted() else r.render_frame(frame, FrameRequest()).image
        out = np.empty((h, w, 3), np.uint8)
        for y0 in range(0, h, STRIP_ROWS):
            if self._interrupted():
                return None
            y1 = min(h, y0 + STRIP_ROWS)
            out[y0:y1] = r.render_frame(frame, FrameRequest(tile=(0, y0, w, y1))).image
        return out
