"""How long `shadelab grade` takes for a rubric of 10 image tests (5 scenes at 320 x 240,
ꟻLIP and CIEDE2000 each; half the submissions wrong, so 5 tests run the diagnosis) with a
warm kernel cache: a fresh process each run, as Gradescope starts one per submission.
Three ways, side by side in each round: no reference cache, a cold --references folder
(rendered and saved), a warm one (loaded). Writes docs/grading_speed.md.

    PYTHONPATH=src .venv/bin/python benchmarks/grade_speed.py [--rounds 3]
"""
from __future__ import annotations

import argparse
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCENES = {
    "blinn": {"material.model": "blinn_phong", "material.preset": "plastic_red", "light.position": [3.0, 1.5, 1.5]},
    "phong": {"material.model": "phong", "material.preset": "copper", "light.position": [-2.0, 1.0, 2.0]},
    "ct": {"material.model": "cook_torrance", "material.preset": "gold"},
    "ggx": {"material.model": "cook_torrance", "material.preset": "silver", "material.distribution": "ggx"},
    "gouraud": {"material.model": "phong", "material.preset": "plastic_cyan", "render.shading": "gouraud"},
}
WRONG = {"blinn": {"render.shading": "flat"}, "ct": {"material.normalization": "physical"},
         "gouraud": {"render.srgb": True}}


def _toml(changes: dict) -> str:
    import tomli_w

    tables: dict = {}
    for key, value in changes.items():
        section, leaf = key.split(".")
        tables.setdefault(section, {})[leaf] = value
    return tomli_w.dumps(tables)


def make_case(folder: Path) -> tuple[Path, Path]:
    from shadelab import Renderer, Scene
    from shadelab.image_io import encode_png

    sub = folder / "submission"
    sub.mkdir()
    tests = []
    r = Renderer()
    for name, changes in SCENES.items():
        full = {**changes, "render.width": 320, "render.height": 240}
        (folder / f"{name}.toml").write_text(_toml(full))
        scene = Scene.default().updated(full)
        (sub / f"{name}.png").write_bytes(encode_png(r.render(scene.updated(WRONG.get(name, {})))))
        for metric, threshold in (("flip", 0.05), ("ciede2000", 2.0)):
            tests.append(f'[[test]]\nname = "{name} {metric}"\nscene = "{name}.toml"\nsubmission = "{name}.png"\n'
                         f'metric = "{metric}"\nthreshold = {threshold}\npoints = 1\n')
    rubric = folder / "rubric.toml"
    rubric.write_text("\n".join(tests))
    return rubric, sub


def run(rubric: Path, sub: Path, refs: Path | None) -> float:
    cmd = [sys.executable, "-m", "shadelab.cli", "grade", str(rubric), str(sub)]
    if refs is not None:
        cmd += ["--references", str(refs)]
    start = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(ROOT / "src")})
    seconds = time.perf_counter() - start
    if done.returncode != 1:  # 5 of the 10 fail by construction
        raise SystemExit(f"grade exited {done.returncode}: {done.stderr}")
    return seconds


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        rubric, sub = make_case(folder)
        run(rubric, sub, None)  # compiles whatever the cache lacks: not timed
        times = {"no cache": [], "cold --references": [], "warm --references": []}
        for _ in range(args.rounds):
            times["no cache"].append(run(rubric, sub, None))
            refs = folder / "refs"
            shutil.rmtree(refs, ignore_errors=True)
            times["cold --references"].append(run(rubric, sub, refs))
            times["warm --references"].append(run(rubric, sub, refs))
    load = os.getloadavg()
    lines = ["# `shadelab grade`: 10 image tests", "",
             f"`PYTHONPATH=src python benchmarks/grade_speed.py --rounds {args.rounds}`, "
             f"{time.strftime('%Y-%m-%d %H:%M')} UTC, {platform.machine()}, {os.cpu_count()} cores, "
             f"load average {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f} at the end (the VM is shared with other "
             "work: a loaded minute is slower). 10 image tests (5 scenes at 320 x 240, ꟻLIP and CIEDE2000), 5 of "
             "them failing and diagnosed; a fresh process each run, the kernel cache warm; wall time of the whole "
             "command, seconds.", "",
             "| references | median | min | max | runs |", "|---|---|---|---|---|"]
    for name, values in times.items():
        lines.append(f"| {name} | {statistics.median(values):.1f} | {min(values):.1f} | {max(values):.1f} | "
                     f"{len(values)} |")
    text = "\n".join(lines) + "\n"
    print(text)
    (ROOT / "docs" / "grading_speed.md").write_text(text)


if __name__ == "__main__":
    main()
