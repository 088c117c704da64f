"""Compiling the numba kernels ahead of the first frame, one named step at a time.

numba compiles a kernel the first time it is called with a new combination of argument
types, and keeps the machine code on disk (``cache=True``). The first frame of a fresh
checkout therefore spends most of its time compiling. Splitting that work into steps,
in the order a first frame needs them, lets a front end (the viewer, ``make run``) say
what is being prepared and how far it has got, instead of sitting silent.

Every step draws a real frame through Renderer.render_frame, the one way in, on a tiny
frame: numba specialises on argument types, never on sizes, so a 8 x 6 frame compiles
exactly the machine code an 800 x 600 one uses. Nothing here imports Qt.
"""
from __future__ import annotations

from dataclasses import replace
from typing import Callable

from ..jit.warm import cache_is_warm, cached_kernels
from .frame import INTERPOLATIONS, Frame, settings_of
from .renderer import Renderer, FrameRequest

__all__ = ["compile_steps", "cache_is_warm", "cached_kernels", "start_companion"]  # cache_*: jit/warm.py

_TINY = (8, 6)  # pixels: big enough to cover the body, small enough to cost nothing


def start_companion(scene) -> bool:
    """When the kernel cache cannot serve ``scene``'s first frame (cache_is_warm), start the
    second process that compiles its per-pixel shading meanwhile (prefill.py); True if
    one was started (at most one a process)."""
    from ..shading.shader import built_in_key
    from . import prefill

    key = built_in_key(scene.material())
    if key is None or cache_is_warm() is True:
        return False
    settings = replace(settings_of(scene), ssaa=1)
    return prefill.start_companion(settings, key)


def compile_steps(scene, renderer: Renderer | None = None) -> list[tuple[str, Callable[[], None]]]:
    """[(what is compiled, step)] for ``scene``'s first viewer frame, in the order that frame
    needs them: the frame itself (geometry, raster and the scene's shading, or its edges),
    then what the viewer adds (edges over shading, the light marker, supersampled
    refinement). Each step draws a real frame, a tiny one, through Renderer.render_frame,
    and compiles only what the steps before it left out. ``renderer``: the Renderer whose
    frames follow (its mesh is then tessellated already)."""
    r = renderer if renderer is not None else Renderer()
    state: dict = {}

    def tiny(light_marker: bool) -> Frame:
        if light_marker not in state:  # the first step's tessellates the body
            # With the marker, the camera's depth range holds the light (frame_from_scene).
            frame = r.frame_for(scene, *_TINY, None, light_marker)
            state[light_marker] = replace(frame, settings=replace(frame.settings, ssaa=1, show="colour"))
        return state[light_marker]

    def draw(light_marker: bool = False, **settings) -> Callable[[], None]:
        def step():
            # Whoever runs the steps says what is compiling: no second notice from the Renderer.
            Renderer._warm = True
            frame = tiny(light_marker)
            r.render_frame(replace(frame, settings=replace(frame.settings, **settings)), FrameRequest())
        return step

    # Read through the Frame's builders (no dotted key here), without tessellating yet.
    settings, material = settings_of(scene), scene.material()
    mode = settings.mode
    steps = []
    if settings.fills:
        steps.append((f"vertex stage, rasterizer and shading: {material.model.replace('_', '-')}, "
                      f"{INTERPOLATIONS[settings.interpolation]} interpolation", draw(mode="shaded")))
    if settings.edges:
        what = f"edges ({mode.replace('_', ' ')})"
        steps.append((what if steps else f"vertex stage, rasterizer and {what}", draw()))
    steps.append(("light marker", draw(light_marker=True)))
    # The viewer refines a still picture with 2 x 2 and 3 x 3 samples: the resolve pass.
    steps.append(("supersampling", draw(light_marker=True, ssaa=2)))
    return steps
