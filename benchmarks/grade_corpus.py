"""The grader's accuracy on its corpus: every known mistake the library applies, in the 10
scenes of tests/grade_corpus.py, rendered by the independent OpenGL replay with the
mistake injected, then diagnosed by `shadelab grade`'s diagnosis. Prints a table and
writes docs/grading_corpus.md.

    PYTHONPATH=src:tests .venv/bin/python benchmarks/grade_corpus.py
"""
from __future__ import annotations

import platform
import sys
import time
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

import grade_corpus as gc  # noqa: E402
from gl_reference import GLReference  # noqa: E402


SHIFTS = [(0.0, 0.0), (0.3, 0.2)]


def _block(cases, correct, shift) -> list[str]:
    shown = [c for c in cases if c["failed"]]
    right = [c for c in shown if gc.right(c)]
    per_mistake = Counter(c["mistake"] for c in shown)
    right_per = Counter(c["mistake"] for c in right)
    title = "drawn as the frame record says" if shift == (0.0, 0.0) else \
        f"moved by ({shift[0]}, {shift[1]}) pixel (another renderer's pixel conventions)"
    lines = [f"## OpenGL {title}", "",
             f"- correct OpenGL renders passing every metric (ꟻLIP 0.05, CIEDE2000 2, share beyond 8 levels 1%, "
             f"RMS 4): **{sum(c['passed'] for c in correct)} of {len(correct)}**",
             *[f"  - {c['scene']} fails: " + ", ".join(f"{k} {a:.4g} inside, {b:.4g} outside"
                                                       for k, (a, b) in c["values"].items()
                                                       if max(a, b) > gc.THRESHOLDS[k]) for c in correct
               if not c["passed"]],
             f"- mistakes applied: {len(cases)}; shown (their render fails some metric): {len(shown)}; "
             f"top-1 named right: **{len(right)} of {len(shown)} ({len(right) / max(1, len(shown)):.1%})**",
             f"- renders of a mistake that the scene does not show (they pass, so nothing is diagnosed): "
             f"{len(cases) - len(shown)}", "",
             "| mistake | shown | named right |", "|---|---|---|"]
    lines += [f"| `{m}` | {n} | {right_per[m]} |" for m, n in sorted(per_mistake.items())]
    wrong = [c for c in shown if not gc.right(c)]
    if wrong:
        lines += ["", "Named wrongly:", ""]
        lines += [f"- {c['scene']}: `{c['mistake']}` named `{c['named']}` ({c['distance']:.3f} levels)" for c in wrong]
    return lines + [""]


def main() -> None:
    gl = GLReference()
    start = time.perf_counter()
    blocks, shared = [], gc.Shared()
    for shift in SHIFTS:
        cases, correct = gc.run_corpus(gl, shift=shift, shared=shared)
        blocks += _block(cases, correct, shift)
    seconds = time.perf_counter() - start
    lines = ["# The grader's corpus: which mistake it names", "",
             f"`PYTHONPATH=src:tests python benchmarks/grade_corpus.py`, {time.strftime('%Y-%m-%d %H:%M')} UTC, "
             f"{platform.machine()} ({seconds:.0f} s on a 2-core VM shared with other work: the time is not a "
             "benchmark). Each case: a scene of tests/grade_corpus.py drawn by the OpenGL replay "
             "(tests/gl_reference.py on llvmpipe) with one mistake injected, diagnosed by shadelab grade.", ""]
    text = "\n".join(lines + blocks)
    print(text)
    (Path(__file__).resolve().parent.parent / "docs" / "grading_corpus.md").write_text(text)


if __name__ == "__main__":
    main()
