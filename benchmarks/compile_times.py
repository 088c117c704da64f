"""What the first-ever render costs in kernel compilation, kernel by kernel.

    NUMBA_CACHE_DIR=$(mktemp -d) .venv/bin/python benchmarks/compile_times.py [--viewer] [--set key=value ...]

Renders the default scene (with any --set overrides) once with an empty kernel cache and
prints, per compiled function (numba's compile events, and the C entry points, which fire
none), its CPU seconds in the compiling thread: inclusive (with the callees compiled for
it) and exclusive; the top-level ones are what the frame waits for, one after another.
CPU seconds, not wall-clock: on the shared, loaded VM they move far less. Then renders it
once more in the same process (kernels loaded: the run-time cost).

    --viewer               the viewer's first frame instead: 1 x 1 samples, no light marker,
                           a tiny frame then a full-size one (render_worker.py's first start)
    --then KEY=VALUE ...   after that, the cost of a scene change in the same process: the
                           image and then its float buffers with these changes (a new
                           kernel key, say), each timed, first change first."""
from __future__ import annotations

import argparse
import os
import sys
import threading
import time


class _Recorder:
    """Every compile's CPU seconds in its thread, inclusive and exclusive of the compiles
    nested in it (a kernel's callees), and its depth."""

    def __init__(self):
        self.records: list[dict] = []
        self._stacks: dict = {}

    def push(self, name: str, signature: str) -> None:
        self._stacks.setdefault(threading.get_ident(), []).append([name, signature, time.thread_time(), 0.0])

    def pop(self) -> None:
        stack = self._stacks[threading.get_ident()]
        name, signature, t0, nested = stack.pop()
        cpu = time.thread_time() - t0
        if stack:
            stack[-1][3] += cpu
        self.records.append({"name": name, "signature": signature, "cpu": cpu, "own": cpu - nested,
                             "depth": len(stack)})

    def install(self):
        from numba.core import event
        from numba.core.ccallback import CFunc

        recorder = self

        class Listener(event.Listener):
            def on_start(self, ev):
                recorder.push(ev.data["dispatcher"].py_func.__qualname__, str(ev.data.get("args", ())))

            def on_end(self, ev):
                recorder.pop()

        event.register("numba:compile", Listener())
        compile_cfunc = CFunc.compile

        def compile_timed(cfunc):
            recorder.push("cfunc " + cfunc.__qualname__, "")
            try:
                return compile_cfunc(cfunc)
            finally:
                recorder.pop()

        CFunc.compile = compile_timed


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--top", type=int, default=15)
    parser.add_argument("--viewer", action="store_true")
    parser.add_argument("--then", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--all", action="store_true", help="every compilation, callees indented under their caller")
    args = parser.parse_args()
    if not os.environ.get("NUMBA_CACHE_DIR"):
        sys.exit("compile_times: set NUMBA_CACHE_DIR to an empty folder, or nothing is measured")
    recorder = _Recorder()
    recorder.install()
    from shadelab import Renderer, Scene
    from shadelab.scene import apply_assignments

    scene = apply_assignments(Scene.default(), args.set)
    renderer = Renderer()
    cpu, t = time.process_time(), time.perf_counter()
    if args.viewer:
        one = scene.updated({"render.ssaa": 1})
        renderer.render(one, 8, 6)
        renderer.render(one, 800, 600)
    else:
        renderer.render(scene)
    first, cpu = time.perf_counter() - t, time.process_time() - cpu
    records = list(recorder.records)
    t = time.perf_counter()
    renderer.render(scene, 800, 600) if args.viewer else renderer.render(scene)
    again = time.perf_counter() - t
    top = [r for r in records if r["depth"] == 0]
    print(f"first render, empty cache: {first:.2f} s, {cpu:.2f} CPU s; again in the same process: "
          f"{1000 * again:.1f} ms (load average {os.getloadavg()[0]:.1f})")
    print(f"{len(records)} compilations, {len(top)} top-level ones, {sum(r['cpu'] for r in top):.2f} CPU s in all:")
    for r in sorted(top, key=lambda r: -r["cpu"])[:args.top]:
        print(f"  {r['cpu']:7.2f} CPU s ({r['own']:5.2f} own)  {r['name']}")
    if args.all:
        print("every compilation, in the order finished (callees before their caller, indented):")
        for r in records:
            print(f"  {r['cpu']:7.2f} ({r['own']:5.2f} own)  {'  ' * r['depth']}{r['name']}")
    twice = {}
    for r in records:
        if not r["name"].startswith(("ol_", "impl", "array_", "_ol_")):
            twice.setdefault(r["name"], set()).add(r["signature"])
    for name, signatures in twice.items():
        if len(signatures) > 1:
            print(f"  compiled for {len(signatures)} signatures: {name}")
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
