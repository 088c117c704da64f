"""The command line: argparse -> library -> files. Thin on purpose."""
from __future__ import annotations

import argparse
import errno
import json
import os
import re
import signal
import sys
import threading
from pathlib import Path

from .cli_analysis import add_commands as add_analysis_commands
from .console import StdoutFailed as _StdoutFailed, write_stdout as _out
from .errors import SceneError, error_line, one_line, quote
from .scene import Scene, apply_assignments

__all__ = ["main"]

_BROKEN_PIPE = 141  # 128 + SIGPIPE: what the shell reports for `yes | head`, without a message
_INTERNAL = 70  # EX_SOFTWARE: a bug in shadelab, not the user's input


def _short(message: str) -> str:
    """argparse's message on one line, with any long token (a pasted value) cut short."""
    return re.sub(r"\S{81,}", lambda m: quote(m.group(0), marks=""), one_line(message))


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line and exit status 2, like every user error."""

    def error(self, message: str):  # noqa: D401 - argparse's hook
        _err(error_line("shadelab: error: ", f"{_short(message)} (see 'shadelab --help')"))
        raise SystemExit(2)

    def _print_message(self, message, file=None):  # --help and --version go through _out
        if message and (file is None or file is sys.stdout):
            _out(message)
        elif message:
            _err(message.rstrip("\n"))


def _scene_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("scene", nargs="?", metavar="SCENE", help="scene file (TOML); the default scene if left out")
    p.add_argument("--set", dest="assignments", action="append", default=[], metavar="KEY=VALUE",
                   help="override one key, e.g. --set body.plane=[0,0.3,1,-1.2] (value in TOML syntax)")


def _load_scene(args) -> Scene:
    if args.scene == "":
        raise SceneError('scene file "": the path is empty; give a file name, or leave SCENE out for the default')
    scene = Scene.load(args.scene) if args.scene is not None else Scene.default()
    return apply_assignments(scene, args.assignments)


def _build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="shadelab", description="Certified tessellation and a software "
                     "rendering pipeline for a lit truncated elliptic cone. With no command: the viewer.")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")

    p = sub.add_parser("view", help="open the viewer window (the default)")
    _scene_args(p)
    p.add_argument("--screenshot", metavar="FILE", help="render, save a grab of the whole window, and exit")

    p = sub.add_parser("render", help="render headless to a PNG")
    _scene_args(p)
    p.add_argument("-o", "--output", required=True, metavar="FILE",
                   help="file to write, format by extension: .png the image, .npz the float buffers")
    p.add_argument("--frame-json", metavar="FILE", help="also write what the frame was made of (JSON)")

    p = sub.add_parser("probe", help="every term of one pixel's colour")
    _scene_args(p)
    p.add_argument("--pixel", required=True, metavar="X,Y", help="the pixel, X from the left, Y from the top")
    p.add_argument("--json", action="store_true", help="print one JSON object")

    p = sub.add_parser("mesh", help="write the polyhedron (.obj, .ply, .stl, .glb)")
    _scene_args(p)
    p.add_argument("-o", "--output", required=True, metavar="FILE", help="mesh file; format by extension")
    p.add_argument("--closed", action="store_true", help="one vertex per polyhedron vertex and no normals: "
                   "watertight (.ply, .glb; .obj and .stl are closed anyway)")
    p.add_argument("--polygons", action="store_true", help="the caps and side quads instead of triangles "
                   "(.obj, .ply)")

    p = sub.add_parser("info", help="counts and accuracy certificate of the polyhedron")
    _scene_args(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")

    p = sub.add_parser("scene", help="print the scene as TOML (the default scene, with --set applied)")
    _scene_args(p)
    add_analysis_commands(sub, _scene_args)  # plot lobe, plot albedo, compare
    from .report.cli import register as add_report_command

    add_report_command(sub, _scene_args)  # report
    from .grade.command import register as add_grade_commands

    add_grade_commands(sub)  # grade, warmup
    return parser


def _cmd_mesh(args) -> None:
    from .geometry import MeshForm, PbrMaterial, export_mesh
    from .solid import mesh_of

    from .files import check_targets

    check_targets([("-o", args.output)], [("the scene file", args.scene)])
    scene = _load_scene(args)
    export_mesh(mesh_of(scene), args.output, MeshForm(closed=args.closed, polygons=args.polygons),
                PbrMaterial.from_scene(scene))


def _cmd_info(args) -> None:
    from .solid import mesh_of

    stats = mesh_of(_load_scene(args)).statistics()
    if args.json:
        _out(_json(stats, indent=2) + "\n")
        return
    width = max(len(k) for k in stats)
    lines = []
    for k, v in stats.items():
        shown = "null" if v is None else (f"{v:.12g}" if isinstance(v, float) else v)
        lines.append(f"{k:<{width}}  {shown}\n")
    _out("".join(lines))


def _json(data, **kwargs) -> str:
    """Strict JSON: a NaN or an infinity is refused here, never written (the scene's ranges
    keep every number finite; this is the last line of that defence)."""
    try:
        return json.dumps(data, allow_nan=False, **kwargs)
    except ValueError:
        raise SceneError("the result holds a number that is not finite; the scene's sizes are too far "
                         "apart for double precision (bring object.scale, camera.distance and the body's "
                         "sizes closer together)") from None


def _cmd_scene(args) -> None:
    _out(_load_scene(args).to_toml())


def _cmd_render(args) -> None:
    from .files import check_targets, write_files

    out = Path(args.output)
    # Everything about the outputs that can be checked is checked before the frame is drawn,
    # and before the pipeline (numba, the kernels) is imported: an error is quick.
    check_targets([("-o", args.output), ("--frame-json", args.frame_json)], [("the scene file", args.scene)])
    kind = out.suffix.lower()
    if kind not in (".png", ".npz"):
        raise SceneError(f"output {quote(args.output)}: unknown extension {quote(out.suffix)}; "
                         "allowed are .png (the image), .npz (the float buffers)")
    scene = _load_scene(args)
    from .image_io import encode_png
    from .pipeline.frame_record import frame_record
    from .pipeline.renderer import Renderer
    from .pipeline.warmup import start_companion

    start_companion(scene)  # a cold cache: the per-pixel shading compiles on the other core (jit/companion.py)
    renderer = Renderer()
    if kind == ".npz":
        files = [(out, _npz_bytes(renderer.render_buffers(scene)))]
    else:
        files = [(out, encode_png(renderer.render(scene)))]
    if args.frame_json:
        files.append((Path(args.frame_json), _json(frame_record(renderer.frame)).encode("utf-8")))
    write_files(files)  # the image and the record together, or neither


def _npz_bytes(buffers: dict) -> bytes:
    import io

    import numpy as np

    data = io.BytesIO()
    np.savez_compressed(data, **buffers)
    return data.getvalue()


def _cmd_probe(args) -> None:
    scene = _load_scene(args)  # before the pipeline is imported: an error is quick
    from .pipeline.renderer import Renderer
    from .probe import format_record, parse_pixel, probe_pixel

    renderer = Renderer()
    frame = renderer.frame_for(scene)
    x, y = parse_pixel(args.pixel, frame.width, frame.height)
    record, _ = probe_pixel(renderer, frame, x, y)
    _out(_json(record, indent=2) + "\n" if args.json else format_record(record))


def _cmd_view(args) -> int:
    from .viewer.app import prepare_process, run_viewer  # the only place the command line touches Qt

    from .files import check_targets

    prepare_process()  # before anything could start numba's threads
    check_targets([("--screenshot", args.screenshot)], [("the scene file", args.scene)])
    scene = _load_scene(args)

    return run_viewer(scene, scene_path=args.scene, screenshot=args.screenshot)


_COMMANDS = {"probe": _cmd_probe, "mesh": _cmd_mesh, "info": _cmd_info, "scene": _cmd_scene, "render": _cmd_render, "view": _cmd_view}


def _err(line: str) -> None:
    try:
        try:
            sys.stderr.write(line + "\n")
        except UnicodeEncodeError:  # PYTHONIOENCODING=ascii:strict: the line with backslash escapes
            encoding = getattr(sys.stderr, "encoding", None) or "ascii"
            sys.stderr.write((line + "\n").encode(encoding, "backslashreplace").decode(encoding, "replace"))
        sys.stderr.flush()
    except (OSError, ValueError, AttributeError):  # no stderr either: the status says it
        pass


def _quiet_stdout() -> None:
    """Point fd 1 at /dev/null, so that the interpreter's own flush at exit finds nothing
    to fail on (and prints no "Exception ignored" lines)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):
        pass


