"""Time from starting the viewer to its first frame on screen, with an empty kernel cache
(cold: numba compiles everything) and with the cache warm; writes its table into
docs/viewer-performance.md.

    .venv/bin/python benchmarks/first_frame.py [--cold N] [--warm N] [--baseline SRC]
    .venv/bin/python benchmarks/first_frame.py --make-run REPO

Each run is a fresh process that opens the real window (under the display in $DISPLAY, or
offscreen) as `shadelab view` does, and reports when the first frame is shown: seconds
from just before the process started (Python's start, the imports and Qt's included) and
from the window's showing, and CPU seconds: the viewer process's own, and its companion's
(the second process that compiles the per-pixel shading meanwhile, jit/companion.py), which
a loaded machine moves far less than wall-clock seconds. Cold runs use a new empty
NUMBA_CACHE_DIR each; warm runs share one that a first run has filled. ``--baseline SRC``
alternates each cold and each warm run with one of another checkout's src folder (say
the commit before a change), so that the machine's load falls on both alike.

``--make-run REPO`` clones REPO (a path or URL) into a temporary folder and times `make
run` there, cold, from the command to the viewer's "first frame on screen" line: the
install into a fresh .venv, then the first start (the viewer is closed after the line).
"""
from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
_CHILD = r"""
import resource, sys, time
from shadelab.viewer.app import prepare_process
prepare_process()  # as `shadelab view` does (viewer/app.py's run_viewer), in its order
from shadelab import Scene
try:
    from shadelab.pipeline.warmup import start_companion
    start_companion(Scene.default())
except ImportError:  # a checkout from before the companion
    pass
from PySide6.QtWidgets import QApplication
app = QApplication(sys.argv[:1])
from shadelab.viewer.window import MainWindow
w = MainWindow(Scene.default())
w.show()
app.processEvents()
print(f"WINDOW_SHOWN {time.time():.6f}", flush=True)
def done(result):
    if w.shown_level >= 1:
        print(f"FIRST_FRAME {time.time():.6f}", flush=True)
        print(f"CPU_SECONDS {time.process_time():.3f}", flush=True)  # all threads of this process
        try:  # the companion says "compiled" before it exits: its CPU counts once it is reaped
            from shadelab.jit import companion
            if companion._current._process is not None:
                companion._current._process.wait(timeout=60)
        except ImportError:
            pass
        children = resource.getrusage(resource.RUSAGE_CHILDREN)
        print(f"COMPANION_CPU {children.ru_utime + children.ru_stime:.3f}", flush=True)
        w.dirty = False
        app.quit()
w.worker.finished.connect(done)
app.exec()
"""
_MARKS = ("FIRST_FRAME", "WINDOW_SHOWN", "CPU_SECONDS", "COMPANION_CPU")


def machine() -> str:
    try:
        model = next(line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name"))
    except (OSError, StopIteration):
        model = platform.processor()
    return f"{model}, {os.cpu_count()} cores"


def one_run(cache_dir: str, src: str | None = None) -> dict:
    """One viewer start: seconds from the process's start and from the window to the first
    frame, and CPU seconds of the process and of its companion. ``src``: the package's
    source folder to run (else this checkout's)."""
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir, XDG_CONFIG_HOME=cache_dir,
               PYTHONPATH=src or str(ROOT / "src"))
    start = time.time()
    out = subprocess.run([sys.executable, "-c", _CHILD], env=env, capture_output=True, text=True, timeout=1800)
    marks = dict(line.split()[:2] for line in out.stdout.splitlines() if line.startswith(_MARKS))
    if "FIRST_FRAME" not in marks:
        raise RuntimeError(f"no first frame: {out.stderr[-2000:]}")
    first = float(marks["FIRST_FRAME"])
    return {"start": first - start, "window": first - float(marks["WINDOW_SHOWN"]),
            "cpu": float(marks["CPU_SECONDS"]), "companion_cpu": float(marks.get("COMPANION_CPU", 0.0))}


def _row(name: str, runs: list[dict]) -> str:
    def spread(key, fmt="{:.1f}"):
        xs = [r[key] for r in runs]
        return f"{fmt.format(statistics.median(xs))} ({fmt.format(min(xs))}–{fmt.format(max(xs))})"
    return (f"| {name} | {len(runs)} | {spread('window')} | {spread('start')} | {spread('cpu')} "
            f"| {spread('companion_cpu')} |")


