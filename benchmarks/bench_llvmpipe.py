"""shadelab against Mesa's llvmpipe on the same frames, in one process, in blocks.

    .venv/bin/python benchmarks/bench_llvmpipe.py [--frames 15] [--rounds 5] [--json benchmarks/last_run.json]
    .venv/bin/python benchmarks/bench_llvmpipe.py --only 800x600/64      (some rows only, no viewer)

A full run (no --only) also writes its table into docs/performance.md, between the
markers of benchmarks/bench_page.py; --page PATH writes it for any run, --page '' never.

For each row: per-pixel ("phong") interpolation, culling on, perspective, the body filling
about 40-50% of the frame, its rotation changing every frame; Cook-Torrance and Phong in
every size row (issue 14's target: ratio <= 0.5 for both), and Lambert and Blinn-Phong at
800x600 and 512 segments beside them. Then the viewer while dragging, at 800x600 (the
default scene) and at 1920x1080 with 512 segments (issue 14: 60 frames/s at full size).
shadelab's time is one ``Renderer.render(scene)`` (vertex stage to uint8 image); llvmpipe's
is the draw plus the read-back into NumPy.

Method (issue 14): frames are timed in blocks, ``--frames`` shadelab frames, then as many
llvmpipe frames, for ``--rounds`` rounds; each side's figure is its best block's median.
Interleaving single frames made numba's thread pool and llvmpipe's threads fight over the
cores and slowed both. The spread of the block medians over the rounds is printed, and the
ratio of each round's medians. The last frame of each row is also compared pixel by pixel.
"""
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

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from gl_reference import GLReference  # noqa: E402  (the tests' OpenGL oracle)

import bench_page  # noqa: E402  (benchmarks/: the page's table)

from shadelab import Renderer, Scene  # noqa: E402
from shadelab.pipeline.work_queue import LAUNCH_COUNTS, compile_parallel  # noqa: E402

CT = "cook_torrance"
TARGET = 0.5  # issue 14: shadelab's time at most half llvmpipe's, for Cook-Torrance and Phong
SIZES = [(800, 600, 64), (800, 600, 512), (800, 600, 4096), (1920, 1080, 64), (1920, 1080, 4096)]
# width, height, segments, model, ratio at most (None: printed, no target)
# Bodies beside the cone (issue 27): "KIND:TOLERANCE" in place of the segment count.
BODIES = {"ellipsoid": {"body.kind": "ellipsoid", "body.a": 1.0, "body.b": 0.6, "body.height": 1.6},
          "torus_hull": {"body.kind": "torus_hull", "body.a": 1.0, "body.b": 0.35}}
ROWS = ([(w, h, n, model, TARGET) for w, h, n in SIZES for model in (CT, "phong")]
        + [(800, 600, 512, model, None) for model in ("lambert", "blinn_phong")]
        + [(800, 600, f"{body}:{tol}", CT, TARGET) for body in BODIES for tol in ("1e-3", "1e-4")])
TARGET_COVERAGE = 0.40
WARM_UP = 5


def rotation(k: int):
    return [-60.0 + 7.0 * k, 13.0 * k, 20.0 + 5.0 * k]


def base_scene(width, height, segments, distance=5.0, model=CT):
    body = {"tessellation.segments": segments}
    if isinstance(segments, str):  # "KIND:TOLERANCE": another body at a certified tolerance
        kind, tol = segments.split(":")
        body = dict(BODIES[kind], **{"tessellation.tolerance": float(tol)})
    return Scene.default().updated({
        "render.width": width, "render.height": height, **body,
        "render.shading": "phong", "material.model": model, "render.cull": True,
        "camera.projection": "perspective", "camera.distance": distance, "render.mode": "shaded",
        "render.ssaa": 1, "render.srgb": False})


