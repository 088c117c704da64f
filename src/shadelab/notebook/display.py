"""A scene shows itself: the IPython display protocol for ``shadelab.Scene``.

``Scene._repr_png_`` and ``Scene._repr_html_`` delegate here. The image is
``Renderer.render(scene)`` at the scene's own size, encoded by the same
``image_io.encode_png`` as ``shadelab render``; the HTML is that PNG as a data URI (so a
notebook exported with ``jupyter nbconvert --to html`` keeps it) over a small table: the
body, its certificate (the polyhedron's certified deviation) and the lighting model.

IPython asks for every ``_repr_*_`` of an object in one display, so the frame is rendered
once and kept for the few scenes shown last (keyed by the scene's values).
"""
from __future__ import annotations

import base64
import html
import threading
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from ..errors import SceneError
from ..image_io import encode_png

__all__ = ["Shown", "shown", "scene_png", "scene_html", "shared_renderer", "summary_rows", "SNAPSHOT_CLASS"]

SNAPSHOT_CLASS = "shadelab-view-snapshot"  # a view's last frame in its output (view.py)

_CACHE_SIZE = 4  # scenes kept: a cell shows one, a comparison a handful
_lock = threading.Lock()
_cache: OrderedDict = OrderedDict()
_renderer = None


def shared_renderer():
    """The one Renderer the notebook's displays use (its kernels and mesh are reused)."""
    global _renderer
    with _lock:
        if _renderer is None:
            from ..pipeline import Renderer

            _renderer = Renderer()
        return _renderer


@dataclass(frozen=True)
class Shown:
    """What a display of a scene holds: the rendered image, its PNG and the table rows."""

    image: np.ndarray  # (H, W, 3) uint8, Renderer.render(scene)
    png: bytes
    rows: tuple[tuple[str, str], ...]


def _key(scene) -> tuple:
    return tuple(sorted(scene.values.items()))


def shown(scene) -> Shown:
    """The scene rendered and summarised (from the cache if it was shown just now)."""
    key = _key(scene)
    with _lock:
        hit = _cache.get(key)
        if hit is not None:
            _cache.move_to_end(key)
            return hit
    renderer = shared_renderer()
    with renderer.lock:  # the image and the mesh it was drawn from, together
        image = renderer.render(scene)
        mesh = renderer.mesh
    result = Shown(image, encode_png(image), summary_rows(scene, mesh))
    with _lock:
        _cache[key] = result
        while len(_cache) > _CACHE_SIZE:
            _cache.popitem(last=False)
    return result


def _num(x: float) -> str:
    return f"{x:.6g}"


# The body kinds whose size keys are not all of a, b, height (geometry/bodies.py's KINDS).
_SIZES_OF_KIND = {"spherical_segment": ("a",), "polyhedron": (), "mesh": ()}


def summary_rows(scene, mesh) -> tuple[tuple[str, str], ...]:
    """(label, text) rows: the body, the certificate of its polyhedron, the model."""
    kind = scene["body.kind"]
    if kind == "mesh":
        body = f"mesh file {scene['body.file']}, drawn as it is"
    else:
        words = getattr(mesh.body, "words", kind.replace("_", " "))
        sizes = ", ".join(f"{k} = {_num(scene['body.' + k])}" for k in _SIZES_OF_KIND.get(kind, ("a", "b", "height")))
        body = words + (f": {sizes}" if sizes else "")
        if kind == "truncated_elliptic_cone":
            body += ", cut by [" + ", ".join(_num(c) for c in scene["body.plane"]) + "]"
        planes = scene["body.planes"] or ()
        if planes:
            body += f", {len(planes)} cutting plane{'s' if len(planes) > 1 else ''}"
    counts = f"{len(mesh.polygon_offsets) - 1} polygons, {len(mesh.triangles)} triangles"
    if mesh.segments:  # the rim segments of a body of revolution's polyhedron
        counts = f"{mesh.segments} segments, {counts}"
    if mesh.max_deviation is None:
        certificate = f"none: a mesh file is drawn as it is; {counts}"
    else:
        tol = scene["tessellation.tolerance"]
        asked = f"tolerance {_num(tol)}" if tol is not None else f"{scene['tessellation.segments']} segments"
        certificate = f"max deviation ≤ {_num(mesh.max_deviation)} (certified; asked: {asked}); {counts}"
    material = scene.material()
    model = material.model
    if model == "cook_torrance":
        model += (f" ({material.distribution}, {material.geometry}, {material.fresnel}, "
                  f"{material.normalization}; m = {_num(material.roughness)}, f0 = {_num(material.f0)})")
    elif model == "phong":
        model += f" (shininess {_num(material.shininess)})"
    elif model == "blinn_phong":
        model += f" (blinn_shininess {_num(material.blinn_shininess)})"
    model += f"; preset {material.preset}; {scene['render.shading']} interpolation"
    return (("body", body), ("certificate", certificate), ("model", model))


def scene_png(scene) -> bytes | None:
    """``Scene._repr_png_``: the rendered frame as PNG bytes (None, so that IPython
    shows the HTML's one error line, for a scene whose frame is refused)."""
    try:
        return shown(scene).png
    except SceneError:
        return None


def png_data_uri(png: bytes) -> str:
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


def image_html(png: bytes, width: int, height: int, alt: str) -> str:
    return (f'<img src="{png_data_uri(png)}" width="{width}" height="{height}" '
            f'alt="{html.escape(alt)}" style="max-width:100%;height:auto">')


def table_html(rows) -> str:
    cells = "".join(f'<tr><th style="text-align:left;padding-right:1em">{html.escape(k)}</th>'
                    f'<td style="text-align:left">{html.escape(v)}</td></tr>' for k, v in rows)
    return f'<table class="shadelab-summary">{cells}</table>'


def scene_html(scene) -> str:
    """``Scene._repr_html_``: the PNG as a data URI over the body / certificate / model table;
    for a scene whose frame is refused, the one line ``shadelab: error: ...`` saying why."""
    try:
        s = shown(scene)
    except SceneError as e:
        return f'<pre class="shadelab-error">shadelab: error: {html.escape(str(e))}</pre>'

    h, w = s.image.shape[:2]
    return (f'<figure class="shadelab-scene" style="margin:0">{image_html(s.png, w, h, "shadelab scene")}'
            f'<figcaption>{table_html(s.rows)}</figcaption></figure>')