def table(results: dict, command: str, loads: tuple) -> str:
    lines = [f"First frame of the default scene in the viewer (`{command}`, "
             f"{time.strftime('%Y-%m-%d %H:%M', time.gmtime())} UTC; {machine()}; load average {loads[0]:.1f} "
             f"at the start, {loads[1]:.1f} at the end; a fresh process each run, this checkout's and the "
             "baseline's alternated).", "",
             "| kernel cache | runs | s from the window, median (min–max) | s from the process start "
             "| CPU s, viewer process | CPU s, companion process |",
             "|---|---|---|---|---|---|"]
    lines += [_row(name, runs) for name, runs in results.items() if runs]
    return "\n".join(lines) + "\n"


def write_table(text: str, page: Path) -> None:
    begin, end = "<!-- first_frame.py: begin -->", "<!-- first_frame.py: end -->\n"
    block = f"{begin}\n{text}{end}"
    old = page.read_text() if page.exists() else ""
    if begin in old:
        head, rest = old.split(begin, 1)
        new = head + block + rest.split(end, 1)[-1]
    else:
        new = old + ("\n## The first frame\n\n" if old else "") + block
    sys.path.insert(0, str(ROOT / "src"))
    from shadelab.files import write_atomic

    write_atomic(page, new.encode())


def make_run(repo: str) -> int:
    """`make run` in a fresh clone of ``repo``, cold: seconds to the install's end and to
    the first frame, from the command."""
    with tempfile.TemporaryDirectory() as tmp:
        clone = Path(tmp) / "shadelab"
        subprocess.run(["git", "clone", "-q", repo, str(clone)], check=True)
        env = dict(os.environ, NUMBA_CACHE_DIR=str(Path(tmp) / "cache"), XDG_CONFIG_HOME=str(Path(tmp) / "config"))
        start = time.time()
        proc = subprocess.Popen(["make", "run"], cwd=clone, env=env, stdout=subprocess.PIPE,
                                stderr=subprocess.STDOUT, text=True, start_new_session=True)
        installed = first = None
        for line in proc.stdout:
            now = time.time() - start
            if installed is None and line.startswith("shadelab: opening the viewer"):
                installed = now
            print(f"{now:7.1f} s  {line}", end="", flush=True)
            if line.startswith("shadelab: first frame on screen"):
                first = now
                break
        os.killpg(proc.pid, 15)
        proc.wait()
    if first is None:
        print("make run ended without a first frame")
        return 1
    print(f"make run on a fresh clone ({machine()}, load average {os.getloadavg()[0]:.1f}): installed after "
          f"{installed:.1f} s, first frame {first:.1f} s after the command ({first - installed:.1f} s after the install)")
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cold", type=int, default=3)
    ap.add_argument("--warm", type=int, default=3)
    ap.add_argument("--baseline", default=None, help="a src folder whose cold runs alternate with this checkout's")
    ap.add_argument("--make-run", default=None, metavar="REPO", help="time `make run` in a fresh clone of REPO")
    ap.add_argument("--page", default=str(ROOT / "docs" / "viewer-performance.md"))
    args = ap.parse_args()
    if args.make_run:
        return make_run(args.make_run)
    loads = [os.getloadavg()[0]]
    results: dict = {"empty (cold)": [], "empty (cold), baseline": [], "warm": [], "warm, baseline": []}
    for k in range(args.cold):
        for name, src in (("empty (cold)", None), ("empty (cold), baseline", args.baseline)):
            if name.endswith("baseline") and not args.baseline:
                continue
            with tempfile.TemporaryDirectory() as empty:
                r = one_run(empty, src)
            results[name].append(r)
            print(f"round {k + 1} {name}: {r['window']:.1f} s from the window, {r['start']:.1f} s from the start, "
                  f"CPU {r['cpu']:.1f} s + companion {r['companion_cpu']:.1f} s (load {os.getloadavg()[0]:.1f})",
                  flush=True)
    if args.warm:
        with tempfile.TemporaryDirectory() as shared:  # one cache for both: numba keys it by source path
            sides = [("warm", None)] + ([("warm, baseline", args.baseline)] if args.baseline else [])
            for _, src in sides:
                one_run(shared, src)  # fills the shared cache
            for _ in range(args.warm):  # alternated, as the cold runs
                for name, src in sides:
                    results[name].append(one_run(shared, src))
                    print(f"{name}: {results[name][-1]['window']:.2f} s from the window", flush=True)
    loads.append(os.getloadavg()[0])
    command = f"benchmarks/first_frame.py --cold {args.cold} --warm {args.warm}" + (
        " --baseline SRC" if args.baseline else "")
    text = table(results, command, tuple(loads))
    print(text)
    write_table(text, Path(args.page))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