def fit_distance(renderer, width, height, segments, frames=12):
    """The camera distance at which the body covers TARGET_COVERAGE of the frame on average."""
    distance = 5.0
    for _ in range(3):
        cov = []
        for k in range(frames):
            renderer.render(base_scene(width, height, segments, distance).updated({"object.rotation": rotation(k)}))
            cov.append((renderer.framebuffer.vis_tri >= 0).mean())
        distance *= float(np.sqrt(np.mean(cov) / TARGET_COVERAGE))
    return distance


def compare(a: np.ndarray, b: np.ndarray, background) -> dict:
    """Coverage IoU (a pixel differs from the background) and the mean difference in levels."""
    bg = np.round(np.asarray(background) * 255)
    ca, cb = (np.abs(a.astype(int) - bg) > 0).any(axis=2), (np.abs(b.astype(int) - bg) > 0).any(axis=2)
    iou = (ca & cb).sum() / max(1, (ca | cb).sum())
    both = ca & cb
    mean = float(np.abs(a.astype(float) - b.astype(float))[both].mean()) if both.any() else 0.0
    return {"iou": float(iou), "mean_diff": mean}


def _block(draw, scenes) -> float:
    """Median seconds of draw(scene) over the block."""
    times = []
    for s in scenes:
        t = time.perf_counter()
        draw(s)
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def run_row(renderer, gl, width, height, segments, model, frames, rounds, distances):
    key = (width, height, segments)
    if key not in distances:
        distances[key] = fit_distance(renderer, width, height, segments)
    scene = base_scene(width, height, segments, distances[key], model)
    scenes = [scene.updated({"object.rotation": rotation(k)}) for k in range(frames)]
    background = scene["render.background"]
    mesh = renderer.mesh_for(scene).mesh

    def ours(s):
        renderer.render(s)

    def theirs(s):
        gl.set_frame(renderer.frame_for(s))  # uniforms only (outside the timed draw); the mesh was uploaded once
        t = time.perf_counter()
        gl.draw(background)
        return time.perf_counter() - t

    for s in scenes[:WARM_UP]:
        ours(s)
        theirs(s)
    compile_parallel()  # a body of its own may launch a pass with new argument types (nothing, else)
    ms_ours, ms_gl = [], []
    for _ in range(rounds):
        ms_ours.append(1000 * _block(ours, scenes))
        ms_gl.append(1000 * float(np.median([theirs(s) for s in scenes])))
    image = renderer.render(scenes[-1])
    coverage = float((renderer.framebuffer.vis_tri >= 0).mean())
    gl.set_frame(renderer.frame)
    reference = gl.draw(background)
    best_ours, best_gl = min(ms_ours), min(ms_gl)
    return {"width": width, "height": height, "segments": segments, "model": model,
            "triangles": len(mesh.triangles), "camera_distance": distances[key], "coverage": coverage,
            "frames": frames, "rounds": rounds, "shadelab_ms": best_ours, "llvmpipe_ms": best_gl,
            "shadelab_round_ms": ms_ours, "llvmpipe_round_ms": ms_gl, "ratio": best_ours / best_gl,
            "round_ratios": [a / b for a, b in zip(ms_ours, ms_gl)], **compare(image, reference, background)}


MODELS_FRAME = (800, 600, 512)  # where the models are compared with Cook-Torrance (issue 11)
MODELS = (CT, "lambert", "phong", "blinn_phong")


