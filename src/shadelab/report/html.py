"""The report as one self-contained HTML file: the blocks through a Jinja2 template,
images as data URIs, formulas as MathML (latex2mathml), no script, no font, no link
that a browser would fetch. Every number is a ``<span class="num">`` carrying its source
(``data-src``) and exact JSON value (``data-value``)."""
from __future__ import annotations

import base64
import json
import re
from importlib import resources

from markupsafe import Markup, escape

from . import document as d
from .strings import Strings

__all__ = ["render_html"]


def _mathml(latex: str) -> Markup:
    from latex2mathml.converter import convert

    return Markup(convert(latex, display="block"))


def _inline(text) -> Markup:
    """A text (document.py: a str, or str and Num parts): `code` in backquotes becomes
    <code>, a Num its tagged span."""
    if isinstance(text, tuple):
        return Markup("").join(_inline(p) for p in text)
    if isinstance(text, d.Num):
        return _num(text)
    parts = re.split(r"`([^`]*)`", str(text))
    return Markup("").join(Markup("<code>{}</code>").format(p) if i % 2 else escape(p) for i, p in enumerate(parts))


def _num(cell: d.Num) -> Markup:
    return Markup('<span class="num" data-src="{}" data-value="{}">{}</span>').format(
        cell.src, json.dumps(cell.value, allow_nan=False), cell.text)


def _title_line(parts) -> Markup:
    """A title-page line: its placeholders marked (class "placeholder")."""
    return Markup("").join(Markup('<span class="placeholder">{}</span>').format(text) if placeholder else escape(text)
                           for text, placeholder in parts)


def _data_uri(mime: str, data: bytes) -> str:
    return f"data:{mime};base64," + base64.b64encode(data).decode("ascii")


def render_html(blocks: list, images: dict[str, bytes], t: Strings) -> bytes:
    from jinja2 import Environment, StrictUndefined

    env = Environment(autoescape=True, undefined=StrictUndefined, keep_trailing_newline=True,
                      trim_blocks=True, lstrip_blocks=True)
    attachments = {b.name: _data_uri("application/json", b.data) for b in blocks if isinstance(b, d.Attachment)}

    def cell(c) -> Markup:
        if isinstance(c, d.Link):  # an attached file, downloadable under its name
            return Markup('<a download="{}" data-keys="{}" href="{}"><code>{}</code></a>').format(
                c.name, json.dumps(c.keys, allow_nan=False), attachments[c.name], c.name)
        return _inline(c)

    env.filters.update(mathml=_mathml, inline=_inline, cell=cell, title_line=_title_line)
    template = env.from_string(resources.files(__package__).joinpath("templates/report.html.j2")
                               .read_text(encoding="utf-8"))
    image_uris = {name: _data_uri("image/png", data) for name, data in images.items()}
    html = template.render(blocks=blocks, images=image_uris, attachments=attachments, t=t, lang=t.lang, number=d.numbers(blocks), id=id,
                           d=d, isinstance=isinstance)
    return html.encode("utf-8")
