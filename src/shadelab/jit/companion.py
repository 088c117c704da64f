"""A second process that compiles some of a cold first frame's kernels into the on-disk
cache while this process compiles the others, so that a first frame uses both cores.

numba compiles one kernel at a time in a process (its global compiler lock), so a cold
first frame ran on one core of the 2-core machine while the other idled. numba's disk
cache is per kernel and safe across processes: a process writes a kernel's machine code
to a temporary file and renames it into place, data before index, and a dispatcher reads
the index again every time it is about to compile. So a companion process started at the
same time compiles the kernels the first frame needs last (its per-pixel shading:
pipeline/prefill.py) while this one compiles those it needs first (the vertex stage,
set-up, raster and attribute planes). When this process reaches a kernel the companion
*claimed*, it waits until the companion has said it is compiled (a line "compiled NAME"
on its stdout; ``wait_for``, called where kernels are first called: jit/specialise.py
and jit/entry_points.py) or has exited, and then loads that kernel from the disk cache
instead of compiling it a second time.

A companion that fails, or takes longer than ``WAIT_S``, costs only the wait: this
process then compiles the kernel itself, as it would have without one. One companion a
process (the module-level functions use it). Nothing here imports Qt or the pipeline.
"""
from __future__ import annotations

import os
import subprocess
import sys
import threading
import time
from pathlib import Path

__all__ = ["Companion", "start", "wait_for", "claimed", "stop", "waited_s", "returncode", "kernel_name",
           "WAIT_S"]

WAIT_S = 300.0  # the longest a first frame waits for the companion before compiling itself
_PACKAGE_PARENT = str(Path(__file__).resolve().parents[2])  # the folder holding shadelab/


def kernel_name(kernel) -> str:
    """The name a claim uses for a numba dispatcher (or any function): module.qualname."""
    py_func = getattr(kernel, "py_func", kernel)
    return f"{py_func.__module__}.{py_func.__qualname__}"


class Companion:
    """At most one second process, and the kernels it claimed."""

    def __init__(self, wait_s: float = WAIT_S):
        self.wait_s = wait_s
        self._lock = threading.Lock()
        self._process: subprocess.Popen | None = None
        self._claims: frozenset = frozenset()
        self._compiled: set = set()  # names the companion has said it compiled
        self._said = threading.Condition(self._lock)
        self._started_at = 0.0
        self.waited_s = 0.0  # how long this process waited for it

    def start(self, module: str, arguments: list[str], claims) -> bool:
        """Run ``module.main(arguments)`` in a new Python process as the companion, claiming
        the kernels named in ``claims`` (kernel_name, or entry_points.entry_name). False if
        one was started already."""
        with self._lock:
            if self._process is not None:
                return False
            code = (f"import sys; sys.path.insert(0, {_PACKAGE_PARENT!r}); "
                    f"from {module} import main; raise SystemExit(main(sys.argv[1:]))")
            self._process = subprocess.Popen([sys.executable, "-c", code, *arguments], stdin=subprocess.DEVNULL,
                                             stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                                             env=dict(os.environ))
            self._claims = frozenset(claims)
            self._started_at = time.monotonic()
            threading.Thread(target=self._listen, args=(self._process,), name="shadelab-companion",
                             daemon=True).start()
            return True

    def _listen(self, process) -> None:
        """Collect the companion's "compiled NAME" lines until it exits."""
        for line in process.stdout:
            if line.startswith("compiled "):
                with self._said:
                    self._compiled.add(line[len("compiled "):].strip())
                    self._said.notify_all()
        process.wait()
        with self._said:
            self._said.notify_all()

    def claimed(self) -> frozenset:
        """What the companion still claims (nothing once this process has waited for it)."""
        return self._claims

    def wait_for(self, name: str) -> None:
        """If the companion claimed ``name``, wait until it has said it compiled it or has
        exited (at most wait_s after its start; then it is ended), so that the kernel is
        loaded from the disk cache rather than compiled here. Afterwards ``name`` is no
        longer claimed, and after an exit nothing is."""
        process = self._process
        if name not in self._claims or process is None:
            return
        t = time.monotonic()
        with self._said:
            self._said.wait_for(lambda: name in self._compiled or process.poll() is not None,
                                timeout=max(0.0, self.wait_s - (t - self._started_at)))
            done = name in self._compiled
        if not done and process.poll() is None:  # past its time
            process.kill()
            process.wait()
        with self._lock:
            # whatever it left undone is compiled here from now on
            self._claims = self._claims - {name} if process.poll() is None else frozenset()
            self.waited_s += time.monotonic() - t

    def stop(self) -> None:
        """End the companion if it still runs (the window closed before its first frame)."""
        with self._lock:
            if self._process is not None and self._process.poll() is None:
                self._process.kill()
                self._process.wait()
            self._claims = frozenset()

    def returncode(self) -> int | None:
        """Its exit status; None if none was started or it still runs."""
        return None if self._process is None else self._process.poll()


_current = Companion()


def start(module: str, arguments: list[str], claims) -> bool:
    return _current.start(module, arguments, claims)


def claimed() -> frozenset:
    return _current.claimed()


def wait_for(name: str) -> None:
    _current.wait_for(name)


def stop() -> None:
    _current.stop()


def waited_s() -> float:
    return _current.waited_s


def returncode() -> int | None:
    return _current.returncode()
