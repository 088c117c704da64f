"""After the first frame, the kernels of everything else a lab session asks for are made
ready in the background: small real frames drawn through a Renderer of their own, on a
thread of their own, in ``kernel_uses.lab_order``.

Each item is a frame like any other (``Renderer.render`` of the scene with a change or
two, 16 x 12 pixels): numba specialises on argument types, never on sizes, so it
compiles exactly the machine code the full-size frame will run, or loads it from the
disk cache. The warm-up holds back while a gesture is under way and while the live view
waits for a compile of its own (``hold``), so that it never competes with a frame the
user is looking at for the compiler lock; an item already started finishes first.

After every item, the numba-parallel twins of the passes these frames launched
(pipeline/work_queue.py's ``compile_parallel``, one at a time, holding back like the
items): until then the passes run in the thread pool, as in the first frame, which
compiled no parallel kernel; from then on by numba's threads, whose launch costs a few
microseconds where the pool's costs tens.

Last, once all of that is ready, the torus hull per pixel (``field_items``) and then its
twins: its tube's normal field makes the per-pixel pass a specialisation of its own
(pipeline/normal_field.py, about 5 CPU-s to compile), which the default body never runs.
A lab session meets it when it picks the torus hull, later than anything above, so it
comes after them and costs the scene's own kernels nothing.

``ReadyUses`` is the set of uses drawn in this process (by the warm-up or by the live
view): the window asks it whether a frame will have to wait.
"""
from __future__ import annotations

import threading
import traceback

from PySide6.QtCore import QObject, Signal

from ..pipeline import Renderer
from ..pipeline.work_queue import compile_parallel, pending_parallel
from .kernel_uses import WarmupItem, lab_order

__all__ = ["ReadyUses", "KernelWarmup", "WARMUP_SIZE", "field_items"]

WARMUP_SIZE = (16, 12)  # pixels: enough to cover the body, nothing to draw
_WARMUP_SEGMENTS = 16  # a coarse body: the same kernels, little vertex work


# The torus hull's frames: what they make ready (besides the uses a frame of the same model
# and interpolation has), so that a frame that drew them is not drawn again.
FIELD_USE = ("the torus hull's normal field",)


def field_items(scene) -> list[WarmupItem]:
    """The torus hull per pixel, lit by ``scene``'s model, as the first two items of
    lab_order draw a body (1 x 1 with the light marker: the lab's plain clamp; 2 x 2:
    the general pass), where ``scene`` is not a torus hull already (then lab_order's own
    items drew it)."""
    if scene["body.kind"] == "torus_hull":
        return []
    torus = scene.updated({"body.preset": "torus_hull", "render.shading": "phong",
                           "render.side_interpolation": "generatrix", "render.show": "colour",
                           "render.mode": "shaded"})
    return [WarmupItem(torus, {}, samples, True, {FIELD_USE + (samples,)}) for samples in (1, 2)]


class ReadyUses:
    """Uses (kernel_uses) some frame of this process has drawn; safe across threads."""

    def __init__(self):
        self._lock = threading.Lock()
        self._ready: set = set()

    def add(self, uses) -> None:
        with self._lock:
            self._ready |= set(uses)

    def missing(self, uses) -> frozenset:
        with self._lock:
            return frozenset(uses) - self._ready

    def __contains__(self, use) -> bool:
        with self._lock:
            return use in self._ready


class KernelWarmup(QObject):
    """``advanced(what, done, total)`` after each item (on the GUI thread); ``idle`` once
    every item is drawn."""

    advanced = Signal(str, int, int)

    def __init__(self, ready: ReadyUses, hold=lambda: False):
        super().__init__()
        self.ready = ready
        self.hold = hold  # True while the warm-up must not start an item
        self._wake = threading.Condition()
        self._stopping = False
        self.current: str | None = None  # what is being drawn now
        self.done = self.total = 0
        self._thread: threading.Thread | None = None

    def start(self, scene) -> None:
        base = scene.updated({"tessellation.segments": _WARMUP_SEGMENTS})
        items, later = lab_order(base), field_items(base)
        # the parallel launches after the scene's items, and again after the torus's
        self.total = len(items) + 1 + (len(later) + 1 if later else 0)
        self._thread = threading.Thread(target=self._loop, args=(items, later), name="shadelab-warmup",
                                        daemon=True)
        self._thread.start()

    def nudge(self) -> None:
        """The hold may have been lifted: look again."""
        with self._wake:
            self._wake.notify()

    def stop(self) -> None:
        with self._wake:
            self._stopping = True
            self._wake.notify()
        if self._thread is not None and self._thread.is_alive():
            self._thread.join(timeout=60)

    @property
    def finished(self) -> bool:
        return self._thread is not None and not self._thread.is_alive()

    def _held(self) -> bool:
        """Wait while the hold is on; True if stopping."""
        with self._wake:
            while not self._stopping and self.hold():
                self._wake.wait(0.1)
            return self._stopping

    def _loop(self, items, later) -> None:
        renderer = Renderer()
        done = 0
        for batch in (items, later):
            if not batch:
                continue
            for item in batch:
                if not self._draw(renderer, item, done + 1):
                    return
                done += 1
            if not self._parallel_launches(done + 1):
                return
            done += 1

    def _draw(self, renderer, item, done: int) -> bool:
        """Item ``done`` of the total drawn (or found ready); False if stopping."""
        if self._held():
            return False
        if not self.ready.missing(item.uses):
            self.done = done
            return True
        self.current = item.what
        width, height = WARMUP_SIZE
        try:
            renderer.render(item.scene.updated({"render.ssaa": item.samples}), width, height,
                            light_marker=item.light_marker)
            self.ready.add(item.uses)
        except Exception:  # a bug: the live view will meet it too and say so; go on
            traceback.print_exc()
        self.current = None
        self.done = done
        self.advanced.emit(item.what, done, self.total)
        return True

    def _parallel_launches(self, done: int) -> bool:
        """The twins of every launch without one so far; False if stopping."""
        what = "parallel launches of the passes"
        self.current = what
        for launch in pending_parallel():
            if self._held():
                return False
            try:
                compile_parallel([launch])
            except Exception:  # a bug: the pool goes on launching that pass, which is always right
                traceback.print_exc()
        self.current = None
        self.done = done
        self.advanced.emit(what, done, self.total)
        return True
