"""The window's side of compiling: which kernels this process has drawn, the first start's
compile steps, a later frame's wait for kernels not drawn yet, and the background warm-up.

numba compiles a kernel the first time a frame needs it (kernel_uses.py says which uses a
frame has). ``KernelWait`` keeps, for the window:

- the first start: the render worker's compile steps (render_worker.py) shown in the
  viewport's preparation overlay and, on a cold cache, on stderr ("first run only");
- the uses some frame of this process has drawn (``ReadyUses``); a frame asked for with
  uses not among them waits for a compile, and once it is late (``WAIT_NOTICE_MS``) the
  viewport shows the same overlay naming what is compiled;
- the background warm-up (background_warmup.py), started after the first frame and held
  while the user drags or a frame waits for its own kernels;
- whether a frame's time was a compile's (``compile_time``): such a time is never shown
  as a frame time, nor used to size frames.

The window asks it and tells it (``missing_for`` when it asks for a frame, ``frame_shown``
when one arrives) and keeps the drawing decisions (refinement, the light marker).
"""
from __future__ import annotations

import sys
import time

from PySide6.QtCore import QObject, QTimer, Signal

from .background_warmup import KernelWarmup, ReadyUses
from .kernel_uses import describe, uses_of

__all__ = ["KernelWait", "WAIT_NOTICE_MS"]

# A frame that waits for a kernel longer than this gets the preparation overlay (a frame
# whose kernels only load from the disk cache is usually in before it: no flash).
WAIT_NOTICE_MS = 150


