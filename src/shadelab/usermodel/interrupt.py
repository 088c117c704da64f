"""Ctrl-C ends a command even while a kernel runs that never returns (a model file's
function looping forever at directions the load's grid check does not try).

Python runs a signal's handler only when the main thread is back in the interpreter; a
numba kernel (nogil) stuck in the file's loop never comes back, so Ctrl-C did nothing and
the CLI hung. The C-level handler still writes the signal's number to the wakeup fd
(signal.set_wakeup_fd) wherever the main thread is: a watcher thread, which can run
because the kernel does not hold the GIL, reads it and gives the main thread GRACE_S to
take it as usual (KeyboardInterrupt, exit status 130, its cleanup: however long that
takes, the watcher then does nothing); if Python's handler still has not run then, the
main thread is in native code that does not return: the watcher says so in one line and
ends the process with status 130 (os._exit: the stuck thread cannot be stopped, and no
file is being written: files are written after the frame, files.py's guard holding the
signal back while they are renamed into place).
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


def _watch(read_fd: int, done: threading.Event, pending) -> None:
    while not done.is_set():
        try:
            data = os.read(read_fd, 64)
        except OSError:  # closed: the command finished
            return
        if not data or done.is_set():
            return
        if signal.SIGINT not in data or done.wait(GRACE_S):
            continue
        seen = 0
        while seen < 2:  # two looks 0.1 s apart: not a handler's hand-over (files.py's guard)
            if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
                return  # the main thread took it (the CLI's handler ran): its cleanup runs
            seen = seen + 1 if pending() else 0  # a guard of files.py: wait for it
            if done.wait(0.1):
                return
        try:
            os.write(2, (MESSAGE + "\n").encode())
        finally:
            os._exit(130)


@contextmanager
def interruptible(pending):
    """Within it, a Ctrl-C the main thread has not taken GRACE_S later ends the process
    (status 130, one line on stderr). ``pending()``: whether SIGINT's Python handler has
    not run yet (the CLI's sets SIGINT to SIG_IGN when it runs; while files.py renames
    files, its guard is the handler, and holds the signal back until the last rename).
    Only in the main thread (elsewhere: nothing)."""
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
    watcher = threading.Thread(target=_watch, args=(read_fd, done, pending), daemon=True, name="shadelab-interrupt")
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
