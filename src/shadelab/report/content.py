"""What a report shows, gathered once: every number and picture comes from the library
functions the command line's ``info``, ``render``, ``probe``, ``plot`` and ``compare`` call
(nothing is recomputed here), so the report and those commands agree to the last bit.

``gather`` is the one entry point; its result, ``Content``, is plain data (JSON-ready
dicts and PNG bytes) that the HTML and PDF writers lay out, each in its language.
"""
from __future__ import annotations

import io
import json
from pathlib import Path
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..errors import SceneError
from .pixels import default_pixels
from .user_model import compare_models, user_info

__all__ = ["Content", "ReportRequest", "gather", "MODES", "INTERPOLATIONS", "TERMS", "Cancelled"]

MODES = ("wireframe", "hidden_line", "shaded")
INTERPOLATIONS = ("flat", "gouraud", "phong")
TERMS = ("D", "F", "G", "n_dot_l")
MODEL_NAMES = ("lambert", "phong", "blinn_phong", "cook_torrance")
# Albedo angles the table lists (each is a point of albedo.theta_v_grid, so the value is
# an element of `plot albedo --json`'s curve, not an interpolation).
ALBEDO_ANGLES = (0.0, 30.0, 60.0, 80.0, 89.5)
GRID_DIVISOR = 3
# The body keys each body.kind reads (geometry/bodies.build_body), in the order shown.
BODY_KEYS = {
    "truncated_elliptic_cone": ("a", "b", "height", "plane", "planes"),
    "cone": ("a", "b", "height", "planes"),
    "cone_sector": ("a", "b", "height", "angle", "planes"),
    "cylinder": ("a", "b", "height", "planes"),
    "cylinder_sector": ("a", "b", "height", "angle", "planes"),
    "prism": ("a", "b", "height", "sides", "planes"),
    "pyramid": ("a", "b", "height", "sides", "planes"),
    "ellipsoid": ("a", "b", "height", "planes"),
    "spherical_segment": ("a", "cut", "planes"),
    "ellipsoid_segment": ("a", "b", "height", "cut", "planes"),
    "paraboloid_segment": ("a", "b", "height", "planes"),
    "truncated_hyperboloid": ("a", "b", "cut", "height", "planes"),
    "torus_hull": ("a", "b", "planes"),
    "polyhedron": ("planes",),
    "mesh": ("file",),
}  # the 4 x 3 grid's frames are a third of the scene's size each way


class Cancelled(Exception):
    """The progress callback asked to stop (the viewer's Cancel)."""


@dataclass(frozen=True)
class ReportRequest:
    """What to report on: the scene, the file it came from (None: the default scene), the
    --set assignments, the pixels to probe (None: chosen from the float buffers), and the
    command that asked (shown under Reproducibility)."""

    scene: object
    scene_path: str | None = None
    assignments: tuple[str, ...] = ()
    pixels: tuple[tuple[int, int], ...] | None = None
    command: str = ""
    lang: str = "en"
    scene_edited: bool = False  # the scene differs from its file (changed in the viewer)
    title_page: tuple[tuple[str, str], ...] = ()  # (key, value) over the scene file's [report] table
    # The viewer's scene names a copy of the model file (viewer/user_model_panel.py): the
    # scene's text and the model file as the user knows them, shown in their place.
    scene_text_shown: str | None = None
    model_file_shown: str | None = None


