"""Two versions of shadelab on the same frames, in one run, in blocks.

    .venv/bin/python benchmarks/bench_versions.py OLD_SRC [NEW_SRC] [--frames 15] [--rounds 5]

A full run (every row, the wall clock, each block's median, the library's own launch
choice) writes its table into docs/performance.md's versions table (``--page PATH`` for
another page, ``--page ''`` for none). On a busy machine: ``--clock cpu`` (CPU time),
``--launch twins`` (the new version's parallel twins whatever the load, as an idle
machine's frames run), ``--block fastest`` (each block's least disturbed frame);
``--only TEXT`` keeps the rows whose label contains TEXT.

OLD_SRC and NEW_SRC are the ``src`` folders of two checkouts (NEW_SRC defaults to this
one's), e.g. ``git worktree add /tmp/before REV`` then ``/tmp/before/src``. Each version
runs in a worker process of its own (both import only the public ``Scene`` and
``Renderer``), so both are measured in the same run on the same machine: for each row and
round, a block of ``--frames`` frames by the old version, then a block by the new one;
each side's figure is its best block's median, printed with the range of the block
medians. The blocks keep the two processes' thread pools from running at once. Beside
the wall clock, each block's CPU time a frame (the worker process, all its threads).

Each worker warms up as the viewer does: its first frames compile (or load) the kernels,
then, where the version has them, the passes' parallel launches
(``work_queue.compile_parallel``), so that the frames timed run as a lab session's do
after its background warm-up.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

WORKER = r"""
import json, sys, time
from shadelab import Renderer, Scene
try:
    from shadelab.pipeline.work_queue import compile_parallel
except ImportError:  # a version without parallel twins
    compile_parallel = lambda: 0
try:
    from shadelab.pipeline.work_queue import LAUNCH_COUNTS
except ImportError:  # a version that does not count them
    LAUNCH_COUNTS = {}
try:
    from shadelab.pipeline.work_queue import use_parallel
except ImportError:  # a version with one way to launch
    use_parallel = lambda setting: None
LAUNCH = {"auto": "auto", "twins": True, "pool": False}
r = Renderer()
def rotation(k):
    return [-60.0 + 7.0 * k, 13.0 * k, 20.0 + 5.0 * k]
for line in sys.stdin:
    job = json.loads(line)
    base = Scene.default().updated({
        "render.width": job["w"], "render.height": job["h"], "tessellation.segments": job["segments"],
        "render.shading": job["shading"], "material.model": job["model"], "render.cull": True,
        "camera.projection": "perspective", "camera.distance": 5.0, "render.mode": job["mode"],
        "render.ssaa": 1, "render.srgb": False})
    use_parallel(LAUNCH[job["launch"]])
    clock = time.process_time if job["clock"] == "cpu" else time.perf_counter
    times = []
    for k in range(job["warm"]):
        r.render(base.updated({"object.rotation": rotation(k)}))
    compile_parallel()
    cpu = time.process_time()
    counts = dict(LAUNCH_COUNTS)
    for k in range(job["warm"], job["warm"] + job["frames"]):
        scene = base.updated({"object.rotation": rotation(k)})
        start = clock()
        r.render(scene)
        times.append(1000.0 * (clock() - start))
    cpu = 1000.0 * (time.process_time() - cpu) / job["frames"]
    launched = {k: LAUNCH_COUNTS[k] - counts[k] for k in counts}
    print(json.dumps({"ms": times, "cpu_ms": cpu, "launches": launched}), flush=True)
