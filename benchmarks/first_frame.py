"""Time from starting the viewer to its first frame on screen, with an empty kernel cache
(cold: numba compiles everything) and with the cache warm.

    .venv/bin/python benchmarks/first_frame.py [--cold N] [--warm N]

Each run is a fresh process that opens the real window (under the display in $DISPLAY, or
offscreen), and reports when the first frame is shown; the time runs from just before the
process is started, so it includes Python's start, the imports and Qt's. Cold runs use a
new empty NUMBA_CACHE_DIR each; warm runs share one that a first run has filled."""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

_CHILD = r"""
import sys, time
from shadelab.viewer.app import prepare_process
prepare_process()  # as `shadelab view` does
from PySide6.QtWidgets import QApplication
app = QApplication(sys.argv[:1])
from shadelab import Scene
from shadelab.viewer.window import MainWindow
w = MainWindow(Scene.default())
w.show()
app.processEvents()
print(f"WINDOW_SHOWN {time.time():.6f}", flush=True)
def done(result):
    if w.shown_level >= 1:
        print(f"FIRST_FRAME {time.time():.6f}", flush=True)
        print(f"CPU_SECONDS {time.process_time():.3f}", flush=True)  # all threads: less moved by the load
        w.dirty = False
        app.quit()
w.worker.finished.connect(done)
app.exec()
"""


def one_run(cache_dir: str, src: str | None = None, after_window: bool = False):
    """Seconds from the process's start to the first frame (and, ``after_window``, also
    from the window's showing: a pair); ``src``: the package's source folder to run."""
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir, XDG_CONFIG_HOME=cache_dir)
    if src:
        env["PYTHONPATH"] = src
    start = time.time()
    out = subprocess.run([sys.executable, "-c", _CHILD], env=env, capture_output=True, text=True, timeout=1800)
    marks = dict(line.split()[:2] for line in out.stdout.splitlines()
                 if line.startswith(("FIRST_FRAME", "WINDOW_SHOWN", "CPU_SECONDS")))
    if "FIRST_FRAME" in marks:
        first = float(marks["FIRST_FRAME"])
        if after_window:
            return first - start, first - float(marks["WINDOW_SHOWN"]), float(marks["CPU_SECONDS"])
        return first - start
    raise RuntimeError(f"no first frame: {out.stderr[-2000:]}")


def alternated(baseline: str, cold: int) -> int:
    """Cold runs of ``baseline`` (a src folder) and of this checkout in turn, each timed
    from the process's start and from the window's showing."""
    here = str(Path(__file__).resolve().parent.parent / "src")
    print(f"load average at the start: {os.getloadavg()[0]:.1f}", flush=True)
    times: dict = {}
    for k in range(cold):
        for name, src in (("baseline", baseline), ("this", here)):
            with tempfile.TemporaryDirectory() as empty:
                total, shown, cpu = one_run(empty, src, after_window=True)
            times.setdefault(name, []).append((total, shown, cpu))
            print(f"round {k + 1} {name}: {total:.1f} s from the start, {shown:.1f} s from the window, "
                  f"{cpu:.1f} CPU seconds in the process (load {os.getloadavg()[0]:.1f})", flush=True)
    for name, xs in times.items():
        print(f"{name}: from the start median {statistics.median(x[0] for x in xs):.1f} s, from the window median "
              f"{statistics.median(x[1] for x in xs):.1f} s, CPU seconds median {statistics.median(x[2] for x in xs):.1f}"
              f" (n = {len(xs)})")
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cold", type=int, default=3)
    ap.add_argument("--warm", type=int, default=5)
    ap.add_argument("--baseline", default=None, help="a src folder to alternate cold runs with (e.g. main's)")
    args = ap.parse_args()
    if args.baseline:
        return alternated(args.baseline, args.cold)
    results = {}
    with tempfile.TemporaryDirectory() as shared:
        cold = []
        for _ in range(args.cold):
            with tempfile.TemporaryDirectory() as empty:
                cold.append(one_run(empty))
                print(f"cold {cold[-1]:.1f} s", flush=True)
        one_run(shared)  # fills the shared cache
        warm = []
        for _ in range(args.warm):
            warm.append(one_run(shared))
            print(f"warm {warm[-1]:.2f} s", flush=True)
        results = {"cold": cold, "warm": warm}
    for kind, xs in results.items():
        if xs:
            print(f"{kind}: median {statistics.median(xs):.2f} s, min {min(xs):.2f}, max {max(xs):.2f} (n = {len(xs)})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
