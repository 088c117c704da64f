"""How long does ``shadelab report`` take on the default scene, with a warm kernel cache?

Each figure is the wall time of the whole command as a user runs it (a fresh process:
start, imports, cached kernels loaded, every render and plot, the writer, the file),
HTML, PDF and the Russian PDF side by side in each round, over several rounds after one
warm-up run. An in-process run then splits one report into its steps. Writes its table
to docs/report_benchmark.md.

    PYTHONPATH=src .venv/bin/python benchmarks/report_time.py [ROUNDS]
"""
from __future__ import annotations

import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASES = (("HTML (en)", ("-o", "report.html")), ("PDF (en)", ("-o", "report.pdf")),
         ("PDF (ru)", ("--lang", "ru", "-o", "report.pdf")))
STEP_NAMES = ("certificate", "scene frame", "3 modes", "4 x 3 grid", "4 term views", "probe (3 pixels)", "lobe",
              "albedo", "compare (with FLIP)", "")


def _cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _cli(args, cwd) -> tuple[float, float]:
    """(wall seconds, CPU seconds of the process: user + system, all its threads)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    start, cpu = time.perf_counter(), _cpu()
    subprocess.run([sys.executable, "-m", "shadelab.cli", "report", *args], cwd=cwd, env=env, check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start, _cpu() - cpu


def _steps() -> list[tuple[str, float]]:
    from shadelab import Scene
    from shadelab.report import ReportRequest, make_report

    request = ReportRequest(Scene.default(), command="shadelab report -o report.pdf")
    make_report(request, ".pdf")  # the process's first frame loads the kernels: not counted
    marks = [time.perf_counter()]
    start = marks[0]
    make_report(request, ".pdf", progress=lambda done, total: marks.append(time.perf_counter()) or True)
    end = time.perf_counter()
    steps = [(STEP_NAMES[i], marks[i + 1] - marks[i]) for i in range(len(marks) - 2)]
    return steps + [("writer (typst PDF)", end - marks[-2]), ("total, in process", end - start)]


def main(rounds: int = 5) -> None:
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory() as cwd:
        _cli(CASES[0][1], cwd)  # warm-up: compiles the kernels if the cache is cold
        times = {name: [] for name, _ in CASES}
        for _ in range(rounds):
            for name, args in CASES:
                times[name].append(_cli(args, cwd))
    steps = _steps()
    load_after = os.getloadavg()
    machine = (f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python "
               f"{platform.python_version()}; load average {load_before[0]:.1f} before, {load_after[0]:.1f} after")
    lines = ["# `shadelab report`: how long it takes", "",
             "Written by `benchmarks/report_time.py` (the default scene, 800 × 600, warm kernel cache).", "",
             f"Machine: {machine}.", "",
             f"Whole command, a fresh process each time, {rounds} rounds after one warm-up (seconds). "
             "Wall time depends on what else the machine runs; CPU time (user + system, both threads) "
             "much less so: on an idle 2-core machine the wall time is about half of it at best.", "",
             "| report | wall median | wall min | wall max | CPU median | CPU min | CPU max |",
             "|---|---|---|---|---|---|---|"]
    for name, values in times.items():
        wall, cpu = [v[0] for v in values], [v[1] for v in values]
        lines.append(f"| {name} | {statistics.median(wall):.2f} | {min(wall):.2f} | {max(wall):.2f} | "
                     f"{statistics.median(cpu):.2f} | {min(cpu):.2f} | {max(cpu):.2f} |")
    lines += ["", "One PDF report in process (the second of two; seconds per step):", "", "| step | s |", "|---|---|"]
    lines += [f"| {name} | {seconds:.2f} |" for name, seconds in steps]
    text = "\n".join(lines) + "\n"
    (ROOT / "docs" / "report_benchmark.md").write_text(text, encoding="utf-8")
    print(text)


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 5)
