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
from pathlib import Path

__all__ = ["run_top_level", "TOP_LEVEL_TIMEOUT_S"]

TOP_LEVEL_TIMEOUT_S = 20.0  # the file's top level must end within this (the child's start-up included)
_FINISHED = "shadelab-top-level-finished"
# The child runs the file as a module (not __main__), whatever it raises, and says so at
# the end: without that line, the file ended the interpreter itself.
_CHILD = ("import runpy, sys\n"
          "try:\n"
          "    runpy.run_path(sys.argv[1], run_name='shadelab_user_model_check')\n"
          "except BaseException:\n"
          "    pass\n"
          f"print({_FINISHED!r}, flush=True)\n")


def run_top_level(path: str | os.PathLike, timeout: float | None = None) -> str | None:
    """None when the file's top level finished (raising or not), else why not, in words;
    ``timeout`` (seconds): TOP_LEVEL_TIMEOUT_S as it is when called."""
    path = Path(path)
    timeout = TOP_LEVEL_TIMEOUT_S if timeout is None else timeout
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    try:
        done = subprocess.run([sys.executable, "-c", _CHILD, str(path)], capture_output=True, timeout=timeout,
                              env=env, cwd=str(path.parent), stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired:
        return (f"its top level did not finish within {timeout:g} s (an endless loop, or a long computation, "
                "where the file is imported?)")
    except OSError as e:
        return f"cannot run Python to try the file ({e})"
    if _FINISHED.encode() in done.stdout:
        return None
    how = f"signal {-done.returncode}" if done.returncode < 0 else f"exit status {done.returncode}"
    return f"running its top level ended the Python process ({how}: os._exit, or a crash in an extension?)"
