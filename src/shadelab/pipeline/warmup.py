"""Compiling the numba kernels ahead of the first frame, one named step at a time.

numba compiles a kernel the first time it is called with a new combination of argument
types, and keeps the machine code on disk (``cache=True``). The first frame of a fresh
checkout therefore spends most of its time compiling. Splitting that work into steps,
in the order a first frame needs them, lets a front end (the viewer, ``make run``) say
what is being prepared and how far it has got, instead of sitting silent.

Every step renders through the same code as a real frame, on a tiny frame: numba
specialises on argument types, never on sizes, so a 8 x 6 frame compiles exactly the
machine code an 800 x 600 one uses. Nothing here imports Qt.
"""
from __future__ import annotations

import importlib
import pkgutil
from typing import Callable

import numba
from numba.core.caching import FunctionCache
from numba.core.registry import CPUDispatcher

from .raster import band_layout, raster_bands
from .renderer import Renderer
from .setup import Bands, bin_triangles, setup_triangles
from .vertex_stage import vertex_stage

__all__ = ["compile_steps", "cache_is_warm", "cached_kernels"]

# Modules whose kernels are compiled into their callers' machine code (the terms, the
# models' row kernels, the tone map: specialised per kernel key inside the row kernels'
# entry points, shading/entry_points.py, or inside the passes), so no cache index of
# their own says whether a first frame is ready.
_CALLEE_MODULES = ("warmup", "terms", "models", "tonemap", "specialise", "shader")
# Modules of the instruments (float buffers, probe, term views): compiled the first time
# one is used, a few seconds, never by a first frame, so not part of "warm".
_INSTRUMENT_MODULES = ("term_kernel", "buffers")
_TINY = (8, 6)  # pixels: big enough to cover the body, small enough to cost nothing


def compile_steps(scene, renderer: Renderer | None = None) -> list[tuple[str, Callable[[], None]]]:
    """[(what is compiled, step)] for ``scene``'s first viewer frame, in the order that frame
    needs them: the geometry stages, then the scene's shading and edges, then what the
    viewer adds (the light marker, supersampled refinement). Run them in order; each one
    compiles only what the steps before it left out. ``renderer``: the Renderer whose
    frames follow (its mesh is then tessellated already)."""
    r = renderer if renderer is not None else Renderer()
    width, height = _TINY
    tiny = scene.updated({"render.width": width, "render.height": height, "render.ssaa": 1})
    mode = scene["render.mode"]
    state: dict = {}

    def geometry():
        frame = r.frame_for(tiny, width, height)
        state["p_clip"] = vertex_stage(frame.world_from_model, frame.clip_from_world, frame.mesh.mesh.positions,
                                       frame.vertex_normals)[1]
        state["frame"] = frame

    def setup():
        frame = state["frame"]
        triangles = setup_triangles(state["p_clip"], frame.mesh.mesh.triangles, width, height, frame.settings.cull)
        band_height, order = band_layout(height, numba.get_num_threads())
        starts, entries = bin_triangles(triangles.tri_i, band_height, len(order))
        state["raster"] = (triangles, Bands(starts, entries, band_height, order))

    def raster():
        # The same call and argument types as Renderer._render, on the tiny frame's buffers.
        triangles, bands = state["raster"]
        raster_bands(triangles, bands, r._buffers(width, height).vis)

    def frame(changes=None, light_marker=False):
        # Whoever runs the steps says what is compiling: no second notice from the Renderer.
        Renderer._warm = True
        r.render(tiny.updated(changes or {}), light_marker=light_marker)

    steps = [("vertex stage", geometry), ("clipping and triangle set-up", setup), ("rasterizer", raster)]
    if mode in ("shaded", "shaded_edges"):
        what = f"shading: {scene['material.model'].replace('_', '-')}, {scene['render.shading']} interpolation"
        steps.append((what, lambda: frame({"render.mode": "shaded"})))
    if mode != "shaded":
        steps.append((f"edges ({mode.replace('_', ' ')})", frame))
    steps.append(("light marker", lambda: frame(light_marker=True)))
    # The viewer refines a still picture with 2 x 2 and 3 x 3 samples: the resolve pass.
    steps.append(("supersampling", lambda: frame({"render.ssaa": 2}, light_marker=True)))
    return steps


def cached_kernels() -> list[CPUDispatcher]:
    """Every disk-cached numba kernel of shadelab's pipeline and shading packages, except
    those always inlined into their callers (they are never compiled on their own)."""
    import shadelab.pipeline
    import shadelab.shading

    found: dict[int, CPUDispatcher] = {}
    for package in (shadelab.pipeline, shadelab.shading):
        for info in pkgutil.iter_modules(package.__path__):
            if info.name in _CALLEE_MODULES:
                continue
            module = importlib.import_module(f"{package.__name__}.{info.name}")
            for value in vars(module).values():
                if (isinstance(value, CPUDispatcher) and isinstance(value._cache, FunctionCache)
                        and value.py_func.__module__.startswith(("shadelab.pipeline", "shadelab.shading"))
                        and value.py_func.__module__.rsplit(".", 1)[-1] not in _CALLEE_MODULES
                        and value.targetoptions.get("inline", "never") != "always"):
                    found[id(value)] = value
    return list(found.values())


def cache_is_warm() -> bool | None:
    """True when the on-disk cache holds machine code, fresh for the sources, in every module
    with kernels a first frame uses (not the instruments'), so that a first frame loads
    rather than compiles; None when numba cannot say. Cheap: it reads small index files
    and compiles nothing.

    Per module: a module counts as warm when any of its kernels is cached for the current
    sources (kernel_cache.py: a change anywhere outside viewer/ makes every index stale).
    Not per kernel, because some kernels are compiled only when a scene needs them (flat
    and Gouraud lighting at the vertices, say), which the default first frame never does."""
    try:
        fresh: dict[str, bool] = {}
        for kernel in cached_kernels():
            if kernel.py_func.__module__.rsplit(".", 1)[-1] in _INSTRUMENT_MODULES:
                continue
            # numba's own index reader, which also checks the sources' stamp and numba's
            # version: an empty dict means nothing usable is cached.
            cached = bool(kernel._cache._cache_file._load_index())
            fresh[kernel.py_func.__module__] = fresh.get(kernel.py_func.__module__, False) or cached
        return bool(fresh) and all(fresh.values())
    except Exception:  # private numba API: if it moves, say "unknown", never fail the caller
        return None
