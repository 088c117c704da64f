"""The one current table of `make bench`, written into docs/performance.md.

    .venv/bin/python benchmarks/bench_page.py benchmarks/last_run.json [--page docs/performance.md]

`bench_llvmpipe.py` calls `update_page` itself after a full run; this command rewrites the
page from a JSON file it wrote (e.g. after editing the page's text by hand). Only the
part of the page between the two markers is replaced, so the prose around the table
stays as written; the page is written to a temporary name and renamed into place.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

BEGIN = "<!-- bench_llvmpipe.py writes from here: do not edit by hand -->"
END = "<!-- bench_llvmpipe.py writes up to here -->"
PAGE = Path(__file__).resolve().parents[1] / "docs" / "performance.md"


def _spread(best: float, rounds: list[float]) -> str:
    """The figure, and in brackets the range it was picked from."""
    return f"{best:.2f} ({min(rounds):.2f}–{max(rounds):.2f})"


def _size(w: int, h: int) -> str:
    return f"{w}×{h}"


def render_block(result: dict) -> str:
    """Markdown for one run: its provenance and machine, the rows against llvmpipe, the
    models side by side, the warm start and the viewer's drag. Every figure is the
    result's own, as bench_llvmpipe.py printed it; a part the run did not measure is left
    out rather than filled in."""
    m = result.get("machine", {})
    rows = result.get("rows", [])
    frames = rows[0]["frames"] if rows else None
    rounds = rows[0]["rounds"] if rows else None
    when = result.get("when") or "not recorded"
    commit = result.get("commit") or "not recorded"
    load = result.get("load_average")
    out = [f"Run: {when}, commit {commit}"
           + (f", load average {load[0]:.2f} at its start" if load else "")
           + (f"; {rounds} rounds of {frames}-frame blocks" if rows else "") + ".",
           f"Machine: {m.get('cpu', '?')}, {m.get('cores', '?')} cores; Python {m.get('python', '?')}, "
           f"numba {m.get('numba', '?')} with {m.get('numba_threads', '?')} threads ({m.get('threading_layer', '?')}); "
           f"OpenGL: {m.get('gl_renderer') or 'not run'}.", ""]
    if rows:
        out += ["Each side's figure is its best block's median, in brackets the range of the rounds' "
                "medians; the ratio is shadelab's over llvmpipe's, in brackets the range of the "
                "per-round ratios. Target: ratio ≤ 0.5 for Cook-Torrance and Phong (issue 14).", "",
                "| frame | segments (triangles) | model | coverage | shadelab ms | llvmpipe ms | ratio (per round) "
                "| target met | IoU | mean diff |",
                "|---|---|---|---|---|---|---|---|---|---|"]
        for r in rows:
            met = "" if r.get("target") is None else ("yes" if r["ratio"] <= r["target"] else "**no**")
            out.append(f"| {_size(r['width'], r['height'])} | {r['segments']} ({r['triangles']:,}) | {r['model']} "
                       f"| {r['coverage']:.2f} | {_spread(r['shadelab_ms'], r['shadelab_round_ms'])} "
                       f"| {_spread(r['llvmpipe_ms'], r['llvmpipe_round_ms'])} | {_spread(r['ratio'], r['round_ratios'])} "
                       f"| {met} | {r['iou']:.4f} | {r['mean_diff']:.3f} |")
        targeted = [r for r in rows if r.get("target") is not None]
        if targeted:
            out += ["", f"Ratio target met in {sum(r['ratio'] <= r['target'] for r in targeted)} of "
                        f"{len(targeted)} rows."]
    models = result.get("models")
    if models:
        out += ["", "The models side by side (800×600, 512 segments; one block of each model per round), time "
                    "over Cook-Torrance's (issue 11: at most 1.1):", "",
                "| model | ms | over Cook-Torrance (per round) |", "|---|---|---|"]
        for name, r in models.items():
            out.append(f"| {name} | {_spread(r['ms'], r['round_ms'])} | {_spread(r['vs_cook_torrance'], r['round_ratios'])} |")
    if result.get("startup_to_first_frame_s") is not None:
        out += ["", f"Process start to the first 800×600 frame, kernel cache warm (best of 3): "
                    f"{result['startup_to_first_frame_s']:.2f} s."]
    drags = result.get("viewer_drag")
    if drags:
        out += ["", "The viewer while a drag sends 120 mouse moves a second (frames a second, the median of the "
                    "drags, in brackets their range):", "",
                "| viewport | body | drags | shown | at full size | frame sizes drawn |", "|---|---|---|---|---|---|"]
        for d in drags:
            shown = [x["fps"] for x in d["rounds"]]
            full = [x["full_size_fps"] for x in d["rounds"]]
            sizes = ["×".join(map(str, s[::-1])) for s in d["frame_sizes"]]
            drawn = (f"{len(sizes)} sizes, {sizes[0]} to {sizes[-1]}" if len(sizes) > 1
                     else (sizes[0] if sizes else "none"))
            body = f"{d['segments']} segments" if d.get("segments") else "default tolerance"
            out.append(f"| {_size(d['width'], d['height'])} | {body} | {len(shown)} | {_spread(d['fps'], shown)} "
                       f"| {_spread(d['full_size_fps'], full)} | {drawn} |")
    return "\n".join(out) + "\n"


def update_page(result: dict, page: Path = PAGE) -> None:
    """Replace the marked block of ``page`` with ``render_block(result)``."""
    from shadelab.files import write_atomic

    text = page.read_text(encoding="utf-8")
    if text.count(BEGIN) != 1 or text.count(END) != 1 or text.index(BEGIN) > text.index(END):
        raise SystemExit(f"bench_page: {page} must hold the two markers once each, in order:\n  {BEGIN}\n  {END}")
    head, rest = text.split(BEGIN)
    _, tail = rest.split(END)
    write_atomic(page, (head + BEGIN + "\n" + render_block(result) + END + tail).encode("utf-8"))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("json", help="a JSON file bench_llvmpipe.py wrote")
    parser.add_argument("--page", default=str(PAGE), help="the page holding the markers (default: %(default)s)")
    parser.add_argument("--when", help="when the run was, for a JSON file that does not say (older runs)")
    parser.add_argument("--commit", help="the commit it ran on, for a JSON file that does not say")
    args = parser.parse_args(argv)
    result = json.loads(Path(args.json).read_text())
    for key in ("when", "commit"):
        if getattr(args, key) and not result.get(key):
            result[key] = getattr(args, key) + " (as given to bench_page.py)"
    update_page(result, Path(args.page))
    print(f"wrote {args.page}")


if __name__ == "__main__":
    sys.exit(main())
