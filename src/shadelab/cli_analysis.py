"""The instruments on the command line: ``plot lobe``, ``plot albedo``, ``compare``.

Registered into cli.py's parser by ``add_commands``; each sub-parser names its handler
(``handler``), which takes the parsed arguments and the scene loader.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

from .console import write_stdout  # a full or closed stdout is one error line, a broken pipe quiet
from .errors import SceneError, quote
from .scene import parse_assignment

__all__ = ["add_commands"]

_MAPS = ("levels", "flip")


def add_commands(sub, scene_args) -> None:
    """Add the sub-commands to ``sub`` (argparse sub-parsers); ``scene_args`` adds SCENE and --set."""
    plot = sub.add_parser("plot", help="plot the specular lobe or the albedo of the scene's material")
    kinds = plot.add_subparsers(dest="plot_kind", metavar="KIND", required=True, parser_class=type(plot))

    p = kinds.add_parser("lobe", help="S in the plane of incidence against the view angle (polar)")
    scene_args(p)
    _figure_args(p)
    p.add_argument("--theta-l", type=float, default=None, metavar="DEG",
                   help="light angle from the normal, degrees in [0, 90) (default 45)")
    p.set_defaults(handler=_cmd_lobe)

    p = kinds.add_parser("albedo", help="directional albedo of the specular term against the view angle")
    scene_args(p)
    _figure_args(p)
    p.set_defaults(handler=_cmd_albedo)

    p = sub.add_parser("compare", help="render A and B (A with --b overrides); A | B | difference, and measures")
    scene_args(p)
    p.add_argument("--b", dest="b_assignments", action="append", default=[], metavar="KEY=VALUE",
                   help="a key of B that differs from A (TOML value, like --set); repeatable")
    p.add_argument("-o", "--output", required=True, metavar="FILE", help="the comparison image (.png, .svg, .pdf)")
    p.add_argument("--json", action="store_true", help="print the measures as one JSON object")
    p.add_argument("--map", choices=_MAPS, default="levels",
                   help="difference shown: levels (|A - B|, the default) or flip (the FLIP error map)")
    p.set_defaults(handler=_cmd_compare)


def _figure_args(p) -> None:
    p.add_argument("-o", "--output", metavar="FILE", help="figure to write: .png, .svg or .pdf")
    p.add_argument("--models", metavar="all|M[,M...]",
                   help="'all' or a comma-separated list of lambert, phong, blinn_phong, cook_torrance, and user "
                        "where the scene's model is a model file (default: the scene's model)")
    p.add_argument("--json", action="store_true", help="print the curves as one JSON object")


def _emit(args, payload: dict, figure) -> None:
    """Write the figure (if -o) and print the JSON (if --json); at least one is needed."""
    from .analysis.plots import figure_bytes
    from .files import write_atomic

    if not args.output and not args.json:
        raise SceneError("nothing to write: give -o FILE (.png, .svg, .pdf) or --json")
    if args.output:
        data = figure_bytes(figure(), args.output)  # the extension is checked before drawing
        write_atomic(Path(args.output), data)
    if args.json:
        write_stdout(json.dumps(payload, allow_nan=False) + "\n")


def _check_output(args) -> None:
    from .analysis.plots import FIGURE_FORMATS
    from .files import check_targets

    check_targets([("-o", args.output)], [("the scene file", args.scene)])
    if args.output and Path(args.output).suffix.lower() not in FIGURE_FORMATS:
        raise SceneError(f"output {quote(args.output)}: unknown extension {quote(Path(args.output).suffix)}; "
                         "allowed are " + ", ".join(FIGURE_FORMATS))


def _cmd_lobe(args, load_scene) -> None:
    from .analysis import lobe, plots, selection

    scene = load_scene(args)
    theta_l = lobe.DEFAULT_THETA_L if args.theta_l is None else args.theta_l
    if not (math.isfinite(theta_l) and 0.0 <= theta_l < 90.0):
        raise SceneError(f"--theta-l {args.theta_l!r}: must be a number of degrees in [0, 90)")
    _check_output(args)
    material = scene.material()
    materials = selection.lobe_materials(material, selection.parse_models(args.models, material.model))
    theta_v = lobe.theta_v_signed_grid()
    curves = lobe.lobe_curves(materials, theta_l, theta_v)
    payload = {"theta_l": theta_l, "theta_v": theta_v.tolist(), "S": curves}
    _emit(args, payload, lambda: plots.lobe_figure(theta_l, theta_v, curves, material))


def _cmd_albedo(args, load_scene) -> None:
    from .analysis import albedo, plots, selection

    scene = load_scene(args)
    _check_output(args)
    material = scene.material()
    materials = selection.albedo_materials(material, selection.parse_models(args.models, material.model))
    theta_v = albedo.theta_v_grid()
    curves = albedo.albedo_curves(materials, theta_v)
    payload = {"theta_v": theta_v.tolist(), "albedo": curves, "method": albedo.METHOD,
               "returns_more_than_it_receives": albedo.over_one(curves, theta_v)}
    _emit(args, payload, lambda: plots.albedo_figure(theta_v, curves, material, albedo.METHOD_SHORT))


def _b_scene(scene_a, assignments):
    changes = {}
    for text in assignments:
        try:
            name, value = parse_assignment(text)
        except SceneError:
            raise SceneError(f"--b {quote(text)}: expected section.key=value") from None
        changes[name] = value
    for name in ("render.width", "render.height"):
        if name in changes:
            raise SceneError(f"--b {name}: A and B must be the same size; set it for both with --set {name}=…")
    return scene_a.updated(changes) if changes else scene_a


def _cmd_compare(args, load_scene) -> None:
    from .analysis.compare import compare_images
    from .analysis.plots import comparison_figure, figure_bytes, metrics_line
    from .files import write_atomic
    from .pipeline.renderer import Renderer

    scene_a = load_scene(args)
    scene_b = _b_scene(scene_a, args.b_assignments)
    _check_output(args)
    renderer = Renderer()
    image_a = renderer.render(scene_a).copy()
    image_b = renderer.render(scene_b).copy()
    comparison = compare_images(image_a, image_b, with_flip=True)
    title_a = "A: " + (", ".join(args.assignments) or (Path(args.scene).name if args.scene else "the default scene"))
    title_b = "B: A with " + (", ".join(args.b_assignments) if args.b_assignments else "nothing changed")
    figure = comparison_figure(image_a, image_b, comparison, args.map, (title_a, title_b))
    write_atomic(Path(args.output), figure_bytes(figure, args.output))
    if args.json:
        write_stdout(json.dumps(comparison.metrics, allow_nan=False) + "\n")
    else:
        write_stdout(metrics_line(comparison.metrics) + "\n")
