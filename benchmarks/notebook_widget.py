"""Frame rate of the notebook's interactive view (``scene.show()``), driven as a browser
drives it: no X server, no GPU, no browser.

    PYTHONPATH=src .venv/bin/python benchmarks/notebook_widget.py [--rounds 5] [--frames 60]

Each frame is what the view does for one event in a live notebook: the event goes to
``View.handle_event`` (a pointer_move of a drag, a wheel notch) or a slider's value
changes, then jupyter_rfb's ``get_frame`` (``View.frame``: the scene rendered at 640x480
with the light's marker), then the JPEG that jupyter_rfb sends while the frame changes
(its own ``array2compressed`` at the widget's quality). Sending over the websocket and the
browser's decoding are not in it. The first two rows are the reference: ``Renderer.render``
alone at 640x480, no view, no marker, no JPEG, in the same blocks, on one numba thread (the
view's default) and on numba's default (every core); the last row is the view on every core. "CPU ms a frame" is the process's CPU time
(all its threads) per frame. Rows are measured side by side: every round runs one
block of ``--frames`` frames of each row, in turn; a row's figure is the median of its
blocks' frame rates, with their range. The table is written into docs/notebook.md.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import re
import statistics
import sys
import time
from pathlib import Path

os.environ.pop("DISPLAY", None)  # no X server: nothing here may need one
os.environ.pop("WAYLAND_DISPLAY", None)

WIDTH, HEIGHT = 640, 480
DOC = Path(__file__).resolve().parents[1] / "docs" / "notebook.md"
BEGIN, END = "<!-- notebook_widget.py: begin -->", "<!-- notebook_widget.py: end -->"


def machine() -> dict:
    import numba

    model = ""
    try:
        model = next(line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return {"cpu": model or platform.processor(), "cores": os.cpu_count(), "python": platform.python_version(),
            "numba": numba.__version__, "numba_threads": numba.config.NUMBA_NUM_THREADS}


def _drag(view, frames: int):
    """A left-drag (arcball) round a circle of 100 px about the view's centre."""
    cx, cy = WIDTH / 2, HEIGHT / 2
    view.handle_event({"type": "pointer_down", "x": cx + 100, "y": cy, "button": 1, "modifiers": ()})
    for k in range(1, frames + 1):
        a = math.radians(3.0 * k)
        yield lambda a=a: view.handle_event({"type": "pointer_move", "x": cx + 100 * math.cos(a),
                                             "y": cy - 100 * math.sin(a), "button": 1, "modifiers": ()})
    view.handle_event({"type": "pointer_up", "x": cx + 100, "y": cy, "button": 1, "modifiers": ()})


def _wheel(view, frames: int):
    for k in range(frames):
        yield lambda k=k: view.handle_event({"type": "wheel", "x": 0, "y": 0, "dx": 0, "dy": 100.0 if k % 2 else -100.0})


def _light_slider(view, frames: int):
    slider = view.controls["light.position.0"]
    for k in range(frames):
        yield lambda k=k: setattr(slider, "value", round(1.5 * math.sin(0.2 * k), 2))


def _bare(view, frames: int):
    """No view at all: the scene turned by a degree a frame and given to Renderer.render at
    640x480 (no light marker, no JPEG), the reference the other rows are read against."""
    for k in range(frames):
        yield lambda k=k: setattr(view, "bare_scene", view.scene.updated({"object.rotation": (-60.0 + k, 0.0, 20.0)}))


CT = {"material.model": "cook_torrance"}
ALL_CORES = None  # numba's default thread count (every core)
ROWS = [  # (label, scene changes, the gesture, the view's numba threads: 1 is show()'s default)
    ("Renderer.render alone, 1 thread (reference)", CT, _bare, 1),
    ("Renderer.render alone, numba's default threads", CT, _bare, ALL_CORES),
    ("drag, Cook-Torrance", CT, _drag, 1),
    ("drag, Blinn-Phong", {"material.model": "blinn_phong"}, _drag, 1),
    ("drag, Phong", {"material.model": "phong"}, _drag, 1),
    ("drag, Lambert", {"material.model": "lambert"}, _drag, 1),
    ("drag, Cook-Torrance, Gouraud", {"material.model": "cook_torrance", "render.shading": "gouraud"}, _drag, 1),
    ("wheel zoom, Cook-Torrance", CT, _wheel, 1),
    ("light slider, Cook-Torrance", CT, _light_slider, 1),
    ("drag, Cook-Torrance, `show(threads=None)`: numba's default threads", CT, _drag, ALL_CORES),
]


