"""The mailbox between the GUI thread and a worker thread (frames, probes, plots): one
place, and a new job replaces one not yet started, since only the latest state matters."""
from __future__ import annotations

import threading

__all__ = ["LatestJob"]


class LatestJob:
    """``put`` from the GUI thread, ``take`` in the worker; ``cond`` guards ``job`` and
    ``stopping`` for callers that inspect or withdraw the waiting job themselves."""

    def __init__(self):
        self.cond = threading.Condition()
        self.job = None
        self.stopping = False

    def put(self, job) -> None:
        with self.cond:
            self.job = job
            self.cond.notify()

    def stop(self) -> None:
        with self.cond:
            self.stopping = True
            self.cond.notify()

    def take(self, on_take=None):
        """The next job, waiting for one; None once stopped. ``on_take(job)`` runs while the
        lock is still held, so that no other call can come between taking and it."""
        with self.cond:
            while self.job is None and not self.stopping:
                self.cond.wait()
            if self.stopping:
                return None
            job, self.job = self.job, None
            if on_take is not None:
                on_take(job)
            return job
