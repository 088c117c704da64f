"""The report as a PDF, typeset by typst (the ``typst`` PyPI package: no TeX, no browser,
fonts bundled, Cyrillic included). The blocks travel to the template as JSON, the images
as files in a temporary folder that is the typst project's root. System fonts are
ignored and the timestamp is fixed, so the same blocks give the same bytes anywhere."""
from __future__ import annotations

import json
import os
import re
import tempfile
from importlib import resources
from pathlib import Path

from ..errors import SceneError
from . import document as d
from .strings import Strings

__all__ = ["render_pdf", "TIMESTAMP"]

# The PDF's creation date: SOURCE_DATE_EPOCH where the environment sets it (the
# reproducible-builds convention), else this fixed instant (2009-11-25, the seed's date).
TIMESTAMP = 1259107200


def _segments(text) -> list[dict]:
    """A text (document.py) as typst's segments: `code` in backquotes as raw, numbers
    written as the HTML writes them (Num.text: the one formatter)."""
    if isinstance(text, tuple):
        return [seg for part in text for seg in _segments(part)]
    if isinstance(text, d.Link):
        return [{"code": True, "text": text.name}]
    if isinstance(text, d.Num):
        return [{"code": False, "text": text.text}]
    parts = re.split(r"`([^`]*)`", str(text))
    return [{"code": bool(i % 2), "text": p} for i, p in enumerate(parts) if p]


def _title_lines(lines) -> list:
    return [[{"text": text, "placeholder": placeholder} for text, placeholder in line] for line in lines]


def _title_page(b: d.Title) -> dict:
    page = b.page
    return {"kind": "titlepage", "top": _title_lines(page.top), "middle": _title_lines(page.middle),
            "topic": _title_lines([page.topic])[0], "variant": _title_lines([page.variant])[0],
            "signatures": [_title_lines(row) for row in page.signatures], "foot": _title_lines([page.foot])[0]}


def _block(b, number: dict) -> dict:
    if isinstance(b, d.Title):
        return _title_page(b)
    if isinstance(b, d.Heading):
        return {"kind": "title", "text": b.text} if b.level == 0 else {"kind": "heading", "level": b.level,
                                                                        "text": b.text}
    if isinstance(b, d.Para):
        return {"kind": "para", "segments": _segments(b.text)}
    if isinstance(b, d.Code):
        return {"kind": "code", "text": b.text}
    if isinstance(b, d.Table):
        widths = list(b.widths) if b.widths else [1] * len(b.header)
        return {"kind": "table", "caption": d.plain(b.caption), "header": [_segments(h) for h in b.header],
                "widths": widths, "rows": [[_segments(c) for c in row] for row in b.rows]}
    if isinstance(b, d.Figure):
        return {"kind": "figure", "caption": d.plain(b.caption), "images": [list(i) for i in b.images], "columns": b.columns,
                "row_labels": list(b.row_labels), "column_labels": list(b.column_labels), "width": b.width}
    if isinstance(b, d.Math):
        return {"kind": "math", "title": b.title, "equations": [list(e) for e in b.equations]}
    if isinstance(b, d.Attachment):
        return {"kind": "attachment", "name": b.name, "label": b.label, "quiet": b.quiet}
    raise TypeError(f"unknown block {b!r}")


def _timestamp() -> int:
    value = os.environ.get("SOURCE_DATE_EPOCH", "")
    return int(value) if value.isdigit() else TIMESTAMP


def render_pdf(blocks: list, images: dict[str, bytes], t: Strings) -> bytes:
    import typst

    number = d.numbers(blocks)
    out = [_block(b, number) for b in blocks]
    first = next(i for i, b in enumerate(out) if b["kind"] == "title")
    if first + 1 < len(out) and out[first + 1]["kind"] == "para":
        out[first + 1] = {"kind": "subtitle", "text": "".join(s["text"] for s in out[first + 1]["segments"])}
    data = {"lang": t.lang, "title": t["title"], "blocks": out,
            "strings": {"table": t["table"], "figure": t["figure"], "contents": t["contents"],
                        "signature": t["title_signature"]}}
    template = resources.files(__package__).joinpath("templates/report.typ").read_bytes()
    with tempfile.TemporaryDirectory(prefix="shadelab-report-") as root:
        folder = Path(root)
        (folder / "report.typ").write_bytes(template)
        for name, png in images.items():
            (folder / f"{name}.png").write_bytes(png)
        for b in blocks:
            if isinstance(b, d.Attachment):
                (folder / b.name).write_bytes(b.data)
        compiler = typst.Compiler(root=root, ignore_system_fonts=True)
        try:
            pdf = compiler.compile(str(folder / "report.typ"), format="pdf",
                                   sys_inputs={"data": json.dumps(data, ensure_ascii=False, allow_nan=False)},
                                   timestamp=_timestamp())
        except typst.TypstError as e:  # a bug in the template, never the user's input
            raise RuntimeError(f"typst: {e.message}: {e.diagnostic}") from None
    if not isinstance(pdf, bytes):
        raise SceneError("typst returned no PDF")
    return pdf
