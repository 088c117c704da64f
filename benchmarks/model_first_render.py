"""What a student waits for the first time a new model file is drawn: the CPU seconds of a
`shadelab render` of a model file whose text no process has compiled (an empty model cache,
SHADELAB_MODEL_CACHE_DIR), the built-in kernels' cache warm, against another source tree
(a checkout of an older commit), side by side.

    PYTHONPATH=src .venv/bin/python benchmarks/model_first_render.py --base /path/to/old/src \
        [--rounds 3] [--shadings phong,flat] [--out docs/user-models.md]

Each round runs, for each shading, one command with each tree (the order swapped every
round, so that a drift of the machine's load favours neither), each in a fresh process
and a fresh model cache on a new copy of examples/blinn_phong_model.py (a comment with a
unique number appended: a text never compiled before). The figure is the child's CPU time
(user + system, all its threads, from wait4), not its wall time. Before the rounds each
tree renders once (its built-in kernels' cache filled: not timed). The table names the
machine and its load, is written into ``--out`` between the markers, and printed.
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from machine_line import machine_line, write_between

ROOT = Path(__file__).resolve().parents[1]
MODEL = ROOT / "examples" / "blinn_phong_model.py"
BEGIN, END = "<!-- model_first_render: begin (benchmarks/model_first_render.py writes this) -->", \
    "<!-- model_first_render: end -->"
_COUNTER = [0]




def first_render(src: str, shading: str) -> float:
    """CPU seconds of one `shadelab render` (src's tree) of a never-compiled model text."""
    _COUNTER[0] += 1
    with tempfile.TemporaryDirectory(prefix="model_first_render_") as folder:
        folder = Path(folder)
        (folder / "mine.py").write_text(MODEL.read_text() + f"\n# {os.getpid()} {time.time_ns()} {_COUNTER[0]}\n")
        env = dict(os.environ, PYTHONPATH=src, SHADELAB_MODEL_CACHE_DIR=str(folder / "cache"))
        child = subprocess.Popen([sys.executable, "-c", "from shadelab.cli import main; raise SystemExit(main())",
                                  "render", "--set", "material.model=user", "--set", "material.user_model=mine.py",
                                  "--set", f"render.shading={shading}", "-o", str(folder / "out.png")],
                                 cwd=folder, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        stderr = child.stderr.read()
        _, status, usage = os.wait4(child.pid, 0)
        child.returncode = os.waitstatus_to_exitcode(status)
        if child.returncode != 0 or not (folder / "out.png").exists():
            raise SystemExit(f"render with {src} failed ({child.returncode}): {stderr.decode()[-2000:]}")
        return usage.ru_utime + usage.ru_stime


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", required=True, help="the src folder of the tree to compare against")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--shadings", default="phong,flat")
    parser.add_argument("--base-label", default="base")
    parser.add_argument("--out", default=str(ROOT / "docs" / "user-models.md"))
    args = parser.parse_args(argv)
    trees = {args.base_label: str(Path(args.base).resolve()), "this tree": str(ROOT / "src")}
    shadings = args.shadings.split(",")
    load_before = os.getloadavg()[0]
    for src in trees.values():  # the built-in kernels' caches filled (not timed)
        first_render(src, shadings[0])
    times = {(who, s): [] for who in trees for s in shadings}
    for r in range(args.rounds):
        order = list(trees) if r % 2 == 0 else list(trees)[::-1]
        for shading in shadings:
            for who in order:
                times[who, shading].append(first_render(trees[who], shading))
                print(f"round {r + 1} {shading:8s} {who:10s} {times[who, shading][-1]:6.2f} CPU-s", flush=True)
    load_after = os.getloadavg()[0]
    base, mine = trees
    lines = [BEGIN, "",
             f"Measured {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} on {machine_line()}; 1-minute load "
             f"average {load_before:.1f} before, {load_after:.1f} after"
             + (" (busy: other work shared the CPUs)" if max(load_before, load_after) > 0.5 * (os.cpu_count() or 1)
                else "") + f". {args.rounds} rounds, the two trees alternating first.",
             "",
             f"| shading | {base}, CPU-s (median; runs) | {mine}, CPU-s (median; runs) | {mine} / {base} |",
             "|---|---:|---:|---:|"]
    for shading in shadings:
        a, b = times[base, shading], times[mine, shading]
        lines.append(f"| {shading} | {statistics.median(a):.2f} ({', '.join(f'{x:.2f}' for x in a)}) | "
                     f"{statistics.median(b):.2f} ({', '.join(f'{x:.2f}' for x in b)}) | "
                     f"{statistics.median(b) / statistics.median(a):.2f} |")
    lines += ["", END]
    table = "\n".join(lines)
    write_between(Path(args.out), BEGIN, END, table)
    print(table)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
