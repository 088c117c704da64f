"""What a grade run writes: Gradescope's results.json, JUnit XML and a self-contained
HTML report (every image a data: URI).

results.json follows Gradescope's autograder specification
(https://gradescope-autograders.readthedocs.io/en/latest/specs/, "Output format"): a
top-level score, execution_time and output, and per test name, score, max_score,
status, output and visibility.
"""
from __future__ import annotations

import base64
import html
import json
import math
import xml.etree.ElementTree as ET

import numpy as np

from .run import GradeResult, TestResult

__all__ = ["results_json", "junit_xml", "html_report", "summary_text"]


def _finite(value):
    """JSON-ready, with every non-finite float as None (nothing non-finite reaches a file)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    if isinstance(value, np.generic):
        return _finite(value.item())
    return value


def results_json(result: GradeResult) -> bytes:
    tests = [{"name": t.name, "score": float(t.score), "max_score": float(t.spec.points),
              "status": "passed" if t.passed else "failed", "output": t.output,
              "visibility": t.spec.visibility, "extra_data": _finite(t.values)} for t in result.tests]
    passed = sum(t.passed for t in result.tests)
    payload = {"score": float(result.score), "execution_time": round(result.seconds, 3),
               "output": f"{result.rubric.title}: {passed} of {len(result.tests)} tests passed, "
                         f"{result.score:g} of {result.rubric.max_score:g} points.",
               "tests": tests}
    return (json.dumps(payload, indent=2, allow_nan=False, ensure_ascii=False) + "\n").encode("utf-8")


def junit_xml(result: GradeResult) -> bytes:
    failures = sum(not t.passed for t in result.tests)
    suite = ET.Element("testsuite", name=result.rubric.title, tests=str(len(result.tests)),
                       failures=str(failures), errors="0", time=f"{result.seconds:.3f}")
    for t in result.tests:
        case = ET.SubElement(suite, "testcase", name=t.name, classname="shadelab.grade")
        if not t.passed:
            failure = ET.SubElement(case, "failure", message=t.output.splitlines()[0][:300])
            failure.text = t.output
        else:
            ET.SubElement(case, "system-out").text = t.output
    root = ET.Element("testsuites", tests=str(len(result.tests)), failures=str(failures))
    root.append(suite)
    ET.indent(root)
    return ET.tostring(root, encoding="utf-8", xml_declaration=True) + b"\n"


def summary_text(result: GradeResult) -> str:
    lines = []
    for t in result.tests:
        first = t.output.splitlines()[0] if t.output else ""
        lines.append(f"{'pass' if t.passed else 'FAIL'}  {t.score:g}/{t.spec.points:g}  {t.name}: {first}")
        lines += [f"      {line}" for line in t.output.splitlines()[1:] if not t.passed]
    lines.append(f"score {result.score:g} of {result.rubric.max_score:g} ({sum(t.passed for t in result.tests)} "
                 f"of {len(result.tests)} tests passed) in {result.seconds:.1f} s")
    return "\n".join(lines) + "\n"


# ---- HTML ------------------------------------------------------------------------------
def _png_uri(image: np.ndarray) -> str:
    from ..image_io import encode_png

    return "data:image/png;base64," + base64.b64encode(encode_png(image)).decode("ascii")


def _false_colour(values: np.ndarray, top: float) -> np.ndarray:
    """matplotlib's magma over [0, top]."""
    from matplotlib import colormaps

    scaled = np.clip(np.nan_to_num(values / top if top > 0 else values * 0.0), 0.0, 1.0)
    return (colormaps["magma"](scaled)[..., :3] * 255 + 0.5).astype(np.uint8)


_PROBE_KEYS = ("pixel", "error", "polygon", "normal", "L", "V", "H", "n_dot_l", "n_dot_v", "n_dot_h", "D", "F", "G",
               "S", "ambient", "diffuse", "specular", "colour", "colour_8bit")


