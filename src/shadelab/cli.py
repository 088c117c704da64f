"""The command line: argparse -> library -> files. Thin on purpose."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .cli_analysis import add_commands as add_analysis_commands
from .errors import SceneError
from .scene import Scene, apply_assignments

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line and exit status 2, like every user error."""

    def error(self, message: str):  # noqa: D401 - argparse's hook
        sys.stderr.write(f"shadelab: error: {message} (see 'shadelab --help')\n")
        raise SystemExit(2)


def _scene_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("scene", nargs="?", metavar="SCENE", help="scene file (TOML); the default scene if left out")
    p.add_argument("--set", dest="assignments", action="append", default=[], metavar="KEY=VALUE",
                   help="override one key, e.g. --set body.plane=[0,0.3,1,-1.2] (value in TOML syntax)")


def _load_scene(args) -> Scene:
    scene = Scene.load(args.scene) if args.scene else Scene.default()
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
    return parser


def _cmd_mesh(args) -> None:
    from .geometry import MeshForm, PbrMaterial, export_mesh
    from .solid import mesh_of

    scene = _load_scene(args)
    export_mesh(mesh_of(scene), args.output, MeshForm(closed=args.closed, polygons=args.polygons),
                PbrMaterial.from_scene(scene))


def _cmd_info(args) -> None:
    from .solid import mesh_of

    stats = mesh_of(_load_scene(args)).statistics()
    if args.json:
        print(json.dumps(stats, indent=2))
        return
    width = max(len(k) for k in stats)
    for k, v in stats.items():
        shown = "null" if v is None else (f"{v:.12g}" if isinstance(v, float) else v)
        print(f"{k:<{width}}  {shown}")


def _cmd_scene(args) -> None:
    sys.stdout.write(_load_scene(args).to_toml())


def _cmd_render(args) -> None:
    from .files import write_atomic
    from .pipeline.renderer import Renderer
    from .pipeline.frame_record import frame_record
    from .image_io import encode_png

    scene = _load_scene(args)
    out = Path(args.output)
    kind = out.suffix.lower()
    if kind not in (".png", ".npz"):
        raise SceneError(f"output {args.output!r}: unknown extension {out.suffix!r}; allowed are .png, .npz")
    renderer = Renderer()
    if kind == ".npz":
        write_atomic(out, _npz_bytes(renderer.render_buffers(scene)))
    else:
        image = renderer.render(scene)
        if renderer.frame.settings.legend and renderer.legend is not None:
            from .pipeline.legend import burn_legend

            image = burn_legend(image, renderer.legend)
        write_atomic(out, encode_png(image))
    if args.frame_json:
        write_atomic(Path(args.frame_json), json.dumps(frame_record(renderer.frame)).encode("utf-8"))


def _npz_bytes(buffers: dict) -> bytes:
    import io

    import numpy as np

    data = io.BytesIO()
    np.savez_compressed(data, **buffers)
    return data.getvalue()


def _cmd_probe(args) -> None:
    from .pipeline.renderer import Renderer
    from .probe import format_record, parse_pixel, probe_record

    scene = _load_scene(args)
    x, y = parse_pixel(args.pixel, scene["render.width"], scene["render.height"])
    renderer = Renderer()
    image = renderer.render(scene.updated({"render.show": "colour"}))  # the colour image's pixel
    record = probe_record(renderer.render_buffers(scene), image, renderer.frame.material, x, y)
    sys.stdout.write(json.dumps(record, indent=2) + "\n" if args.json else format_record(record))


def _cmd_view(args) -> int:
    scene = _load_scene(args)
    from .viewer.app import run_viewer  # the only place the command line touches Qt

    return run_viewer(scene, scene_path=args.scene, screenshot=args.screenshot)


_COMMANDS = {"probe": _cmd_probe, "mesh": _cmd_mesh, "info": _cmd_info, "scene": _cmd_scene, "render": _cmd_render, "view": _cmd_view}


def main(argv: list[str] | None = None) -> int:
    parser = _build_parser()
    argv = sys.argv[1:] if argv is None else argv
    args = parser.parse_args(argv or ["view"])
    try:
        if hasattr(args, "handler"):  # the instruments (cli_analysis)
            return args.handler(args, _load_scene) or 0
        return _COMMANDS[args.command](args) or 0
    except SceneError as e:
        sys.stderr.write(f"shadelab: error: {e}\n")
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
