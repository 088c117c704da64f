"""A model file's top level, run once in a child process with a time limit, before the
file is imported into this one (the viewer, the grader).

A model file is someone's code. Whatever it raises is reported by the loader
(``usermodel.load_user_model``) as ``file:line: reason``; but an endless loop where the
file is imported, ``os._exit`` or a crash of the interpreter would take the importing
process with it. Here they take a child process, and come back as one sentence.
"""
from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

__all__ = ["run_top_level", "TOP_LEVEL_TIMEOUT_S", "COMPILE_TIMEOUT_S"]

TOP_LEVEL_TIMEOUT_S = 20.0  # the file's top level must end within this (the child's start-up included)
COMPILE_TIMEOUT_S = 180.0  # then its compile and grid check (the check's own limit: compiled.CHECK_LIMIT_S)
_FINISHED = "shadelab-top-level-finished"
_OK, _ERROR = "shadelab-model-ok", "shadelab-model-error "
# The child runs the file as a module (not __main__), whatever it raises, and says so at
# the end: without that line, the file ended the interpreter itself. With "compile" it
# then loads the file as the viewer would (usermodel.load_user_model: compiled into the
# disk cache, so that the parent only loads it, and checked over the grid of directions,
# whose time limit names a function that never returns) and says how that went; os._exit,
# because a check that timed out leaves a thread in the file's loop.
_CHILD = ("import os, runpy, sys\n"
          "try:\n"
          "    runpy.run_path(sys.argv[1], run_name='shadelab_user_model_check')\n"
          "except BaseException:\n"
          "    pass\n"
          f"print({_FINISHED!r}, flush=True)\n"
          "if sys.argv[2:] == ['compile']:\n"
          "    try:\n"
          "        from shadelab.errors import SceneError\n"
          "        from shadelab.usermodel import load_user_model\n"
          "        load_user_model(sys.argv[1])\n"
          f"        print({_OK!r}, flush=True)\n"
          "    except SceneError as e:  # the file as given, not as the child's folder shows it\n"
          "        where = f'{sys.argv[1]}:{e.line}: {e.reason}' if hasattr(e, 'reason') else str(e)\n"
          f"        print({_ERROR!r} + where, flush=True)\n"
          "    except BaseException as e:\n"
          f"        print({_ERROR!r} + sys.argv[1] + ':0: ' + e.__class__.__name__ + ': ' + str(e).split(chr(10))[0],"
          " flush=True)\n"
          "    sys.stdout.flush()\n"
          "    os._exit(0)\n")


def run_top_level(path: str | os.PathLike, timeout: float | None = None, compile: bool = False) -> str | None:
    """None when the file's top level finished (raising or not), else why not, in words;
    ``timeout`` (seconds): TOP_LEVEL_TIMEOUT_S as it is when called. With ``compile``, the
    child then also compiles and checks the file (within COMPILE_TIMEOUT_S), and its
    error, "file:line: reason" (the file as given), is returned as the reason."""
    import queue
    import threading

    path = Path(path)
    timeout = TOP_LEVEL_TIMEOUT_S if timeout is None else timeout
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    try:
        child = subprocess.Popen([sys.executable, "-c", _CHILD, str(path)] + (["compile"] if compile else []),
                                 stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, stdin=subprocess.DEVNULL,
                                 env=env, cwd=str(path.parent), text=True, errors="replace")
    except OSError as e:
        return f"cannot run Python to try the file ({e})"
    lines: queue.Queue = queue.Queue()

    def read():
        for line in child.stdout:
            lines.put(line.rstrip("\n"))
        lines.put(None)  # the child closed its output: it ended

    threading.Thread(target=read, daemon=True).start()

    def wait_for(marks, seconds):
        """The first line starting with one of ``marks``, None at the end of the output,
        or "" when ``seconds`` passed first."""
        deadline = time.monotonic() + seconds
        while True:
            try:
                line = lines.get(timeout=max(0.0, deadline - time.monotonic()))
            except queue.Empty:
                return ""
            if line is None or line.startswith(marks):
                return line

    phase = "running its top level"
    try:
        line = wait_for((_FINISHED,), timeout)
        if line == "":
            return (f"its top level did not finish within {timeout:g} s (an endless loop, or a long computation, "
                    "where the file is imported?)")
        if line is not None and compile:
            phase = "compiling it"
            line = wait_for((_OK, _ERROR), COMPILE_TIMEOUT_S)
            if line == "":
                return f"compiling and checking it did not finish within {COMPILE_TIMEOUT_S:g} s"
            if line is not None:
                return None if line == _OK else line[len(_ERROR):]
        elif line is not None:
            return None
    finally:
        if child.poll() is None:
            child.kill()
        child.wait()
        if child.stdout:
            child.stdout.close()
    code = child.returncode
    how = f"signal {-code}" if code < 0 else f"exit status {code}"
    return f"{phase} ended the Python process ({how}: os._exit, or a crash in an extension?)"