def _cell(value) -> str:
    if isinstance(value, list):
        return "[" + ", ".join(f"{v:.4g}" if isinstance(v, float) else str(v) for v in value) + "]"
    if isinstance(value, float):
        return f"{value:.4g}"
    return "—" if value is None else str(value)


def _test_section(t: TestResult) -> str:
    status = "pass" if t.passed else "fail"
    parts = [f'<section class="{status}"><h2>{html.escape(t.name)} — {t.score:g} / {t.spec.points:g} '
             f'<span class="badge">{status.upper()}</span></h2>',
             f"<pre>{html.escape(t.output)}</pre>"]
    if t.images:
        diff = t.images["difference"].astype(float)
        flip = t.images["flip"]
        panels = [("reference (shadelab)", t.images["reference"]), ("submission", t.images["submission"]),
                  (f"difference, levels (0 … {max(1, int(diff.max()))})", _false_colour(diff, max(1.0, diff.max()))),
                  ("ꟻLIP error (0 … 1)", _false_colour(flip, 1.0))]
        parts.append('<div class="row">' + "".join(
            f'<figure><img src="{_png_uri(img)}" alt="{html.escape(label)}"><figcaption>{html.escape(label)}'
            "</figcaption></figure>" for label, img in panels) + "</div>")
    if t.diagnosis and t.diagnosis.ranked:
        rows = "".join(f"<tr><td>{i + 1}</td><td><code>{html.escape(n)}</code></td><td>{html.escape(title)}</td>"
                       f"<td>{d:.3f}</td></tr>" for i, (n, title, d) in enumerate(t.diagnosis.ranked))
        parts.append("<h3>Known mistakes, nearest first (mean level difference, one-pixel shifts forgiven; "
                     f"the correct image: {t.diagnosis.reference_distance:.3f})</h3>"
                     f"<table><tr><th>#</th><th>mistake</th><th>what it is</th><th>distance</th></tr>{rows}</table>")
    if t.probes:
        keys = [k for k in _PROBE_KEYS if any(k in p for p in t.probes)]
        head = "".join(f"<th>{html.escape(k)}</th>" for k in keys)
        body = "".join("<tr>" + "".join(f"<td>{html.escape(_cell(p.get(k)))}</td>" for k in keys) + "</tr>"
                       for p in t.probes)
        parts.append("<h3>The reference's probe at the pixels inside the body where the error is largest</h3>"
                     f'<div class="scroll"><table><tr>{head}</tr>{body}</table></div>')
    parts.append("</section>")
    return "".join(parts)


_STYLE = """body{font-family:system-ui,sans-serif;margin:1.5em;max-width:1400px}
section{border-left:6px solid #999;padding:.2em 1em;margin:1em 0}
section.pass{border-color:#2a8a2a}section.fail{border-color:#c0392b}
.badge{font-size:.7em;padding:.1em .5em;border-radius:.3em;background:#eee}
.row{display:flex;gap:1em;flex-wrap:wrap}figure{margin:0}img{image-rendering:pixelated;max-width:300px}
table{border-collapse:collapse;font-size:.85em}td,th{border:1px solid #ccc;padding:.2em .4em;text-align:left}
pre{white-space:pre-wrap;background:#f6f6f6;padding:.5em}.scroll{overflow-x:auto}"""


def html_report(result: GradeResult) -> bytes:
    passed = sum(t.passed for t in result.tests)
    title = html.escape(result.rubric.title)
    doc = (f'<!DOCTYPE html><html lang="en"><head><meta charset="utf-8"><title>{title}</title>'
           f"<style>{_STYLE}</style></head><body><h1>{title}</h1>"
           f"<p>{passed} of {len(result.tests)} tests passed: {result.score:g} of {result.rubric.max_score:g} "
           f"points ({result.seconds:.1f} s).</p>" + "".join(_test_section(t) for t in result.tests)
           + "</body></html>\n")
    return doc.encode("utf-8")
