"""shadelab against Mesa's llvmpipe on the same frames, side by side in one process.

    .venv/bin/python benchmarks/bench_llvmpipe.py [--frames 30] [--json benchmarks/last_run.json]

For each row: per-pixel ("phong") shading, Cook-Torrance, culling on, perspective, the
body filling about 40% of the frame, its rotation changing every frame. shadelab's time
is one ``Renderer.render(scene)`` (vertex stage to uint8 image); llvmpipe's is the draw
plus the read-back into NumPy. Both run in turn, frame by frame, after a warm-up; the
medians are compared. The last frame of each row is also compared pixel by pixel.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from gl_reference import GLReference, as_drawn  # noqa: E402

from shadelab import Renderer, Scene  # noqa: E402
from shadelab.pipeline.renderer import vertex_normals  # noqa: E402

ROWS = [  # width, height, segments, ratio at most
    (800, 600, 64, 1.0),
    (800, 600, 512, 0.6),
    (800, 600, 4096, 0.45),
    (1920, 1080, 64, 1.2),
    (1920, 1080, 4096, 0.6),
]
TARGET_COVERAGE = 0.40
WARM_UP = 5


def rotation(k: int):
    return [-60.0 + 7.0 * k, 13.0 * k, 20.0 + 5.0 * k]


def base_scene(width, height, segments, distance=5.0):
    return Scene.default().updated({
        "render.width": width, "render.height": height, "tessellation.segments": segments,
        "render.shading": "phong", "material.model": "cook_torrance", "render.cull": True,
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


def run_row(renderer, gl, width, height, segments, frames):
    distance = fit_distance(renderer, width, height, segments)
    scene = base_scene(width, height, segments, distance)
    ours, theirs, coverage = [], [], []
    mesh = renderer.mesh_for(scene).mesh
    drawn = as_drawn(mesh, vertex_normals(mesh, scene))
    for k in range(WARM_UP + frames):
        s = scene.updated({"object.rotation": rotation(k)})
        t = time.perf_counter()
        image = renderer.render(s)
        ours.append(time.perf_counter() - t)
        coverage.append((renderer.framebuffer.vis_tri >= 0).mean())
        gl.set_frame(renderer.frame, drawn)  # uniforms only; the mesh was uploaded once
        t = time.perf_counter()
        reference = gl.draw(s["render.background"])
        theirs.append(time.perf_counter() - t)
    ms_ours = 1000 * float(np.median(ours[WARM_UP:]))
    ms_gl = 1000 * float(np.median(theirs[WARM_UP:]))
    return {"width": width, "height": height, "segments": segments, "triangles": len(mesh.triangles),
            "camera_distance": distance, "coverage": float(np.mean(coverage)), "frames": frames,
            "shadelab_ms": ms_ours, "llvmpipe_ms": ms_gl, "ratio": ms_ours / ms_gl,
            **compare(image, reference, s["render.background"])}


def startup_seconds(repeats=3) -> float:
    """Process start to the first 800 x 600 frame, kernel cache warm (best of a few)."""
    code = "from shadelab import Renderer, Scene; Renderer().render(Scene.default())"
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        subprocess.run([sys.executable, "-c", code], check=True)
        best = min(best, time.perf_counter() - t)
    return best


def viewer_drag_fps(seconds=3.0) -> dict:
    """Frames per second the viewer shows at 800 x 600 while a drag sends 120 mouse moves a
    second, from a timer in Qt's own event loop (so the GUI thread idles between events,
    as it does under a person's hand)."""
    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    from PySide6.QtCore import QEvent, QEventLoop, QPointF, Qt, QTimer
    from PySide6.QtGui import QMouseEvent
    from PySide6.QtWidgets import QApplication

    from shadelab.viewer.window import MainWindow

    app = QApplication.instance() or QApplication([])
    window = MainWindow(Scene.default())
    window.show()
    window.viewport.setFixedSize(800, 600)
    window.render_now()
    window.render_now()  # the first frame also loads the kernels
    vp = window.viewport
    shown = []
    window.worker.finished.connect(lambda r: shown.append((time.perf_counter(),
                                                           r.image.shape[:2] if r.image is not None else None)))

    def send(kind, x, buttons):
        p = QPointF(x, 300)
        QApplication.sendEvent(vp, QMouseEvent(kind, p, p, Qt.LeftButton if kind != QEvent.MouseMove else Qt.NoButton,
                                               buttons, Qt.NoModifier))

    send(QEvent.MouseButtonPress, 200, Qt.LeftButton)
    moves = iter(range(10 ** 9))
    timer = QTimer()
    timer.setTimerType(Qt.PreciseTimer)
    timer.timeout.connect(lambda: send(QEvent.MouseMove, 200 + next(moves) % 400, Qt.LeftButton))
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
    return {"fps": len(during) / seconds, "frame_sizes": [list(s) for s in sizes]}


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


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--frames", type=int, default=60, help="timed frames per row (at least 20)")
    parser.add_argument("--json", default=str(Path(__file__).with_name("last_run.json")), help="where to write JSON")
    parser.add_argument("--no-viewer", action="store_true", help="skip the viewer drag measurement")
    args = parser.parse_args()
    renderer = Renderer()
    renderer.render(base_scene(64, 48, 16))  # compile (or load) the kernels before timing
    gl = GLReference()
    rows = []
    print(f"shadelab vs {gl.renderer_name}, median of {args.frames} frames after {WARM_UP} warm-up\n")
    print(f"{'frame':>10} {'segments':>8} {'triangles':>9} {'cover':>6} {'shadelab ms':>12} {'llvmpipe ms':>12} "
          f"{'ratio':>6} {'target':>6} {'IoU':>7} {'mean diff':>9}")
    for width, height, segments, target in ROWS:
        row = run_row(renderer, gl, width, height, segments, args.frames)
        row["target"] = target
        row["met"] = row["ratio"] <= target
        rows.append(row)
        print(f"{width:>5}x{height:<4} {segments:>8} {row['triangles']:>9} {row['coverage']:>6.2f} "
              f"{row['shadelab_ms']:>12.2f} {row['llvmpipe_ms']:>12.2f} {row['ratio']:>6.2f} {target:>6.2f} "
              f"{row['iou']:>7.4f} {row['mean_diff']:>9.3f}{'' if row['met'] else '  MISSED'}")
    result = {"machine": machine() | {"gl_renderer": gl.renderer_name}, "rows": rows,
              "startup_to_first_frame_s": startup_seconds()}
    print(f"\nprocess start to first frame (cache warm): {result['startup_to_first_frame_s']:.2f} s")
    if not args.no_viewer:
        result["viewer_drag"] = viewer_drag_fps()
        print(f"viewer at 800x600 while dragging: {result['viewer_drag']['fps']:.1f} frames/s shown "
              f"(frame sizes {result['viewer_drag']['frame_sizes']})")
    print("machine:", json.dumps(result["machine"]))
    Path(args.json).write_text(json.dumps(result, indent=2))
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
