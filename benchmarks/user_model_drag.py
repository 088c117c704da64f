"""A model file draws as fast as the built-in model of the same formula (issue #34): Blinn-Phong
written as a file (examples/blinn_phong_model.py) against the built-in Blinn-Phong, during
a drag (the body turning a little each frame), side by side in one process.

    PYTHONPATH=src .venv/bin/python benchmarks/user_model_drag.py [--rounds 5] [--frames 20] \
        [--size 1600x1000] [--out docs/user-models.md]

Each round draws, for each interpolation (per pixel, Gouraud, flat), a block of
``--frames`` frames with the built-in model, then a block with the file (the order swaps
every round, so that a drift of the machine's load favours neither), each frame turned
by 1 degree, through the library's Renderer (the viewer's own frame path, without Qt).
Before the rounds, each renderer draws its frames once (numba compiles or loads its
kernels: not timed). Each round also times the per-pixel pass's float32 row kernel
alone (the C entry point the pass calls), on the same 65,536 samples for both, and beside
them the built-in Lambert's and that of the file with S taken of n.l (no half vector):
where a sample's time goes. The table gives each one's median frame time over the rounds'
blocks (the block's mean per frame) and the file's against the built-in's; the target is
within 10%. It names the machine and its load (1-minute load average before and after),
writes its one table into ``--out`` between the markers, and prints it.
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

from machine_line import machine_line, write_between

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
MODEL = ROOT / "examples" / "blinn_phong_model.py"
BEGIN, END = "<!-- user_model_drag: begin (benchmarks/user_model_drag.py writes this) -->", \
    "<!-- user_model_drag: end -->"
B = 51.2  # the default gold preset's Blinn-Phong exponent: both draw with it
INTERPOLATIONS = ("phong", "gouraud", "flat")
WHO = ("built-in blinn_phong", "model file")
# Row kernels timed beside the two, to show where a sample's time goes: the built-in
# Lambert (the loop with no specular term: directions and colour only) and the file with
# its S taken of n.l instead of n.h (the same power, no half vector).
EXTRA_ROWS = ("built-in lambert", "model file, S of n.l (no half vector)")




def _block(renderer, scene, frames: int, start: float) -> tuple[float, float]:
    """(wall, CPU) mean seconds a frame over ``frames`` frames of a drag from ``start``
    degrees. CPU time (every thread of the process) is the fairer figure on a machine
    that other work shares: it does not count the time others had the cores."""
    rotation = scene["object.rotation"]
    t0, c0 = time.perf_counter(), time.process_time()
    for k in range(frames):
        turned = scene.updated({"object.rotation": (rotation[0], rotation[1], start + k)})
        renderer.render(turned)
    return (time.perf_counter() - t0) / frames, (time.process_time() - c0) / frames


_ROWS = None


def _row_kernel_block(shader, samples, reps: int) -> float:
    """CPU seconds a sample of the shader's float32 lit entry point alone (what the
    per-pixel pass calls per row), over ``reps`` passes over ``samples``."""
    global _ROWS
    if _ROWS is None:
        from numba import njit
        from shadelab.shading.shader import call_rows

        @njit(nogil=True)
        def rows(entry, params, n, p, out, reps):
            for _ in range(reps):
                call_rows(entry, params, n.shape[1], n, p, out)
        _ROWS = rows
    n, p = samples
    out = np.empty_like(n)
    params = shader.single_params(shader.eye, 1.0)
    _ROWS(shader.lit_entry, params, n, p, out, 1)
    c0 = time.process_time()
    _ROWS(shader.lit_entry, params, n, p, out, reps)
    return (time.process_time() - c0) / (reps * n.shape[1])


def _samples(count: int):
    """Unit normals over the hemisphere facing +z and points near the origin (float32,
    (3, count)): the light and the eye of the default scene see most of them lit."""
    rng = np.random.default_rng(1)
    n = rng.normal(size=(3, count))
    n[2] = np.abs(n[2])
    n /= np.linalg.norm(n, axis=0)
    p = rng.uniform(-0.5, 0.5, size=(3, count))
    return np.ascontiguousarray(n, np.float32), np.ascontiguousarray(p, np.float32)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--frames", type=int, default=20)
    parser.add_argument("--size", default="1600x1000", help="WIDTHxHEIGHT (the viewer's viewport in viewer_drag.py)")
    parser.add_argument("--out", default=str(ROOT / "docs" / "user-models.md"))
    args = parser.parse_args(argv)
    width, height = (int(v) for v in args.size.split("x"))

    from shadelab.pipeline.renderer import Renderer
    from shadelab.scene import Scene

    base = Scene.default().updated({"render.width": width, "render.height": height})
    scenes = {}
    for interpolation in INTERPOLATIONS:
        s = base.updated({"render.shading": interpolation})
        scenes[interpolation, "built-in blinn_phong"] = s.updated({"material.model": "blinn_phong"})
        scenes[interpolation, "model file"] = s.updated({"material.model": "user", "material.user_model": str(MODEL),
                                                        "material.user.b": B})
    import tempfile

    folder = tempfile.TemporaryDirectory(prefix="shadelab-bench-")
    of_nl = Path(folder.name) / "blinn_phong_of_nl.py"
    of_nl.write_text(MODEL.read_text().replace("max(n_dot_h, 0.0)", "max(n_dot_l, 0.0)"))
    extra = {EXTRA_ROWS[0]: base.updated({"material.model": "lambert"}),
             EXTRA_ROWS[1]: base.updated({"material.model": "user", "material.user_model": str(of_nl),
                                          "material.user.b": B})}
    renderer = Renderer()
    for scene in list(scenes.values()) + list(extra.values()):  # compile or load every kernel: not timed
        renderer.render(scene)
    shaders = {who: renderer.frame_for(scenes["phong", who]).shader for who in WHO}
    shaders.update({who: renderer.frame_for(scene).shader for who, scene in extra.items()})
    samples = _samples(1 << 16)
    load_before = os.getloadavg()[0]
    times: dict = {key: [] for key in scenes}
    rows: dict = {who: [] for who in WHO + EXTRA_ROWS}
    for r in range(args.rounds):
        order = list(WHO) if r % 2 == 0 else list(reversed(WHO))
        for interpolation in INTERPOLATIONS:
            for who in order:
                times[interpolation, who].append(_block(renderer, scenes[interpolation, who], args.frames, 20.0 + r))
        for who in order + (list(EXTRA_ROWS) if r % 2 == 0 else list(reversed(EXTRA_ROWS))):
            rows[who].append(_row_kernel_block(shaders[who], samples, 30))
        print(f"round {r + 1}/{args.rounds} done", file=sys.stderr)
    load_after = os.getloadavg()[0]

    lines = [BEGIN, "",
             f"Measured {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} on {machine_line()}; 1-minute load "
             f"average {load_before:.1f} before, {load_after:.1f} after "
             f"({'busy: other work shared the CPUs' if max(load_before, load_after) > 0.5 * (os.cpu_count() or 1) else 'idle'}). "
             f"{width} x {height}, the default scene turning 1 degree a frame, {args.rounds} rounds x "
             f"{args.frames} frames a block per renderer (built-in and file alternating first).", "",
             "Frame times: the medians over the rounds' blocks, wall and CPU time (all threads); the ratio is "
             "the median of the rounds' ratios of CPU time, with their range.", "",
             "| interpolation | built-in, ms/frame wall / CPU | model file, ms/frame wall / CPU | file / built-in "
             "(CPU) | rounds' ratios (min-max) |",
             "|---|---:|---:|---:|---:|"]
    for interpolation in INTERPOLATIONS:
        a, b = times[interpolation, WHO[0]], times[interpolation, WHO[1]]
        ratios = [y[1] / x[1] for x, y in zip(a, b)]
        lines.append(f"| {interpolation} | {1e3 * statistics.median(x[0] for x in a):.1f} / "
                     f"{1e3 * statistics.median(x[1] for x in a):.1f} | {1e3 * statistics.median(y[0] for y in b):.1f} / "
                     f"{1e3 * statistics.median(y[1] for y in b):.1f} | {statistics.median(ratios):.3f} | "
                     f"{min(ratios):.3f}-{max(ratios):.3f} |")
    lines += ["", "The per-pixel pass's lit row kernel alone (the float32 C entry point, 65,536 samples a row, "
              "30 passes a block; CPU time), beside two kernels that say where a sample's time goes: the built-in "
              "Lambert (no specular term: the directions and the colour only) and the file with S taken of n.l "
              "(the same power, no half vector):", "",
              "| row kernel | ns/sample | against the built-in Blinn-Phong | rounds' ratios (min-max) |",
              "|---|---:|---:|---:|"]
    for who in WHO + EXTRA_ROWS:
        ratios = [y / x for x, y in zip(rows[WHO[0]], rows[who])]
        lines.append(f"| {who} | {1e9 * statistics.median(rows[who]):.2f} | {statistics.median(ratios):.3f} | "
                     f"{min(ratios):.3f}-{max(ratios):.3f} |")
    lines += ["", END]
    table = "\n".join(lines)
    print(table)
    write_between(Path(args.out), BEGIN, END, table)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
