"""The viewer's probe, computed off the GUI thread with its own Renderer: probe.probe_pixel,
the very function ``shadelab probe`` calls (one render_frame of the frame as shown, with
its float buffers). Requests are coalesced like frames."""
from __future__ import annotations

import threading
import traceback
from dataclasses import dataclass

import numpy as np
from PySide6.QtCore import QObject, Signal

from ..pipeline import Renderer
from ..probe import probe_pixel
from .latest_job import LatestJob

__all__ = ["ProbeJob", "ProbeResult", "ProbeWorker"]


@dataclass(frozen=True)
class ProbeJob:
    serial: int
    scene: object
    width: int  # the full-size frame, in pixels
    height: int
    pixel: tuple[int, int]


@dataclass(frozen=True)
class ProbeResult:
    job: ProbeJob
    record: dict | None  # probe.probe_record's; None on error
    frame: object = None  # the probed frame (its matrices place the arrows)
    depth_window: float | None = None  # the z-buffer's window depth at the pixel
    error: str | None = None


class ProbeWorker(QObject):
    """One thread, one Renderer; ``finished`` arrives on the GUI thread."""

    finished = Signal(object)

    def __init__(self):
        super().__init__()
        self.renderer = Renderer()
        self._slot = LatestJob()  # the ProbeJob to run next
        self._thread = threading.Thread(target=self._loop, name="shadelab-probe", daemon=True)
        self._thread.start()

    def submit(self, job: ProbeJob) -> None:
        self._slot.put(job)

    def stop(self) -> None:
        self._slot.stop()
        self._thread.join(timeout=30)

    def _loop(self) -> None:
        while True:
            job = self._slot.take()
            if job is None:
                return
            try:
                result = self._probe(job)
            except Exception as e:  # a bug, not a user error: keep the window alive and say so
                traceback.print_exc()
                result = ProbeResult(job, None, error=f"{e.__class__.__name__}: {e}")
            self.finished.emit(result)

    def _probe(self, job: ProbeJob) -> ProbeResult:
        x, y = job.pixel
        frame = self.renderer.frame_for(job.scene, job.width, job.height)
        record, result = probe_pixel(self.renderer, frame, x, y)
        depth = float(result.window_depth[y, x]) if record["hit"] else None
        return ProbeResult(job, record, result.frame, depth)


def model_from_world(frame, p_world) -> np.ndarray:
    """The model-space point of a world point under the frame's world_from_model."""
    return (np.linalg.inv(frame.world_from_model) @ np.array([*p_world, 1.0]))[:3]
