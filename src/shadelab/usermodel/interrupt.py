"""Ctrl-C ends a command even while a kernel runs that never returns (a model file's
function looping forever at directions the load's grid check does not try).

Python runs a signal's handler only when the main thread is back in the interpreter; a
numba kernel (nogil) stuck in the file's loop never comes back, so Ctrl-C did nothing and
the CLI hung. The C-level handler still writes the signal's number to the wakeup fd
(signal.set_wakeup_fd) wherever the main thread is: a watcher thread, which can run
because the kernel does not hold the GIL, reads it and gives the main thread GRACE_S to
stop as usual (KeyboardInterrupt, exit status 130, its cleanup); if the process is still
there then, it says so in one line and ends it with status 130 (os._exit: the stuck
thread cannot be stopped, and nothing is being written then: files are written after
the frame, through a temporary name, files.py).
"""
from __future__ import annotations

import os
import signal
import sys
import threading
from contextlib import contextmanager

__all__ = ["interruptible", "GRACE_S", "MESSAGE"]

GRACE_S = 2.0
MESSAGE = ("shadelab: interrupted: the frame did not stop within 2 s (a kernel still running: a model file's "
           "function that never returns?)")


def _writing_files() -> bool:
    """Whether files.py is renaming files into place now: it holds SIGINT back until the
    last rename (its guard is SIGINT's handler meanwhile), then raises it; nothing may end
    the process before."""
    from .. import files

    return isinstance(getattr(signal.getsignal(signal.SIGINT), "__self__", None), files._Guard)


def _watch(read_fd: int, done: threading.Event) -> None:
    while not done.is_set():
        try:
            data = os.read(read_fd, 64)
        except OSError:  # closed: the command finished
            return
        if not data or done.is_set():
            return
        if signal.SIGINT not in data or done.wait(GRACE_S):
            continue
        while _writing_files():  # then the guard raises KeyboardInterrupt: a grace again
            if done.wait(0.1):
                return
            if not _writing_files() and done.wait(GRACE_S):
                return
        try:
            os.write(2, (MESSAGE + "\n").encode())
        finally:
            os._exit(130)


@contextmanager
def interruptible():
    """Within it, a Ctrl-C the main thread cannot take within GRACE_S ends the process
    (status 130, one line on stderr). Only in the main thread (elsewhere: nothing)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    read_fd, write_fd = os.pipe()
    os.set_blocking(write_fd, False)
    try:
        previous = signal.set_wakeup_fd(write_fd, warn_on_full_buffer=False)
    except (ValueError, OSError):  # not possible here: the old behaviour
        os.close(read_fd)
        os.close(write_fd)
        yield
        return
    done = threading.Event()
    watcher = threading.Thread(target=_watch, args=(read_fd, done), daemon=True, name="shadelab-interrupt")
    watcher.start()
    try:
        yield
    finally:
        done.set()
        signal.set_wakeup_fd(previous)
        os.close(write_fd)  # the watcher's read returns b"": it ends
        watcher.join(1.0)
        os.close(read_fd)
        sys.stderr.flush()
