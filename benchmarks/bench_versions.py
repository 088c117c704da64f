"""Two versions of shadelab on the same frames, in one run, in blocks.

    .venv/bin/python benchmarks/bench_versions.py OLD_SRC [NEW_SRC] [--frames 15] [--rounds 5]

OLD_SRC and NEW_SRC are the ``src`` folders of two checkouts (NEW_SRC defaults to this
one's), e.g. ``git worktree add /tmp/before REV`` then ``/tmp/before/src``. Each version
runs in a worker process of its own (both import only the public ``Scene`` and
``Renderer``), so both are measured in the same run on the same machine: for each row and
round, a block of ``--frames`` frames by the old version, then a block by the new one;
each side's figure is its best block's median, printed with the range of the block
medians. The blocks keep the two processes' thread pools from running at once.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
from pathlib import Path

WORKER = r"""
import json, sys, time
from shadelab import Renderer, Scene
r = Renderer()
def rotation(k):
    return [-60.0 + 7.0 * k, 13.0 * k, 20.0 + 5.0 * k]
for line in sys.stdin:
    job = json.loads(line)
    base = Scene.default().updated({
        "render.width": job["w"], "render.height": job["h"], "tessellation.segments": job["segments"],
        "render.shading": "phong", "material.model": job["model"], "render.cull": True,
        "camera.projection": "perspective", "camera.distance": 5.0, "render.mode": "shaded",
        "render.ssaa": 1, "render.srgb": False})
    clock = time.process_time if job["clock"] == "cpu" else time.perf_counter
    times = []
    for k in range(job["warm"] + job["frames"]):
        scene = base.updated({"object.rotation": rotation(k)})
        start = clock()
        r.render(scene)
        times.append(1000.0 * (clock() - start))
    print(json.dumps(times[job["warm"]:]), flush=True)
"""

ROWS = [  # width, height, segments, model
    (800, 600, 64, "cook_torrance"), (800, 600, 512, "cook_torrance"), (800, 600, 512, "lambert"),
    (800, 600, 512, "phong"), (800, 600, 512, "blinn_phong"), (800, 600, 4096, "cook_torrance"),
    (800, 600, 4096, "phong"), (1920, 1080, 64, "cook_torrance"), (1920, 1080, 4096, "cook_torrance"),
]


class Worker:
    def __init__(self, src: str):
        env = dict(os.environ, PYTHONPATH=src)
        self.proc = subprocess.Popen([sys.executable, "-c", WORKER], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     text=True, env=env)

    def block(self, row, frames: int, warm: int, clock: str) -> list[float]:
        w, h, segments, model = row
        self.proc.stdin.write(json.dumps({"w": w, "h": h, "segments": segments, "model": model,
                                          "frames": frames, "warm": warm, "clock": clock}) + "\n")
        self.proc.stdin.flush()
        return json.loads(self.proc.stdout.readline())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("old_src")
    parser.add_argument("new_src", nargs="?", default=str(Path(__file__).resolve().parents[1] / "src"))
    parser.add_argument("--frames", type=int, default=15)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--segments", type=int, action="append", help="only the rows with these segments")
    parser.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                        help="wall: each frame's wall-clock time (the default; on an idle machine); cpu: the "
                        "worker process's CPU time per frame, all threads together, which other processes on a "
                        "busy machine disturb far less (best with NUMBA_NUM_THREADS=1 OMP_WAIT_POLICY=PASSIVE, so "
                        "that no thread spins while it waits)")
    parser.add_argument("--json", help="write the figures here")
    args = parser.parse_args()
    workers = {"old": Worker(args.old_src), "new": Worker(args.new_src)}
    load = os.getloadavg()[0]
    threads = os.environ.get("NUMBA_NUM_THREADS", "numba's default")
    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, load {load:.2f} at start; "
          f"{args.clock} clock, NUMBA_NUM_THREADS={threads}, OMP_WAIT_POLICY={os.environ.get('OMP_WAIT_POLICY', 'unset')}")
    print("| frame | segments | model | old ms | new ms | new / old (per round) |")
    print("|---|---|---|---|---|---|")
    results = []
    for row in [r for r in ROWS if not args.segments or r[2] in args.segments]:
        for worker in workers.values():  # compile (first row) and settle the caches
            worker.block(row, 3, 2, args.clock)
        medians = {"old": [], "new": []}
        for _ in range(args.rounds):
            for name, worker in workers.items():
                medians[name].append(statistics.median(worker.block(row, args.frames, 2, args.clock)))
        old, new = min(medians["old"]), min(medians["new"])
        per_round = [n / o for n, o in zip(medians["new"], medians["old"])]
        print(f"| {row[0]}×{row[1]} | {row[2]} | {row[3]} | {old:.2f} ({old:.2f}–{max(medians['old']):.2f}) | "
              f"{new:.2f} ({new:.2f}–{max(medians['new']):.2f}) | {new / old:.2f} "
              f"({min(per_round):.2f}–{max(per_round):.2f}) |", flush=True)
        results.append({"row": row, "old_medians": medians["old"], "new_medians": medians["new"]})
    print(f"load {os.getloadavg()[0]:.2f} at the end")
    if args.json:
        Path(args.json).write_text(json.dumps({"load_start": load, "load_end": os.getloadavg()[0], "clock": args.clock,
                                               "rows": results}, indent=1))
    for worker in workers.values():
        worker.proc.stdin.close()
        worker.proc.wait()


if __name__ == "__main__":
    main()