@dataclass
class Content:
    request: ReportRequest
    scene_text: str  # the scene file itself (or `shadelab scene`'s TOML of the scene reported)
    scene_text_kind: str  # "file" | "default" | "effective"
    body: dict  # the body's keys and values
    accuracy: dict  # {"tolerance": x} or {"segments": n}
    info: dict  # shadelab info --json
    material: dict  # the resolved material (the frame record's)
    light: dict  # the frame record's light
    images: dict[str, bytes] = field(default_factory=dict)  # name -> PNG
    image_sizes: dict[str, tuple[int, int]] = field(default_factory=dict)
    grid_size: tuple[int, int] = (0, 0)
    lobe: dict = field(default_factory=dict)  # plot lobe --models all --json
    albedo: dict = field(default_factory=dict)  # plot albedo --models all --json
    compare: dict = field(default_factory=dict)  # compare --json
    probes: list = field(default_factory=list)  # [(reason, probe --json record)]
    frame_record: dict = field(default_factory=dict)  # render --frame-json, the scene's frame
    versions: dict = field(default_factory=dict)
    user: dict | None = None  # the scene's model file (report/user_model.py), None for a built-in model
    grid_models: tuple = MODEL_NAMES  # the grid's rows: the four, and the model file when it is the scene's
    # Each picture's frame: name -> (the --set keys over the scene that make it, its record)
    records: dict = field(default_factory=dict)
    title_page: dict = field(default_factory=dict)  # titlepage.fields: key -> value or None

    @property
    def compare_changes(self) -> tuple[dict, dict]:
        """The comparison's scene changes A, B (`compare --set A --b B`)."""
        return compare_models(self.user)


def _png(image: np.ndarray) -> bytes:
    from ..image_io import encode_png

    return encode_png(image)


def _figure_png(fig) -> bytes:
    from ..analysis.plots import figure_bytes

    return figure_bytes(fig, "figure.png")


def shown_user_info(request: ReportRequest) -> dict | None:
    """user_info of the scene's model file, naming the file as the user knows it."""
    info = user_info(request.scene.material())
    if info is not None and request.model_file_shown:
        info |= {"path": request.model_file_shown, "file": Path(request.model_file_shown).name}
    return info


def _scene_text(request: ReportRequest) -> tuple[str, str]:
    if request.scene_path and not request.assignments and not request.scene_edited:
        try:
            with open(request.scene_path, encoding="utf-8") as f:
                return f.read(), "file"
        except (OSError, UnicodeDecodeError) as e:  # read once already by Scene.load: a race
            raise SceneError(f"scene {request.scene_path!r}: cannot be read again ({e})") from None
    text = request.scene_text_shown or request.scene.to_toml()
    if request.scene_edited:
        return text, "edited"
    if not request.scene_path and not request.assignments:
        return text, "default"
    return text, "effective"


class _Steps:
    """Counts the steps for ``progress(done, total)``; a False answer cancels."""

    TOTAL = 10

    def __init__(self, progress: Callable[[int, int], bool] | None):
        self.progress = progress
        self.done = 0

    def step(self) -> None:
        self.done += 1
        if self.progress is not None and self.progress(self.done, self.TOTAL) is False:
            raise Cancelled


