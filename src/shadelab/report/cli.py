"""``shadelab report [SCENE] -o report.html|report.pdf [--lang en|ru] [--probe X,Y ...]``,
registered into cli.py's parser by ``register``."""
from __future__ import annotations

import os
import shlex
from pathlib import Path

from ..errors import SceneError, quote
from .strings import LANGS

__all__ = ["register"]


def register(sub, scene_args) -> None:
    """Add ``report`` to ``sub`` (argparse sub-parsers); ``scene_args`` adds SCENE and --set."""
    p = sub.add_parser("report", help="the lab report: task, theory, results, reproducibility (HTML or PDF)")
    scene_args(p)
    p.add_argument("-o", "--output", required=True, metavar="FILE",
                   help="report.html (one self-contained file) or report.pdf (A4, GOST 7.32 margins)")
    p.add_argument("--lang", choices=LANGS, default="en", help="the report's language (default en)")
    p.add_argument("--probe", action="extend", nargs="+", default=None, metavar="X,Y",
                   help="pixels to probe (default: the highlight's peak, a grazing pixel, a pixel of the cut cap)")
    p.add_argument("--title-page", action="append", default=[], metavar="KEY=VALUE",
                   help="a title-page field over the scene file's [report] table (student, group, teacher, "
                        "university, ...; docs/report.md lists them)")
    p.set_defaults(handler=_cmd_report)


def _pixels(texts, width: int, height: int):
    from ..probe import parse_pixel

    out = []
    for text in texts:
        try:
            out.append(parse_pixel(text, width, height))
        except SceneError:
            raise SceneError(f"--probe {quote(text)}: must be X,Y with integers 0 <= X < {width} and "
                             f"0 <= Y < {height} (the scene's render.width and render.height)") from None
    return tuple(out)


def _command(args) -> str:
    """The command line that asked, rebuilt from its arguments (so it reads the same
    however the shell split it)."""
    words = ["shadelab", "report"] + ([args.scene] if args.scene else [])
    for a in args.assignments:
        words += ["--set", a]
    if args.probe:
        words += ["--probe", *args.probe]
    if args.lang != "en":
        words += ["--lang", args.lang]
    for field in args.title_page:
        words += ["--title-page", field]
    return shlex.join(words + ["-o", args.output])


def _cmd_report(args, load_scene) -> None:
    from ..files import write_atomic
    from . import FORMATS, ReportRequest, make_report

    out = Path(args.output)
    kind = out.suffix.lower()
    if kind not in FORMATS:
        raise SceneError(f"output {quote(args.output)}: unknown extension {quote(out.suffix)}; allowed are "
                         ".html (one self-contained file), .pdf")
    if not out.parent.is_dir():
        raise SceneError(f"output {quote(args.output)}: no such folder {quote(os.fsdecode(out.parent))}")
    from .titlepage import parse_assignment

    title_page = tuple(parse_assignment(a) for a in args.title_page)
    scene = load_scene(args)
    pixels = _pixels(args.probe, scene["render.width"], scene["render.height"]) if args.probe else None
    request = ReportRequest(scene, args.scene, tuple(args.assignments), pixels, _command(args), args.lang,
                            title_page=title_page)
    write_atomic(out, make_report(request, kind))
