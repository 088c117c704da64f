"""Whether numba compiled anything, and in which thread, over a span of time.

A viewer frame that compiled a kernel (or waited for one) took seconds that say nothing
about drawing: the window must not report them as a frame time, nor size the next frames
by them (``frame_size.FrameSizer``). numba fires its ``numba:compile`` event in the thread
that compiles, and a load from the on-disk cache fires none, so a count per thread is
exact. One listener for the whole process, installed on first use; no Qt here.
"""
from __future__ import annotations

import threading

from numba import types
from numba.core import event

__all__ = ["CompileWatch", "compiles_so_far", "on_compile_in_this_thread"]

_lock = threading.Lock()
_counts: dict[int, int] = {}  # thread ident -> compiles started in it
_callbacks: dict[int, object] = {}  # thread ident -> callable(kernel name), told of each compile it starts
_listener = None


class _Listener(event.Listener):
    def on_start(self, ev):
        # numba's first try of a literal-keyed kernel is typed with a plain str and given
        # up at once (see pipeline/renderer.py's _CompileNotice): no compilation.
        if any(t == types.unicode_type for t in ev.data.get("args", ())):
            return
        ident = threading.get_ident()
        with _lock:
            _counts[ident] = _counts.get(ident, 0) + 1
            callback = _callbacks.get(ident)
        if callback is not None:
            dispatcher = ev.data.get("dispatcher")
            callback(getattr(getattr(dispatcher, "py_func", None), "__name__", "a kernel"))

    def on_end(self, ev):
        pass


def _install() -> None:
    global _listener
    with _lock:
        if _listener is None:
            _listener = _Listener()
            event.register("numba:compile", _listener)


def compiles_so_far() -> tuple[int, int]:
    """(compiles in this thread, compiles in all threads) since the process started
    watching (the first call)."""
    _install()
    with _lock:
        return _counts.get(threading.get_ident(), 0), sum(_counts.values())


def on_compile_in_this_thread(callback) -> None:
    """Call ``callback(kernel name)`` in this thread whenever numba starts compiling a kernel
    here (None: no longer). The render worker uses it to tell the window, while the frame
    is still compiling, that it waits for a kernel no use foresaw (kernel_wait.py)."""
    _install()
    with _lock:
        if callback is None:
            _callbacks.pop(threading.get_ident(), None)
        else:
            _callbacks[threading.get_ident()] = callback


class CompileWatch:
    """``with CompileWatch() as w: ...`` then ``w.here`` (compiles in this thread during
    the block) and ``w.anywhere`` (in any thread)."""

    def __enter__(self):
        self._here, self._all = compiles_so_far()
        self.here = self.anywhere = 0
        return self

    def __exit__(self, *exc):
        here, anywhere = compiles_so_far()
        self.here, self.anywhere = here - self._here, anywhere - self._all
        return False
