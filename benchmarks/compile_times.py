"""What the first-ever render costs in kernel compilation, kernel by kernel.

    NUMBA_CACHE_DIR=$(mktemp -d) .venv/bin/python benchmarks/compile_times.py [--set key=value ...]

Renders the default scene (with any --set overrides) once with an empty kernel cache and
prints the wall time of that first render and numba's own compile events per function
(inclusive: a kernel's time holds the callees compiled for it), longest first. Then
renders it once more in the same process (kernels loaded: the run-time cost).

    --then KEY=VALUE ...   after that, the cost of a scene change in the same process: the
                           image and then its float buffers with these changes (a new
                           kernel key, say), each timed, first change first."""
from __future__ import annotations

import argparse
import os
import sys
import time


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--top", type=int, default=15)
    parser.add_argument("--then", action="append", default=[], metavar="KEY=VALUE")
    args = parser.parse_args()
    if not os.environ.get("NUMBA_CACHE_DIR"):
        sys.exit("compile_times: set NUMBA_CACHE_DIR to an empty folder, or nothing is measured")
    from numba.core import event

    from shadelab import Renderer, Scene
    from shadelab.scene import apply_assignments

    scene = apply_assignments(Scene.default(), args.set)
    recorder = event.RecordingListener()
    event.register("numba:compile", recorder)
    t = time.perf_counter()
    Renderer().render(scene)
    first = time.perf_counter() - t
    event.unregister("numba:compile", recorder)
    starts, spans = {}, {}
    for ts, ev in recorder.buffer:
        name = ev.data["dispatcher"].py_func.__qualname__
        key = (name, str(ev.data["args"]))
        if ev.is_start:
            starts[key] = ts
        elif key in starts:
            spans[key] = spans.get(key, 0.0) + ts - starts.pop(key)
    t = time.perf_counter()
    Renderer().render(scene)
    again = time.perf_counter() - t
    print(f"first render, empty cache: {first:.2f} s; again in the same process: {1000 * again:.1f} ms")
    print(f"{len(spans)} compilations; the longest (inclusive of callees):")
    for (name, sig), s in sorted(spans.items(), key=lambda kv: -kv[1])[:args.top]:
        print(f"  {s:7.2f} s  {name}{'' if len(sig) < 90 else ''} {sig[:90]}")
    if args.then:
        renderer = Renderer()
        renderer.render_buffers(scene)  # the buffers' own kernels, for the first scene
        changed = apply_assignments(scene, args.then)
        t = time.perf_counter()
        renderer.render(changed)
        image = time.perf_counter() - t
        t = time.perf_counter()
        renderer.render_buffers(changed)
        print(f"then {' '.join(args.then)}: the image {image:.2f} s, its float buffers {time.perf_counter() - t:.2f} s")


if __name__ == "__main__":
    main()