def models_side_by_side(renderer, frames, rounds, distances) -> dict:
    """Each model's time over Cook-Torrance's on the same frames, measured side by side:
    per round one block of each model in turn, so that a change in the host's speed
    between rows does not enter the ratio. Per model: its best block's median over
    Cook-Torrance's, and the range of the per-round ratios."""
    width, height, segments = MODELS_FRAME
    key = (width, height, segments)
    if key not in distances:
        distances[key] = fit_distance(renderer, width, height, segments)
    scenes = {m: [base_scene(width, height, segments, distances[key], m).updated({"object.rotation": rotation(k)})
                  for k in range(frames)] for m in MODELS}
    for m in MODELS:
        for s in scenes[m][:WARM_UP]:
            renderer.render(s)
    ms = {m: [] for m in MODELS}
    for _ in range(rounds):
        for m in MODELS:
            ms[m].append(1000 * _block(renderer.render, scenes[m]))
    return {m: {"ms": min(ms[m]), "round_ms": ms[m], "vs_cook_torrance": min(ms[m]) / min(ms[CT]),
                "round_ratios": [a / b for a, b in zip(ms[m], ms[CT])]} for m in MODELS}


def startup_seconds(repeats=3) -> float:
    """Process start to the first 800 x 600 frame, kernel cache warm (best of a few)."""
    code = "from shadelab import Renderer, Scene; Renderer().render(Scene.default())"
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        subprocess.run([sys.executable, "-c", code], check=True)
        best = min(best, time.perf_counter() - t)
    return best


def viewer_drag_fps(width=800, height=600, segments=None, seconds=3.0, rounds=3) -> dict:
    """``rounds`` drags of ``_drag_once`` in one process of its own, set up as ``shadelab
    view`` sets up its own (viewer.app.prepare_process: OpenMP's threads sleep between
    loops, which OpenMP reads once, when numba first starts it: this process has started
    it for the renderer's rows). ``fps`` and ``full_size_fps`` are the rounds' medians.

    The window's settings are the child's own (XDG_CONFIG_HOME, a new directory, as in
    first_frame.py): the user's saved layout (which docks are open, and how large) would
    change what the drag measures, and closing the window would overwrite it with the
    benchmark's."""
    job = json.dumps([width, height, segments, seconds, rounds])
    with tempfile.TemporaryDirectory(prefix="shadelab-bench-") as config:
        env = dict(os.environ, QT_QPA_PLATFORM=os.environ.get("QT_QPA_PLATFORM", "offscreen"),
                   XDG_CONFIG_HOME=config)
        child = subprocess.run([sys.executable, __file__, "--viewer-child", job], capture_output=True, text=True,
                               check=True, env=env)
    return json.loads(child.stdout.strip().splitlines()[-1])


def _drag_rounds(width, height, segments, seconds, rounds) -> dict:
    from shadelab.viewer.app import prepare_process

    prepare_process()
    drags = [_drag_once(width, height, segments, seconds) for _ in range(rounds)]
    return {"width": width, "height": height, "segments": segments,
            "fps": statistics.median(d["fps"] for d in drags),
            "full_size_fps": statistics.median(d["full_size_fps"] for d in drags),
            "rounds": [{"fps": d["fps"], "full_size_fps": d["full_size_fps"]} for d in drags],
            "frame_sizes": sorted({tuple(s) for d in drags for s in d["frame_sizes"]})}


def _drag_once(width, height, segments, seconds) -> dict:
    """Frames per second the viewer shows at width x height (the default scene, at
    ``segments`` if given) while a drag sends 120 mouse moves a second, from a timer in
    Qt's own event loop (so the GUI thread idles between events, as it does under a
    person's hand); ``full_size_fps`` counts only the frames drawn at the viewport's size
    (while a drag outruns it, the viewer shows reduced frames)."""
    from PySide6.QtCore import QEvent, QEventLoop, QPointF, Qt, QTimer
    from PySide6.QtGui import QMouseEvent
    from PySide6.QtWidgets import QApplication

    from shadelab.viewer.window import MainWindow

    app = QApplication.instance() or QApplication([])
    scene = Scene.default()
    if segments is not None:
        scene = scene.updated({"tessellation.segments": segments})
    window = MainWindow(scene)
    window.show()
    window.viewport.setFixedSize(width, height)
    window.render_now()
    window.render_now()  # the first frame also loads the kernels
    # The plots dock computes and draws its curves once a window opens (on a cache that
    # another version's sources left, its thread compiles them for 9 s first): the drag
    # starts on the settled window, not during that.
    window.plots.wait_drawn()
    vp = window.viewport
    shown = []
    window.worker.finished.connect(lambda r: shown.append((time.perf_counter(),
                                                           r.image.shape[:2] if r.image is not None else None)))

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
    during = [t for t in shown if start <= t[0] <= start + seconds]
    sizes = sorted({tuple(t[1]) for t in during if t[1]})
    window.dirty = False
    window.close()
    full = [t for t in during if t[1] is not None and tuple(t[1]) == (height, width)]
    return {"width": width, "height": height, "segments": segments,  # None: the default scene's tolerance
            "fps": len(during) / seconds, "full_size_fps": len(full) / seconds,
            "frame_sizes": [list(s) for s in sizes]}


