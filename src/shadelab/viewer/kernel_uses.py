"""Which compiled kernels a frame uses, named for people, and the order a lab session asks
for the others in.

numba compiles a kernel the first time it runs with new argument types (and the shading
kernels once per kernel key: model, and Cook-Torrance's D, G, F, normalisation). A
viewer frame therefore either runs at once or first waits seconds for a compile. The
window keeps the set of *uses* (below) that some frame or the background warm-up has
drawn in this process: a frame whose uses are all in it is ready; one that is not may
wait, and the viewport says what it waits for. The background warm-up draws small real
frames of the uses not yet drawn, in ``lab_order``.

A use is a tuple whose first item is its kind; ``describe`` says it in words. The split
is coarse on purpose (flat and Gouraud are one use each although they share most of
their kernels): a use drawn twice costs a tiny frame, a use missed would make a frame
wait without saying so. No Qt here.
"""
from __future__ import annotations

from ..pipeline.term_views import SHOWS
from ..shading.models import kernel_key

__all__ = ["uses_of", "describe", "lab_order", "WarmupItem"]

_MODEL_NAMES = {"lambert": "Lambert", "phong": "Phong", "blinn_phong": "Blinn-Phong", "cook_torrance": "Cook-Torrance"}
_INTERPOLATIONS = ("phong", "gouraud", "flat")  # P is the default; then G and F, as the lab's exercises go
_MODELS = ("lambert", "phong", "blinn_phong", "cook_torrance")  # keys 1-4
_EDGED = ("wireframe", "hidden_line", "shaded_edges")
_CLIPPING_DISTANCE = 1e-3  # of the scene's eye distance: inside a body much smaller than the view


def _key_of(scene, changes=None) -> str:
    material = (scene.updated(changes) if changes else scene).material()
    return kernel_key(material)


def uses_of(scene, samples: int = 1, light_marker: bool = False) -> frozenset:
    """The uses of a viewer frame of ``scene`` drawn with k x k = ``samples`` per pixel
    (the live view's ssaa is the request's, never render.ssaa)."""
    key = _key_of(scene)
    uses = {("geometry",)}
    if scene["render.show"] != "colour":
        uses.add(("term view", scene["render.show"], key))
        return frozenset(uses)
    mode = scene["render.mode"]
    if mode in ("shaded", "shaded_edges"):
        uses.add(("shading", key, scene["render.shading"]))
    if mode != "shaded":
        uses.add(("edges",))
    if light_marker:
        uses.add(("light marker",))
    if samples > 1:
        uses.add(("supersampling",))
    return frozenset(uses)


_INTERPOLATION_NAMES = {"phong": "per-pixel (Phong)", "gouraud": "Gouraud", "flat": "flat"}
_DEFAULT_CT = "beckmann/v_cavity/schlick/text"  # the scene's own Cook-Torrance options: not spelt out


def _model_name(key: str) -> str:
    model, _, rest = key.partition("/")
    name = _MODEL_NAMES.get(model, model)
    return f"{name} ({rest.replace('/', ', ')})" if rest and rest != _DEFAULT_CT else name


def describe(use: tuple) -> str:
    kind = use[0]
    if kind == "shading":
        return f"the {_model_name(use[1])} model, {_INTERPOLATION_NAMES.get(use[2], use[2])} interpolation"
    if kind == "term view":
        return f"term view {use[1]} ({_model_name(use[2])})"
    if kind == "geometry":
        return "vertex stage, set-up and rasterizer"
    if kind == "clipping":
        return "clipping at the near plane"
    if kind == "kernel":  # a compile no use foresaw (kernel_wait.py), by its kernel's name
        return _KERNEL_NAMES.get(use[1], f"a kernel this frame uses first ({use[1]})")
    return kind


# Kernels a frame may compile although its uses were drawn before: what they are for.
_KERNEL_NAMES = {"_assemble": "clipping at the near plane", "_clip_polygon": "clipping at the near plane",
                 "_own_rows": "the attribute planes of edge-on polygons",
                 "_fit_setup_triangle": "the attribute planes of edge-on polygons"}


class WarmupItem:
    """One small real frame for the background warm-up: the scene changes it draws, at
    ``samples`` per pixel, with or without the light marker, and the uses that frame
    makes ready."""

    def __init__(self, scene, changes: dict, samples: int = 1, light_marker: bool = False, adds=frozenset()):
        self.scene = scene.updated(changes) if changes else scene
        self.samples, self.light_marker = samples, light_marker
        self.uses = uses_of(self.scene, samples, light_marker) | frozenset(adds)

    @property
    def what(self) -> str:
        return ", ".join(describe(u) for u in sorted(self.uses) if u[0] not in ("geometry",)) or "geometry"


def lab_order(scene) -> list[WarmupItem]:
    """Frames to draw in the background after the first one, in the order a lab session
    asks for them: the refinement at rest (supersampling), the other interpolations of the
    scene's model, the other models (keys 1-4) at its interpolation, the edged modes, then
    every model x interpolation left, then the term views (T) of the scene's model, then one
    term view of each other model. Only
    the items that add a use not in the ones before them are kept."""
    base = scene.updated({"render.show": "colour", "render.mode": "shaded"})
    model, interpolation = scene["material.model"], scene["render.shading"]
    wanted: list[tuple[dict, int, bool]] = [({}, 1, True), ({}, 2, True)]
    wanted += [({"render.shading": i}, 1, False) for i in _INTERPOLATIONS if i != interpolation]
    wanted += [({"material.model": m}, 1, False) for m in _MODELS if m != model]
    wanted += [({"render.mode": m}, 1, False) for m in _EDGED]
    # The eye inside the body: the set-up's clipping path, a kernel of its own that no frame
    # of the scene as it is may use (pipeline/setup.py), ready before the first zoom that needs it.
    wanted += [({"camera.distance": _CLIPPING_DISTANCE * scene["camera.distance"]}, 1, False)]
    wanted += [({"material.model": m, "render.shading": i}, 1, False) for m in _MODELS for i in _INTERPOLATIONS]
    wanted += [({"render.show": s}, 1, False) for s in SHOWS if s != "colour"]
    # a term view's kernels are per model too: the other models' (their other views are cheap then)
    wanted += [({"render.show": "normal", "material.model": m}, 1, False) for m in _MODELS if m != model]
    items, seen = [], set()
    for changes, samples, marker in wanted:
        item = WarmupItem(base, changes, samples, marker, {("clipping",)} if "camera.distance" in changes else ())
        if not item.uses <= seen:
            items.append(item)
            seen |= item.uses
    return items