def _interrupted(signum, frame):
    """Ctrl-C: KeyboardInterrupt once (the cleanup runs); a second Ctrl-C while that runs,
    or while the interpreter shuts down, is ignored rather than printed as a traceback."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    in_main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, _interrupted) if in_main_thread else None
    try:
        with _interruptible(argv):
            return _main(argv)
    finally:
        if previous is not None and signal.getsignal(signal.SIGINT) is _interrupted:
            signal.signal(signal.SIGINT, previous)  # not interrupted: the caller's handler back


def _interruptible(argv: list[str]):
    """Ctrl-C ends a command even in a kernel that never returns (usermodel/interrupt.py);
    not the viewer, whose window handles its own signals."""
    from contextlib import nullcontext

    from .usermodel.interrupt import interruptible

    if (argv or ["view"])[0] == "view":
        return nullcontext()
    return interruptible(lambda: signal.getsignal(signal.SIGINT) is _interrupted)


def _main(argv: list[str]) -> int:
    try:
        args = _build_parser().parse_args(argv or ["view"])
        if hasattr(args, "handler"):  # the instruments (cli_analysis)
            return args.handler(args, _load_scene) or 0
        return _COMMANDS[args.command](args) or 0
    except SceneError as e:
        _err(error_line("shadelab: error: ", str(e)))
        return 2
    except _StdoutFailed as e:
        _quiet_stdout()
        if e.args[0] == errno.EPIPE:  # the reader has gone (`| head`): nothing to say
            return _BROKEN_PIPE
        _err(f"shadelab: error: cannot write to standard output ({os.strerror(e.args[0])})")
        return 2
    except KeyboardInterrupt:
        return 130
    except MemoryError:
        _err("shadelab: error: out of memory")
        return 2
    except Exception as e:  # noqa: BLE001 - a bug must still not print a traceback at the user
        if os.environ.get("SHADELAB_TRACEBACK"):
            raise
        _err(f"shadelab: internal error: {e.__class__.__name__}: {quote(str(e), marks='')} "
             "(a bug in shadelab; SHADELAB_TRACEBACK=1 shows where)")
        return _INTERNAL


if __name__ == "__main__":
    raise SystemExit(main())