def block(view, gesture, frames: int) -> dict:
    """One block: per frame, the event, the frame and its JPEG, timed apart and together."""
    from jupyter_rfb._utils import array2compressed

    event_s = render_s = encode_s = 0.0
    start, cpu_start = time.perf_counter(), time.process_time()
    n = 0
    for send in gesture(view, frames):
        t0 = time.perf_counter()
        send()
        t1 = time.perf_counter()
        if gesture is _bare:
            with view._numba_threads():
                frame = view.renderer.render(view.bare_scene, WIDTH, HEIGHT)
            t3 = t2 = time.perf_counter()
        else:
            frame = view.canvas.get_frame()
            t2 = time.perf_counter()
            mimetype, data = array2compressed(frame, view.canvas.quality)
            t3 = time.perf_counter()
            assert mimetype == "image/jpeg" and len(data) > 1000
        assert frame.shape == (HEIGHT, WIDTH, 3)
        event_s, render_s, encode_s, n = event_s + t1 - t0, render_s + t2 - t1, encode_s + t3 - t2, n + 1
    total, cpu = time.perf_counter() - start, time.process_time() - cpu_start
    # CPU time of the whole process (every thread) a frame: what the frame costs whatever
    # else the machine runs, where the wall-clock rate depends on how much of it is ours.
    return {"fps": n / total, "event_ms": 1e3 * event_s / n, "render_ms": 1e3 * render_s / n,
            "encode_ms": 1e3 * encode_s / n, "cpu_ms": 1e3 * cpu / n}


def run(rounds: int, frames: int) -> dict:
    from shadelab import Scene
    from shadelab.notebook.view import View

    base = Scene.default()
    views = [View(base.updated(changes), WIDTH, HEIGHT, threads) for _, changes, _, threads in ROWS]
    for view, (_, _, gesture, _) in zip(views, ROWS):  # compile (or load) every kernel before timing
        block(view, gesture, 5)
    results = {label: [] for label, _, _, _ in ROWS}
    load = [os.getloadavg()[0]]
    for r in range(rounds):
        for view, (label, _, gesture, _) in zip(views, ROWS):
            results[label].append(block(view, gesture, frames))
        load.append(os.getloadavg()[0])
        print(f"round {r + 1} of {rounds} done (load average {load[-1]:.1f})", flush=True)
    assert "PySide6" not in sys.modules, "the notebook view must not import Qt"
    return {"machine": machine(), "rounds": rounds, "frames": frames, "size": [WIDTH, HEIGHT],
            "load_average": load, "rows": results}


def table(result: dict) -> str:
    m = result["machine"]
    lines = [f"{result['size'][0]}×{result['size'][1]}, {result['rounds']} rounds of {result['frames']}-frame blocks "
             f"per row, rows side by side; {m['cpu']}, {m['cores']} cores, {m['numba_threads']} numba threads, "
             f"Python {m['python']}, numba {m['numba']}; no X server, no GPU; load average "
             f"{min(result['load_average']):.1f}–{max(result['load_average']):.1f} during the run "
             f"(`benchmarks/notebook_widget.py`, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}).", "",
             "| row | frames/s, median (min–max of the blocks) | event ms | render ms | JPEG ms | CPU ms a frame |",
             "|---|---|---|---|---|---|"]
    for label, blocks in result["rows"].items():
        fps = [b["fps"] for b in blocks]

        def med(key):
            return statistics.median(b[key] for b in blocks)

        lines.append(f"| {label} | **{statistics.median(fps):.1f}** ({min(fps):.1f}–{max(fps):.1f}) | "
                     f"{med('event_ms'):.2f} | {med('render_ms'):.1f} | {med('encode_ms'):.1f} | "
                     f"{med('cpu_ms'):.1f} |")
    return "\n".join(lines)


def write_table(text: str) -> None:
    """Replace the table between the markers of docs/notebook.md (atomically)."""
    from shadelab.files import write_atomic

    page = DOC.read_text()
    if BEGIN not in page or END not in page:
        raise SystemExit(f"{DOC}: no {BEGIN} ... {END} markers to write the table between")
    new = re.sub(re.escape(BEGIN) + ".*?" + re.escape(END), lambda _: f"{BEGIN}\n{text}\n{END}", page, flags=re.S)
    write_atomic(DOC, new.encode())


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--no-doc", action="store_true", help="print the table only")
    ap.add_argument("--json", default=None, help="also write the raw blocks here")
    args = ap.parse_args()
    result = run(args.rounds, args.frames)
    text = table(result)
    print(text)
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2))
    if not args.no_doc:
        write_table(text)
        print(f"wrote the table into {DOC}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