"""

PP, SHADED = "phong", "shaded"  # per-pixel interpolation, no edges
ROWS = [  # width, height, segments, model, interpolation, mode
    (800, 600, 64, "cook_torrance", PP, SHADED), (800, 600, 512, "cook_torrance", PP, SHADED),
    (800, 600, 512, "lambert", PP, SHADED), (800, 600, 512, "phong", PP, SHADED),
    (800, 600, 512, "blinn_phong", PP, SHADED), (800, 600, 4096, "cook_torrance", PP, SHADED),
    (800, 600, 4096, "phong", PP, SHADED), (1920, 1080, 64, "cook_torrance", PP, SHADED),
    (1920, 1080, 4096, "cook_torrance", PP, SHADED),
    # Gouraud and an edged frame: the passes that were numba-parallel beside the pool's (docs/jit.md)
    (800, 600, 512, "cook_torrance", "gouraud", SHADED), (800, 600, 512, "cook_torrance", PP, "shaded_edges"),
]
PAGE = Path(__file__).resolve().parents[1] / "docs" / "performance.md"
BEGIN, END = "<!-- bench_versions.py writes from here: do not edit by hand -->", "<!-- bench_versions.py writes up to here -->"


class Worker:
    def __init__(self, src: str):
        env = dict(os.environ, PYTHONPATH=src)
        self.proc = subprocess.Popen([sys.executable, "-c", WORKER], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     text=True, env=env)

    def block(self, row, frames: int, warm: int, clock: str, launch: str = "auto") -> dict:
        """{"ms": each frame's time, "cpu_ms": the block's CPU time a frame, "launches": how the
        block's parallel passes were launched (pipeline/work_queue.py's counts; {} where the
        version does not count them)}"""
        w, h, segments, model, shading, mode = row
        self.proc.stdin.write(json.dumps({"w": w, "h": h, "segments": segments, "model": model, "shading": shading,
                                          "mode": mode, "frames": frames, "warm": warm, "clock": clock,
                                          "launch": launch}) + "\n")
        self.proc.stdin.flush()
        return json.loads(self.proc.stdout.readline())


def _label(row) -> str:
    w, h, segments, model, shading, mode = row
    extra = [x for x in (shading if shading != PP else "", mode if mode != SHADED else "") if x]
    return f"| {w}×{h} | {segments} | {model}{', ' + ', '.join(extra) if extra else ''} |"


def _version(src: str) -> str:
    """The commit of the checkout that holds ``src``, with -dirty where its tree differs."""
    def git(*a):
        return subprocess.run(["git", "-C", src, *a], capture_output=True, text=True).stdout.strip()
    commit = git("rev-parse", "--short", "HEAD") or "?"
    return commit + ("-dirty" if git("status", "--porcelain", "--untracked-files=no") else "")


def _share(launched: dict) -> str:
    """The parallel launches' share of those shared between threads (not the caller's alone)."""
    shared = launched.get("parallel", 0) + launched.get("pool", 0)
    return f"{100.0 * launched['parallel'] / shared:.0f}%" if shared else "-"


def _cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def update_page(page: Path, text: str) -> None:
    from shadelab.files import write_atomic

    old = page.read_text(encoding="utf-8")
    if BEGIN not in old or END not in old:
        raise SystemExit(f"{page}: no {BEGIN!r} ... {END!r} block to write the table into")
    head, rest = old.split(BEGIN, 1)
    tail = rest.split(END, 1)[1]
    write_atomic(page, (head + BEGIN + "\n" + text + END + tail).encode("utf-8"))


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
    parser.add_argument("--only", action="append", metavar="TEXT",
                        help="only the rows whose label (as the table prints it) contains TEXT, e.g. gouraud, "
                        "'| 512 |' or 'cook_torrance |'; repeatable (any of them)")
    parser.add_argument("--launch", choices=("auto", "twins", "pool"), default="auto",
                        help="how the versions that have both launch their parallel passes (work_queue.use_parallel): "
                        "auto (the default, the library's own choice: the pool while the machine is busy), twins "
                        "(numba's threads whatever the load: what an idle machine's frames run, to compare them on "
                        "a busy one with --clock cpu), pool")
    parser.add_argument("--block", choices=("median", "fastest"), default="median",
                        help="a block's figure: its median frame (the default, the table's), or its fastest frame "
                        "(on a busy machine, the frame the other processes disturbed least: with --clock cpu it "
                        "resolves a few percent where the medians swing by tens)")
    parser.add_argument("--json", help="write the figures here")
    parser.add_argument("--page", default=None, help="the page whose marked block gets the table (default: "
                        "docs/performance.md for a run of every row with the wall clock; '' for none)")
    args = parser.parse_args()
    if args.page is None:
        every_row = not (args.segments or args.only)
        table_setting = args.clock == "wall" and args.launch == "auto" and args.block == "median"
        args.page = str(PAGE) if every_row and table_setting else ""
    workers = {"old": Worker(args.old_src), "new": Worker(args.new_src)}
    load = os.getloadavg()[0]
    threads = os.environ.get("NUMBA_NUM_THREADS", "numba's default")
    started = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    machine = f"{_cpu_name()}, {os.cpu_count()} cores"
    setting = (f"{args.clock} clock, {args.block} frame of a block, launch {args.launch}, NUMBA_NUM_THREADS={threads}, "
               f"OMP_WAIT_POLICY={os.environ.get('OMP_WAIT_POLICY', 'unset')}")
    print(f"{machine}, load {load:.2f} at start; {setting}")
    header = ["| frame | segments | model | old ms | new ms | new / old (per round) | CPU ms a frame, old / new "
              "| new's shared launches by numba's threads |", "|---|---|---|---|---|---|---|---|"]
    print("\n".join(header))
    lines, results = [], []
    rows = [r for r in ROWS if (not args.segments or r[2] in args.segments)
            and (not args.only or any(text in _label(r) for text in args.only))]
    for row in rows:
        for worker in workers.values():  # compile (first row) and settle the caches
            worker.block(row, 3, 2, args.clock, args.launch)
        medians = {"old": [], "new": []}
        cpu = {"old": [], "new": []}
        launched = {}
        for _ in range(args.rounds):
            for name, worker in workers.items():
                block = worker.block(row, args.frames, 2, args.clock, args.launch)
                medians[name].append((min if args.block == "fastest" else statistics.median)(block["ms"]))
                cpu[name].append(block["cpu_ms"])
                if name == "new":
                    for k, v in block.get("launches", {}).items():
                        launched[k] = launched.get(k, 0) + v
        old, new = min(medians["old"]), min(medians["new"])
        per_round = [n / o for n, o in zip(medians["new"], medians["old"])]
        line = (f"{_label(row)} {old:.2f} ({old:.2f}–{max(medians['old']):.2f}) | "
                f"{new:.2f} ({new:.2f}–{max(medians['new']):.2f}) | {new / old:.2f} "
                f"({min(per_round):.2f}–{max(per_round):.2f}) | {min(cpu['old']):.2f} / {min(cpu['new']):.2f} | "
                f"{_share(launched)} |")
        print(line, flush=True)
        lines.append(line)
        results.append({"row": row, "old_medians": medians["old"], "new_medians": medians["new"],
                        "old_cpu_ms": cpu["old"], "new_cpu_ms": cpu["new"], "new_launches": launched})
    load_end = os.getloadavg()[0]
    print(f"load {load_end:.2f} at the end")
    if args.json:
        Path(args.json).write_text(json.dumps({"load_start": load, "load_end": load_end, "clock": args.clock,
                                               "rows": results}, indent=1))
    for worker in workers.values():
        worker.proc.stdin.close()
        worker.proc.wait()
    if args.page:
        ratios = [min(r["new_medians"]) / min(r["old_medians"]) for r in results]
        text = (f"Run: {started}, old {_version(args.old_src)} against new {_version(args.new_src)}; "
                f"{args.rounds} rounds of {args.frames}-frame blocks; load average {load:.2f} at the start, "
                f"{load_end:.2f} at the end.\nMachine: {machine}; Python {platform.python_version()}; {setting}.\n\n"
                "Each side's figure is its best block's median, in brackets the range of the rounds' medians; "
                "new / old of the best blocks, in brackets the range of the per-round ratios; the CPU column is "
                "each side's least CPU time a frame over its blocks (the process, all threads); the last, how many "
                "of the new version's launches shared between threads were numba's (the parallel twins) rather "
                "than the pool's (a busy machine takes the pool, docs/jit.md).\n\n"
                + "\n".join(header + lines) + "\n\n"
                f"New / old at most 1.00 in {sum(r <= 1.0 for r in ratios)} of {len(ratios)} rows "
                f"(the largest {max(ratios):.2f}).\n")
        update_page(Path(args.page), text)
        print(f"wrote the table into {args.page}")


if __name__ == "__main__":
    main()
