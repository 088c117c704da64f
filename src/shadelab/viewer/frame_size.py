"""How large the viewer draws its frames during a gesture: at full size while full-size
frames keep within the budget, reduced while they do not, and **one size through a
gesture**, so that the picture's sharpness does not pump while the user drags (issue 32:
a heavy mesh's reduced frames jumped between 327 x 155 and 1241 x 588 frame to frame).

Full-size frames are timed on their own. A reduced frame says little about a full one:
it has the same fixed costs, and it costs the GUI thread an enlargement when it is
painted, which the next frame waits for (the GIL). Extrapolating full-size times from
reduced frames (time x area ratio) overestimated them, so that one slow frame at the
start of a drag kept the whole drag reduced: on the 2-core VM a 1920 x 1080 / 512-segment
drag showed under one full-size frame a second that way, and 78-80 when forced to full
size (benchmarks/bench_llvmpipe.py's drag, 2026-12-20). Full-size frames are measured at
rest instead (every gesture ends with one), and the decision follows the median of the
last few, which one hiccup (a garbage collection, a dock's first draw) does not move.

A gesture's size is chosen once, at its first frame that has a measure to go by, from
what the frames before it taught: full size, or the reduced factor that the last reduced
frames found to meet the budget. Within the gesture it changes at most once, and only
down: when full-size frames turn out clearly over the budget (the median over
``REDUCE_OVER`` budgets), it reduces to the learned factor. The reduced frames keep
refining that factor for the next gesture.

Frames are reduced only once full-size ones fall clearly behind the budget (a median over
``REDUCE_OVER`` times it, under 48 frames a second), not as soon as they exceed it. Near
the budget a reduced frame costs about what a full one does: its enlargement on screen
holds the GIL 3-4 ms (QPainter's smooth scaling), which the render thread waits for. On
the 2-core VM, dragging 1920 x 1080 / 512 segments, whose full-size frames took 9-15 ms
(medians of 3-s drags), reducing at the budget gave 23-90 full-size frames a second and
reduced frames of 12-17 ms; never reducing gave 73-102 (3 alternated processes of 3
drags each, 2026-12-20). No Qt here: the viewport and window hold one and ask it."""
from __future__ import annotations

import math
from collections import deque
from statistics import median

__all__ = ["FrameSizer", "BUDGET_MS", "REDUCE_OVER", "MIN_FACTOR", "FULL_FRAMES_KEPT"]

BUDGET_MS = 16.0  # aim for 60 frames per second while the user drags
REDUCE_OVER = 1.3  # reduce once full-size frames take this many budgets (20.8 ms), then aim for the budget
MIN_FACTOR = 0.25  # a reduced frame keeps at least a quarter of each side
FULL_FRAMES_KEPT = 3  # the decision is the median of this many latest full-size frame times


class FrameSizer:
    """``size(full, interacting)`` is the size to draw the next frame at; ``observe(size,
    full, ms)`` reports a frame drawn (one sample per pixel) and how long it took."""

    def __init__(self, budget_ms: float = BUDGET_MS):
        self.budget_ms = budget_ms
        self._full_ms = deque(maxlen=FULL_FRAMES_KEPT)  # the latest full-size frames' times
        self._factor = 1.0  # side factor of the reduced frames, learned from them
        self._reduced_run = 0  # reduced frames drawn since the last full-size one
        self._gesture: float | None = None  # the side factor of the gesture under way (None: not chosen yet)

    @property
    def full_ms(self) -> float | None:
        """What a full-size frame takes: the median of the latest ones, None before any."""
        return median(self._full_ms) if self._full_ms else None

    def _over(self) -> bool:
        return self.full_ms is not None and self.full_ms > self.budget_ms * REDUCE_OVER

    def size(self, full: tuple[int, int], interacting: bool) -> tuple[int, int]:
        w, h = full
        if not interacting:
            self._gesture = None  # the next gesture chooses afresh
            return w, h
        if self._gesture is None:
            if self.full_ms is None:
                return w, h  # nothing measured yet: this frame is the measure
            self._gesture = self._factor if self._over() else 1.0
        f = self._gesture
        if f >= 1.0:
            return w, h
        return max(1, int(w * f)), max(1, int(h * f))

    def observe(self, size: tuple[int, int], full: tuple[int, int], ms: float) -> None:
        if not (math.isfinite(ms) and ms > 0.0):
            return
        if tuple(size) == tuple(full):
            self._full_ms.append(ms)
            reducing, self._reduced_run = self._reduced_run > 0, 0
            if not reducing or not self._over():
                # A fresh start for the reduced size: the factor at which a full-size
                # frame's time, scaled by area, meets the budget. After reduced frames the
                # factor is kept: they have found a better one since.
                self._factor = _clamp(math.sqrt(self.budget_ms / self.full_ms))
            if self._gesture is not None and self._gesture >= 1.0 and self._over():
                self._gesture = self._factor  # the one change a gesture may make: down
            return
        self._reduced_run += 1
        # A reduced frame over (under) the budget shrinks (grows) the next gesture's by the
        # same rule, halfway, so that the size settles rather than swings with each frame.
        area = (size[0] * size[1]) / max(1, full[0] * full[1])
        wanted = math.sqrt(area * self.budget_ms / ms)
        self._factor = _clamp(math.sqrt(self._factor * wanted))


def _clamp(factor: float) -> float:
    return max(MIN_FACTOR, min(1.0, factor))