class KernelWait(QObject):
    """``warmed(what, done, total)`` after each item the background warm-up has drawn.

    viewport: the Viewport (show_preparation, show_waiting); status: a callable taking the
    status line's text; interacting: a callable, True while the user drags (the warm-up
    waits then); background: whether to run the background warm-up at all."""

    warmed = Signal(str, int, int)

    def __init__(self, parent, viewport, status, interacting, background: bool):
        super().__init__(parent)
        self.viewport, self._status, self._interacting = viewport, status, interacting
        self.background = background
        self.ready_uses = ReadyUses()  # kernel uses drawn in this process (kernel_uses.py)
        self.warmup = KernelWarmup(self.ready_uses, hold=self._warmup_held)
        self.warmup.advanced.connect(self.warmed)
        self.cold = False  # the first start compiled (an empty or stale kernel cache)
        self._frames_shown = 0
        self._prepared_at = None
        self._waiting = None  # (serial, uses): the frame asked for waits for these kernels
        self._done_serial = -1  # the newest frame that came back
        self._notice = QTimer(self, singleShot=True, interval=WAIT_NOTICE_MS)
        self._notice.timeout.connect(self._show_waiting)

    # ---- the first start ----------------------------------------------------------------
    def preparing(self, done: int, total: int, what: str, cold: bool) -> None:
        """The render worker's compile steps (its ``preparing`` signal): the overlay, the
        status line and, when compiling, a line on stderr per step."""
        self.viewport.show_preparation(done, total, what, cold)
        if total == 0:
            self._prepared_at = time.monotonic()
            self._status("Preparing the renderer...")
            return
        elapsed = time.monotonic() - self._prepared_at
        if done < total:
            note = " (compiling: first run only)" if cold else ""
            self._status(f"Preparing the renderer{note}: step {done + 1} of {total}: {what}")
        self.cold = self.cold or cold
        if cold:  # `make run` on a fresh clone shows it in the terminal too
            line = f"step {done + 1} of {total}: {what}" if done < total else f"kernels ready after {elapsed:.0f} s"
            sys.stderr.write(f"shadelab: compiling the rendering kernels (first run only), {line}\n")

    # ---- later frames -------------------------------------------------------------------
    def missing_for(self, serial: int, uses) -> frozenset:
        """The uses of frame ``serial`` (just asked for) that no frame of this process has
        drawn yet; if any, the overlay names them once the frame is late. The first frame
        has the first start's overlay instead; a frame asked for behind one that waits
        waits too."""
        if not self._frames_shown:
            return frozenset()
        missing = self.ready_uses.missing(uses)
        if missing or self._waiting is not None:
            if self._waiting is None:
                self._notice.start()
            else:
                missing |= self._waiting[1]
            self._waiting = (serial, missing)
            self.warmup.nudge()
        return missing

    def compiling(self, serial: int, name: str) -> None:
        """The render worker's ``compiling`` signal: frame ``serial`` has begun compiling the
        kernel ``name``. A frame whose uses all looked ready (kernel_uses.py cannot foresee
        every kernel: the torus hull's tube normal, a first edge-on polygon's fit, ...) gets
        the same overlay once it is late, naming the kernel; one already waiting keeps its."""
        if not self._frames_shown or self._waiting is not None or serial <= self._done_serial:
            return
        self._waiting = (serial, frozenset({("kernel", name)}))
        self._notice.start()
        self.warmup.nudge()

    @property
    def waiting(self) -> bool:
        """Whether a frame asked for waits for kernels."""
        return self._waiting is not None

    def _warmup_held(self) -> bool:
        """The background warm-up waits while the user drags and while a frame waits for its
        own kernels: numba compiles one kernel at a time, and the one on screen comes first."""
        return self._interacting() or self._waiting is not None

    def _show_waiting(self) -> None:
        if self._waiting is not None:
            what = ", ".join(describe(u) for u in sorted(self._waiting[1])) or "the next frame"
            self.viewport.show_waiting(what, compiling=self.cold)
            self._status(f"Preparing the rendering kernels for {what}: the frame follows")

    def frame_done(self, serial: int) -> None:
        """A frame (image or failure) of ``serial`` came back: a wait it ends is over."""
        self._done_serial = max(self._done_serial, serial)
        if self._waiting is not None and serial >= self._waiting[0]:
            self._end_wait()

    def _end_wait(self) -> None:
        self._waiting = None
        self._notice.stop()
        self.viewport.show_waiting(None)
        self.warmup.nudge()

    def frame_shown(self, request) -> None:
        """A frame of ``request`` (render_worker.RenderRequest) is on screen: its uses are
        ready; after the first, the background warm-up starts. A newer frame asked for
        behind it (the same scene asked again, or with the light marker once its kernels
        are in) waited for the same kernels. It now waits only for those no frame or
        warm-up item has drawn yet, if any, and the overlay names only those (the window
        then writes the shown frame's state in the status line)."""
        self.ready_uses.add(uses_of(request.scene, request.samples, request.light_marker > 0))
        if self._waiting is not None:
            remaining = self.ready_uses.missing(self._waiting[1])
            if not remaining:
                self._end_wait()
            elif remaining != self._waiting[1]:
                self._waiting = (self._waiting[0], remaining)
                if not self._notice.isActive():  # the overlay is up: it names the rest
                    self._show_waiting()
        if not self._frames_shown:
            if self.background:
                self.warmup.start(request.scene)
            if self.cold and self._prepared_at is not None:  # the terminal's last word on a first run
                sys.stderr.write(f"shadelab: first frame on screen {time.monotonic() - self._prepared_at:.1f} s "
                                 "after the window opened\n")
        self._frames_shown += 1

    @property
    def frames_shown(self) -> int:
        return self._frames_shown

    @staticmethod
    def compile_time(result) -> bool:
        """Whether the frame's time is a compile's: it compiled a kernel, or it needed kernels
        not drawn before while another thread compiled (numba compiles one at a time, so it
        may have waited for that one)."""
        return bool(result.compiled or (result.request.waits_for and result.compiled_elsewhere))

    def ready(self, use) -> bool:
        """Whether ``use`` (say ("light marker",)) is drawn, or nothing will draw it ahead
        (no background warm-up)."""
        return not self.background or use in self.ready_uses

    def background_note(self) -> str:
        """The status line's note while the warm-up is under way ("" after)."""
        if self.warmup.done < self.warmup.total:
            return f" · preparing the other kernels in the background ({self.warmup.done} of {self.warmup.total})"
        return ""

    def stop(self) -> None:
        self.warmup.stop()
