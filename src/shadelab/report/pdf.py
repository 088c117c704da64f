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


def _segments(text: str) -> list[dict]:
    parts = re.split(r"`([^`]*)`", text)
    return [{"code": bool(i % 2), "text": p} for i, p in enumerate(parts) if p]


def _cell(cell) -> str:
    return cell.text if isinstance(cell, d.Num) else str(cell)


def _block(b, number: dict) -> dict:
    if isinstance(b, d.Heading):
        return {"kind": "title", "text": b.text} if b.level == 0 else {"kind": "heading", "level": b.level,
                                                                        "text": b.text}
    if isinstance(b, d.Para):
        return {"kind": "para", "segments": _segments(b.text)}
    if isinstance(b, d.Code):
        return {"kind": "code", "text": b.text}
    if isinstance(b, d.Table):
        widths = list(b.widths) if b.widths else [1] * len(b.header)
        return {"kind": "table", "caption": b.caption, "header": list(b.header), "widths": widths,
                "rows": [[_cell(c) for c in row] for row in b.rows]}
    if isinstance(b, d.Figure):
        return {"kind": "figure", "caption": b.caption, "images": [list(i) for i in b.images], "columns": b.columns,
                "row_labels": list(b.row_labels), "column_labels": list(b.column_labels), "width": b.width}
    if isinstance(b, d.Math):
        return {"kind": "math", "title": b.title, "equations": [list(e) for e in b.equations]}
    if isinstance(b, d.Attachment):
        return {"kind": "attachment", "name": b.name, "label": b.label}
    raise TypeError(f"unknown block {b!r}")


def _timestamp() -> int:
    value = os.environ.get("SOURCE_DATE_EPOCH", "")
    return int(value) if value.isdigit() else TIMESTAMP


def render_pdf(blocks: list, images: dict[str, bytes], t: Strings) -> bytes:
    import typst

    number = d.numbers(blocks)
    out = [_block(b, number) for b in blocks]
    if out and out[0]["kind"] == "title" and len(out) > 1 and out[1]["kind"] == "para":
        out[1] = {"kind": "subtitle", "text": "".join(s["text"] for s in out[1]["segments"])}
    data = {"lang": t.lang, "title": blocks[0].text, "blocks": out,
            "strings": {"table": t["table"], "figure": t["figure"], "contents": t["contents"]}}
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