def machine() -> dict:
    import numba

    model = ""
    try:
        model = next(line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return {"cpu": model or platform.processor(), "cores": os.cpu_count(), "python": platform.python_version(),
            "numba": numba.__version__, "numba_threads": numba.config.NUMBA_NUM_THREADS,
            "threading_layer": numba.threading_layer()}


def run_provenance() -> dict:
    """When and on what code the run started, and how busy the machine was then."""
    try:
        commit = subprocess.run(["git", "describe", "--always", "--dirty"], capture_output=True, text=True,
                                cwd=Path(__file__).parent, timeout=10).stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        commit = None
    return {"when": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "commit": commit,
            "load_average": list(os.getloadavg())}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--frames", type=int, default=15, help="frames per block (at least 5)")
    parser.add_argument("--rounds", type=int, default=5, help="blocks per renderer and row")
    parser.add_argument("--json", default=None, help="where to write JSON (default: benchmarks/last_run.json "
                        "for a full run)")
    parser.add_argument("--no-viewer", action="store_true", help="skip the viewer drag measurements")
    parser.add_argument("--page", default=None, help="the page whose marked block gets the table (default: "
                        "docs/performance.md for a full run; '' for none)")
    parser.add_argument("--viewer-child", default=None, help=argparse.SUPPRESS)  # viewer_drag_fps's process
    parser.add_argument("--only", default="", help="run only the rows whose 'WIDTHxHEIGHT/SEGMENTS/MODEL' "
                        "contains this, e.g. 800x600/64, or 'models' for the models side by side alone "
                        "(no viewer, no JSON unless --json is given)")
    args = parser.parse_args()
    if args.viewer_child:
        print(json.dumps(_drag_rounds(*json.loads(args.viewer_child))))
        return
    if args.json is None and not args.only:
        args.json = str(Path(__file__).with_name("last_run.json"))
    if args.page is None and not args.only:
        args.page = str(bench_page.PAGE)
    rows_to_run = [r for r in ROWS if args.only in f"{r[0]}x{r[1]}/{r[2]}/{r[3]}"]
    provenance = run_provenance()
    renderer = Renderer()
    renderer.render(base_scene(64, 48, 16))  # compile (or load) the kernels before timing
    compile_parallel()  # and the passes' parallel launches (pipeline/work_queue.py), as the viewer's warm-up does
    gl = GLReference() if rows_to_run else None
    rows, distances = [], {}
    if rows_to_run:
        print(f"shadelab vs {gl.renderer_name}: {args.rounds} rounds of {args.frames}-frame blocks per renderer; "
              f"best block median (min-max of the rounds' medians)\n")
        print(f"{'frame':>10} {'segments':>8} {'model':>13} {'cover':>5} {'shadelab ms':>20} {'llvmpipe ms':>20} "
              f"{'ratio':>5} {'per round':>11} {'vs CT':>5} {'IoU':>6} {'diff':>5}")
    for width, height, segments, model, target in rows_to_run:
        row = run_row(renderer, gl, width, height, segments, model, args.frames, args.rounds, distances)
        row["target"] = target
        ct = next((r for r in rows if (r["width"], r["height"], r["segments"], r["model"])
                   == (width, height, segments, CT)), None)
        row["vs_cook_torrance"] = row["shadelab_ms"] / ct["shadelab_ms"] if ct and model != CT else None
        rows.append(row)
        rr = row["round_ratios"]
        vs = f"{row['vs_cook_torrance']:.2f}" if row["vs_cook_torrance"] else ""
        print(f"{width:>5}x{height:<4} {segments:>8} {model:>13} {row['coverage']:>5.2f} "
              f"{row['shadelab_ms']:>7.2f} ({min(row['shadelab_round_ms']):.2f}-{max(row['shadelab_round_ms']):.2f}) "
              f"{row['llvmpipe_ms']:>7.2f} ({min(row['llvmpipe_round_ms']):.2f}-{max(row['llvmpipe_round_ms']):.2f}) "
              f"{row['ratio']:>5.2f} {min(rr):.2f}-{max(rr):.2f} {vs:>5} {row['iou']:>6.4f} {row['mean_diff']:>5.3f}")
    if rows_to_run:  # numba's threads (the parallel twins), the pool (a busy machine), the caller alone
        print(f"\nthe passes' launches (pipeline/work_queue.py): {LAUNCH_COUNTS}")
    met = [r for r in rows if r["target"] is not None]
    if met:
        print(f"\nratio <= {TARGET}: {sum(r['ratio'] <= r['target'] for r in met)} of {len(met)} rows")
    result = {"machine": machine() | {"gl_renderer": gl.renderer_name if gl else None}, "method": "blocks",
              **provenance, "rows": rows, "launches": dict(LAUNCH_COUNTS)}
    if not args.only or args.only == "models":
        w, h, n = MODELS_FRAME
        result["models"] = models_side_by_side(renderer, args.frames, args.rounds, distances)
        print(f"\nmodels side by side at {w}x{h}, {n} segments ({args.rounds} rounds, one block of each "
              f"model per round): time over Cook-Torrance's, best blocks (range of the per-round ratios)")
        for m, r in result["models"].items():
            print(f"{m:>14} {r['ms']:7.2f} ms  {r['vs_cook_torrance']:.2f} "
                  f"({min(r['round_ratios']):.2f}-{max(r['round_ratios']):.2f})")
    if not args.only:
        result["startup_to_first_frame_s"] = startup_seconds()
        print(f"process start to first frame (cache warm): {result['startup_to_first_frame_s']:.2f} s")
    if not args.no_viewer and not args.only:
        result["viewer_drag"] = [viewer_drag_fps(), viewer_drag_fps(1920, 1080, 512)]
        for drag in result["viewer_drag"]:
            accuracy = f"{drag['segments']} segments" if drag["segments"] else "the default tolerance"
            shown = [r["fps"] for r in drag["rounds"]]
            full = [r["full_size_fps"] for r in drag["rounds"]]
            sizes = ["x".join(map(str, size[::-1])) for size in drag["frame_sizes"]]
            drawn = f"{sizes[0]} to {sizes[-1]}, {len(sizes)} sizes" if len(sizes) > 1 else (sizes or ["none"])[0]
            print(f"viewer at {drag['width']}x{drag['height']}, {accuracy}, while dragging ({len(shown)} drags, "
                  f"median (min-max)): {drag['fps']:.1f} ({min(shown):.1f}-{max(shown):.1f}) frames/s shown, "
                  f"{drag['full_size_fps']:.1f} ({min(full):.1f}-{max(full):.1f}) of them at full size "
                  f"(frames drawn at {drawn})")
    print("machine:", json.dumps(result["machine"]))
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2))
        print(f"wrote {args.json}")
    if args.page:
        bench_page.update_page(result, Path(args.page))
        print(f"wrote the table into {args.page}")


if __name__ == "__main__":
    main()
