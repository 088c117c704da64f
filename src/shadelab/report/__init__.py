"""``shadelab report``: the student's deliverable in one command, HTML or PDF, English or
Russian, every number the program's own (content.py gathers them from the library
functions the other commands call; document.py lays them out as blocks; html.py and
pdf.py write the blocks)."""
from __future__ import annotations

from .content import Cancelled, ReportRequest, gather

__all__ = ["ReportRequest", "Cancelled", "make_report", "FORMATS"]

FORMATS = (".html", ".pdf")


def make_report(request: ReportRequest, kind: str, progress=None) -> bytes:
    """The report's bytes; ``kind`` is ".html" or ".pdf". See content.gather for ``progress``."""
    from . import document
    from .strings import strings

    if kind not in FORMATS:
        raise ValueError(f"unknown report format {kind!r}")
    content = gather(request, progress)
    t = strings(request.lang)
    blocks = document.build(content, t)
    if kind == ".html":
        from .html import render_html

        return render_html(blocks, content.images, t)
    from .pdf import render_pdf

    return render_pdf(blocks, content.images, t)
