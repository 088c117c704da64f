"""The numpy-first calls: a scene in, numpy arrays (or a probe record) out.

Thin over ``Renderer``: the image is ``Renderer.render``, the buffers
``Renderer.render_buffers``, the probe ``probe.probe_pixel`` (one frame), exactly as
``shadelab render`` / ``shadelab probe`` make them. Sizes and pixels may be Python or
numpy integers, 0-d integer arrays included (``operator.index``); anything else is a
SceneError naming it.
"""
from __future__ import annotations

import operator

import numpy as np

from ..errors import SceneError
from ..probe import probe_pixel
from ..values import show as _show
from .display import shared_renderer

__all__ = ["render", "buffers", "probe", "as_index"]


def as_index(name: str, value, lo: int, hi: int | None = None) -> int:
    """``value`` as a Python int in [lo, hi) (hi None: no upper bound), or SceneError."""
    try:
        i = operator.index(value) if not isinstance(value, (bool, np.bool_)) else None
    except TypeError:
        i = None
    if i is None or i < lo or (hi is not None and i >= hi):
        upper = f" and < {hi}" if hi is not None else ""
        raise SceneError(f"{name} = {_show(value)}: must be an integer >= {lo}{upper}")
    return int(i)


def _size(scene, width, height) -> tuple[int, int]:
    from ..scene import MAX_SIZE

    w = scene["render.width"] if width is None else as_index("width", width, 1, MAX_SIZE + 1)
    h = scene["render.height"] if height is None else as_index("height", height, 1, MAX_SIZE + 1)
    return w, h


def render(scene, width=None, height=None, renderer=None) -> np.ndarray:
    """The scene as a (height, width, 3) uint8 array (its own size unless given)."""
    r = renderer or shared_renderer()
    return r.render(scene, *_size(scene, width, height))


def buffers(scene, width=None, height=None, renderer=None) -> dict[str, np.ndarray]:
    """The float buffers of the frame (``Renderer.render_buffers``: ``mask``, ``depth``,
    ``normal``, ``L``, ``V``, ``H``, ``D``, ``F``, ``G``, ``S``, ``colour``, ...), arrays
    of the frame's height x width."""
    r = renderer or shared_renderer()
    return r.render_buffers(scene, *_size(scene, width, height))


def probe(scene, x, y, width=None, height=None, renderer=None) -> dict:
    """The probe record of pixel (x, y) (x from the left, y from the top) of the frame at
    width x height: what ``shadelab probe --pixel X,Y`` prints."""
    w, h = _size(scene, width, height)
    px, py = as_index("x", x, 0, w), as_index("y", y, 0, h)
    r = renderer or shared_renderer()
    with r.lock:
        return probe_pixel(r, r.frame_for(scene, w, h), px, py)[0]