def gather(request: ReportRequest, progress: Callable[[int, int], bool] | None = None) -> Content:
    """Everything the report shows, for ``request``; ``progress(done, total)`` after each
    step (return False to stop: raises Cancelled)."""
    from .. import __version__
    from ..pipeline.renderer import Renderer
    from ..solid import mesh_of

    scene = request.scene
    steps = _Steps(progress)
    text, kind = _scene_text(request)
    title_page = title_page_fields(request)  # checked before any frame is drawn
    body = {k: scene[f"body.{k}"] for k in ("kind",) + BODY_KEYS[scene["body.kind"]]}
    if not body.get("planes", True):
        del body["planes"]  # no further cuts: nothing to list
    accuracy = ({"tolerance": scene["tessellation.tolerance"]} if scene["tessellation.tolerance"] is not None
                else {"segments": scene["tessellation.segments"]})
    info = mesh_of(scene).statistics()  # shadelab info --json
    steps.step()

    renderer = Renderer()
    image = renderer.render(scene)  # the scene's own frame: its record is render --frame-json's
    record = _record(renderer.frame)
    content = Content(request, text, kind, body, accuracy, info, record["material"], record["light"],
                      frame_record=record)
    content.versions = _versions(__version__)
    content.user = shown_user_info(request)
    if content.user is not None:
        content.grid_models = MODEL_NAMES + ("user",)
    content.title_page = title_page
    content.images["scene"] = _png(image)
    steps.step()

    for mode in MODES:
        _render(content, renderer, f"mode_{mode}", {"render.mode": mode, "render.show": "colour"})
    steps.step()

    w, h = scene["render.width"], scene["render.height"]
    gw, gh = max(1, w // GRID_DIVISOR), max(1, h // GRID_DIVISOR)
    content.grid_size = (gw, gh)
    for model in content.grid_models:
        for interp in INTERPOLATIONS:
            _render(content, renderer, f"grid_{model}_{interp}",
                    {"material.model": model, "render.shading": interp, "render.mode": "shaded",
                     "render.show": "colour", "render.width": gw, "render.height": gh})
    steps.step()

    result = _probes(content, renderer, request)
    steps.step()
    _term_views(content, result, renderer, request.lang)
    steps.step()

    _lobe(content, request.lang)
    steps.step()
    _albedo(content, request.lang)
    steps.step()
    _compare(content, renderer, request.lang)
    steps.step()
    steps.step()  # the writer's turn is the last step
    return content


def _record(frame) -> dict:
    """render --frame-json's record of ``frame`` (plain JSON values)."""
    from ..pipeline.frame_record import frame_record

    return json.loads(json.dumps(frame_record(frame), allow_nan=False))


def _render(content: Content, renderer, name: str, keys: dict) -> np.ndarray:
    """The picture ``name``: the scene with ``keys`` set (`shadelab render --set ...`),
    kept with the keys and the frame's record."""
    image = renderer.render(content.request.scene.updated(keys))
    _add(content, name, image)
    content.records[name] = (dict(keys), _record(renderer.frame))
    return image


def title_page_fields(request: ReportRequest) -> dict:
    """The title page's fields: the scene file's [report] table, then the request's."""
    from .titlepage import fields

    return fields(request.scene_path, request.title_page)


def _add(content: Content, name: str, image: np.ndarray) -> None:
    content.images[name] = _png(image)
    content.image_sizes[name] = (int(image.shape[1]), int(image.shape[0]))


def _versions(version: str) -> dict:
    import platform

    import numba

    return {"shadelab": version, "python": platform.python_version(), "numpy": np.__version__,
            "numba": numba.__version__}


def _probes(content: Content, renderer, request: ReportRequest) -> dict:
    """probe --json at each pixel: one render_frame with the float buffers, then
    probe_record for each pixel, as `shadelab probe` (probe.probe_pixel) does."""
    from ..pipeline.renderer import FrameRequest
    from ..probe import probe_record

    frame = renderer.frame_for(request.scene)
    result = renderer.render_frame(frame, FrameRequest(buffers=True))
    if request.pixels is None:
        chosen = default_pixels(result.buffers, renderer.mesh)
    else:
        chosen = [("given", p) for p in request.pixels]
    content.probes = [(reason, probe_record(result, x, y)) for reason, (x, y) in chosen]
    content.images["probe_marks"] = _png(_marked(result.colour_image, [p for _, p in chosen]))
    content.records["probe_marks"] = ({}, _record(frame))  # the marks drawn over the scene's frame
    return result


def _term_views(content: Content, result, renderer, lang: str) -> None:
    """D, F, G and N.L with their legends burnt in, from the probe's buffers: what
    Renderer.render draws for render.show = term, render.legend = true (the same three
    calls; tests/test_report.py compares the images), the legend's words in the report's
    language (legend.py draws Russian in DejaVu Sans)."""
    from ..pipeline.buffers import encode_view
    from ..pipeline.legend import burn_legend
    from ..pipeline.term_views import term_view

    frame = result.frame  # the buffers' frame
    settings = frame.settings
    for term in TERMS:
        view, legend = term_view(result.buffers, term, settings.show_scale, settings.background, frame.material.model,
                                 2.0 ** settings.exposure)
        _add(content, f"term_{term}", burn_legend(encode_view(view), legend, lang))
        # its record: the frame `render --set render.show=TERM --set render.legend=true` draws
        keys = {"render.show": term, "render.legend": True}
        content.records[f"term_{term}"] = (keys, _record(renderer.frame_for(content.request.scene.updated(keys))))


def _marked(image: np.ndarray, pixels) -> np.ndarray:
    """The colour image with a numbered ring around each probed pixel."""
    from PIL import Image, ImageDraw, ImageFont

    picture = Image.fromarray(np.ascontiguousarray(image))
    draw = ImageDraw.Draw(picture)
    r = max(6, min(picture.size) // 40)
    font = ImageFont.load_default(size=max(10, 3 * r))
    for i, (x, y) in enumerate(pixels, 1):
        for colour, width in (((0, 0, 0), 4), ((255, 255, 255), 2)):
            draw.ellipse((x - r, y - r, x + r, y + r), outline=colour, width=width)
        draw.text((x + r + 2, y - r), str(i), fill=(255, 255, 255), font=font, anchor="ld", stroke_width=2,
                  stroke_fill=(0, 0, 0))
    return np.asarray(picture)


def _lobe(content: Content, lang: str) -> None:
    """plot lobe --models all --json, and its figure."""
    from ..analysis import lobe, selection
    from .figures import lobe_figure

    material = content.request.scene.material()
    materials = selection.lobe_materials(material, _plotted(material))
    theta_l = lobe.DEFAULT_THETA_L
    theta_v = lobe.theta_v_signed_grid()
    curves = lobe.lobe_curves(materials, theta_l, theta_v)
    content.lobe = {"theta_l": theta_l, "theta_v": theta_v.tolist(), "S": curves}
    content.images["lobe"] = _figure_png(lobe_figure(theta_l, theta_v, curves, material, lang))


def _albedo(content: Content, lang: str) -> None:
    """plot albedo --models all --json, and its figure."""
    from ..analysis import albedo, selection
    from .figures import albedo_figure

    material = content.request.scene.material()
    materials = selection.albedo_materials(material, _plotted(material))
    theta_v = albedo.theta_v_grid()
    curves = albedo.albedo_curves(materials, theta_v)
    content.albedo = {"theta_v": theta_v.tolist(), "albedo": curves, "method": albedo.METHOD}
    content.images["albedo"] = _figure_png(albedo_figure(theta_v, curves, material, lang))


def _plotted(material) -> list[str]:
    """The models of `plot lobe / albedo --models all`, and the model file when it is the scene's."""
    from ..analysis import selection

    models = selection.parse_models("all", material.model)
    return models + ["user"] if material.model == "user" and "user" not in models else models


def _compare(content: Content, renderer, lang: str) -> None:
    """compare --set A --b B --json: Phong against Blinn-Phong, or the model file against
    the built-in model of its name (report/user_model.py)."""
    from ..analysis.compare import compare_images
    from .figures import comparison_figure

    changes_a, changes_b = content.compare_changes
    image_a = _frame(content, renderer, "compare_a", changes_a).copy()
    image_b = _frame(content, renderer, "compare_b", {**changes_a, **changes_b}).copy()
    comparison = compare_images(image_a, image_b, with_flip=True)
    content.compare = dict(comparison.metrics)
    labels = None
    if content.user is not None:
        from .strings import strings

        labels = (f"A: {content.user['name']}", f"B: {strings(lang).short_models[content.user['family']]}")
    content.images["compare"] = _figure_png(comparison_figure(image_a, image_b, comparison, lang, labels))


def _frame(content: Content, renderer, name: str, keys: dict) -> np.ndarray:
    """A frame drawn into a figure (not shown alone), kept with its keys and record."""
    image = renderer.render(content.request.scene.updated(keys))
    content.records[name] = (dict(keys), _record(renderer.frame))
    return image


def png_size(data: bytes) -> tuple[int, int]:
    """(width, height) of a PNG, from its header."""
    from PIL import Image

    with Image.open(io.BytesIO(data)) as im:
        return im.size
