"""Frames a second the viewer puts on screen while the user drags, at 1600 x 1000: the
default scene, and a 250,000-triangle body with and without the coarse tessellation that
the viewer draws during gestures on heavy meshes (viewer/window.py, COARSE_ABOVE).

    .venv/bin/python benchmarks/viewer_drag.py [--rounds 3] [--seconds 3] [--out docs/viewer-performance.md]

Each drag is a fresh process (offscreen unless QT_QPA_PLATFORM says otherwise) that opens
the real window, fixes the viewport at 1600 x 1000, draws two frames at rest (the second
is timed, as the viewer times it) and then drags for ``--seconds`` with 120 mouse moves a
second sent from a timer in Qt's own event loop. The configurations run in turn within a
round, ``--rounds`` rounds, so that a change in the machine's load touches all of them
alike. The background warm-up is off (the drag alone is measured). It writes its one
current table to ``--out`` (a block the performance page can include), and prints it."""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

WIDTH, HEIGHT = 1600, 1000
HEAVY_SEGMENTS = 62_501  # 4 x 62,501 - 4 = 250,000 triangles
CONFIGS = [
    ("default scene", None, True),
    ("250k triangles, coarse while moving", HEAVY_SEGMENTS, True),
    ("250k triangles, full mesh while moving (before)", HEAVY_SEGMENTS, False),
]

_CHILD = r"""
import json, statistics, sys, time
from shadelab.viewer.app import prepare_process
prepare_process()
from PySide6.QtCore import QEvent, QEventLoop, QPointF, Qt, QTimer
from PySide6.QtGui import QMouseEvent
from PySide6.QtWidgets import QApplication
from shadelab import Scene
from shadelab.viewer import window as window_module
from shadelab.viewer.window import MainWindow
segments, coarse, seconds, width, height = json.loads(sys.argv[1])
if not coarse:
    window_module.COARSE_ABOVE = 10 ** 12
MainWindow.background_warmup = False
app = QApplication(sys.argv[:1])
scene = Scene.default() if segments is None else Scene.default().updated({"tessellation.segments": segments})
w = MainWindow(scene)
w.show()
w.viewport.setFixedSize(width, height)
for _ in range(3):  # the first frame loads the kernels: not timed; the others are, at rest
    w.render_now(timeout=600)
w.plots.wait_drawn()
vp = w.viewport
shown = []
w.worker.finished.connect(lambda r: shown.append((time.perf_counter(), r.image.shape[:2] if r.image is not None else None,
                                                  bool(r.request.coarse_segments), r.ms, len(r.mesh.triangles) if r.mesh is not None else 0)))
def send(kind, x, buttons):
    p = QPointF(x, height // 2)
    QApplication.sendEvent(vp, QMouseEvent(kind, p, p, Qt.LeftButton if kind != QEvent.MouseMove else Qt.NoButton,
                                           buttons, Qt.NoModifier))
send(QEvent.MouseButtonPress, 200, Qt.LeftButton)
moves = iter(range(10 ** 9))
timer = QTimer()
timer.setTimerType(Qt.PreciseTimer)
timer.timeout.connect(lambda: send(QEvent.MouseMove, 200 + next(moves) % (width // 2), Qt.LeftButton))
loop = QEventLoop()
start = time.perf_counter()
timer.start(1000 // 120)
QTimer.singleShot(int(seconds * 1000), loop.quit)
loop.exec()
timer.stop()
send(QEvent.MouseButtonRelease, 200, Qt.NoButton)
during = [s for s in shown if start <= s[0] <= start + seconds and s[1] is not None]
w.dirty = False
w.close()
print("RESULT " + json.dumps({
    "fps": len(during) / seconds,
    "coarse": sum(s[2] for s in during) / max(1, len(during)),
    "sizes": sorted({f"{s[1][1]}x{s[1][0]}" for s in during}),
    "triangles": sorted({s[4] for s in during}),
    "render_ms": statistics.median(s[3] for s in during) if during else None}))
"""


def one_drag(segments, coarse, seconds) -> dict:
    with tempfile.TemporaryDirectory(prefix="shadelab-drag-") as config:
        env = dict(os.environ, QT_QPA_PLATFORM=os.environ.get("QT_QPA_PLATFORM", "offscreen"), XDG_CONFIG_HOME=config)
        out = subprocess.run([sys.executable, "-c", _CHILD, json.dumps([segments, coarse, seconds, WIDTH, HEIGHT])],
                             capture_output=True, text=True, env=env, timeout=1800)
    for line in out.stdout.splitlines():
        if line.startswith("RESULT "):
            return json.loads(line[7:])
    raise RuntimeError(f"no result: {out.stderr[-3000:]}")


def machine() -> str:
    try:
        model = next(line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name"))
    except (OSError, StopIteration):
        model = platform.processor()
    return f"{model}, {os.cpu_count()} cores"


def table(results: dict, rounds: int, seconds: float, loads: tuple) -> str:
    lines = [f"Frames on screen a second while dragging at {WIDTH}×{HEIGHT} (`benchmarks/viewer_drag.py --rounds "
             f"{rounds} --seconds {seconds:g}`, {time.strftime('%Y-%m-%d %H:%M', time.gmtime())} UTC; {machine()}; "
             f"load average {loads[0]:.1f} at the start, {loads[1]:.1f} at the end; configurations alternated within "
             "each round, a fresh process each drag).", "",
             "| body | frames/s on screen, median (min–max) | frames drawn coarse | frame sizes | triangles drawn "
             "| render ms, median |",
             "|---|---|---|---|---|---|"]
    for name, runs in results.items():
        fps = [r["fps"] for r in runs]
        sizes = sorted({s for r in runs for s in r["sizes"]}, key=lambda s: int(s.split("x")[0]))
        tris = sorted({t for r in runs for t in r["triangles"]})
        ms = [r["render_ms"] for r in runs if r["render_ms"] is not None]
        lines.append(f"| {name} | {statistics.median(fps):.1f} ({min(fps):.1f}–{max(fps):.1f}) | "
                     f"{statistics.median(r['coarse'] for r in runs):.0%} | {', '.join(sizes)} | "
                     f"{', '.join(f'{t:,}' for t in tris)} | {statistics.median(ms):.0f} |")
    return "\n".join(lines) + "\n"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent.parent / "docs" / "viewer-performance.md"))
    args = ap.parse_args()
    start_load = os.getloadavg()[0]
    results: dict = {name: [] for name, _, _ in CONFIGS}
    for round_ in range(args.rounds):
        for name, segments, coarse in CONFIGS:
            r = one_drag(segments, coarse, args.seconds)
            results[name].append(r)
            print(f"round {round_ + 1}: {name}: {r['fps']:.1f} frames/s, {r['coarse']:.0%} coarse, sizes {r['sizes']}",
                  flush=True)
    text = table(results, args.rounds, args.seconds, (start_load, os.getloadavg()[0]))
    print(text)
    out = Path(args.out)
    block = f"<!-- viewer_drag.py: begin -->\n{text}<!-- viewer_drag.py: end -->\n"
    old = out.read_text() if out.exists() else "# The viewer's drag: frames on screen\n\n"
    if "<!-- viewer_drag.py: begin -->" in old:
        head, rest = old.split("<!-- viewer_drag.py: begin -->", 1)
        new = head + block + rest.split("<!-- viewer_drag.py: end -->\n", 1)[-1]
    else:
        new = old + block
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "src"))
    from shadelab.files import write_atomic

    write_atomic(out, new.encode())
    return 0


if __name__ == "__main__":
    sys.exit(main())
