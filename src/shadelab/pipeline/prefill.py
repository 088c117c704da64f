"""The kernels of a cold first frame that a second process (the companion,
jit/companion.py) compiles while the first compiles the others: the raster, the
per-pixel pass and its row kernel's entry point; the viewer compiles the vertex stage,
the set-up, the triangles' binning and the attribute planes meanwhile (docs/jit.md has
the balance as measured).

The per-pixel pass (``shade_per_pixel``'s kernel for the first frame, ``shade_chunks_plain``) and its row kernel's
entry point (shading/entry_points.py) are the last and the largest part of a first
frame's compile. Here every step calls its kernel on an empty frame (no triangle:
nothing drawn, nothing lit), with arguments of exactly the types a real frame passes
(``raster_arguments``, ``shading_arguments``: the same
Framebuffer, Background and parameter block, the set-up and attribute planes of no
triangle), so that the machine code in the disk cache is the one the real frame then
loads. tests/test_prefill.py checks that a real frame after it compiles no second
specialisation. The steps go in the order the frame needs them (the companion says
"compiled" after each step).

    python -c "from shadelab.pipeline.prefill import main; main([KERNEL_KEY])"
"""
from __future__ import annotations

import numba
import numpy as np

from ..jit.companion import kernel_name
from ..jit.entry_points import entry_name
from ..shading.shader import BUILT_IN_KEYS, PARAMS_LENGTH, built_in_lit_entry
from .attribute_planes import PLANE_COLS, AttributePlanes
from .framebuffer import Framebuffer
from .raster import band_layout, raster_bands, rasterize_bands
from .setup import TRI_F_COLS, TRI_I_COLS, Bands, Triangles
from .shade_pass import shade_chunks_plain, shade_per_pixel
from .tonemap import tone_settings

__all__ = ["claims", "compile_steps", "compile_shading", "shading_arguments", "raster_arguments", "main",
           "start_companion"]


def claims(key: str) -> list[str]:
    """The kernels the companion compiles for ``key`` (jit/companion.py's names)."""
    return [kernel_name(rasterize_bands), kernel_name(shade_chunks_plain), entry_name("lit", key)]


def raster_arguments() -> tuple:
    """raster_bands' arguments for no triangle on an 8 x 6 frame: the types draw.py's call
    passes (the set-up's Triangles, band_layout's Bands, the framebuffer's VisBuffer)."""
    band_height, order = band_layout(6, numba.get_num_threads())
    # bin_triangles' result for no triangle, made here: the viewer compiles the binning
    starts, entries = np.zeros(len(order) + 1, np.int64), np.empty(0, np.int64)
    setup = Triangles(np.empty((0, TRI_I_COLS), np.int32), np.empty((0, TRI_F_COLS)), np.empty((0, 3, 3)))
    return setup, Bands(starts, entries, band_height, order), Framebuffer(8, 6).vis


def shading_arguments(key: str) -> tuple:
    """shade_per_pixel's arguments for an empty 8 x 6 frame lit by ``key``'s row kernel:
    the types draw.py's per-pixel call passes (draw._shade)."""
    fb = Framebuffer(8, 6)
    fb.begin(direct=True)  # the Target's types are the same either way (framebuffer.Target)
    planes = AttributePlanes(np.full(0, -1, np.int32), np.empty((0, PLANE_COLS)))
    params = np.zeros(PARAMS_LENGTH, np.float32)  # Shader.single_params' block
    background = fb.background((0.0, 0.0, 0.0))
    return (fb.vis, planes, fb.target, built_in_lit_entry(key), params, tone_settings("clamp", 0.0), background,
            16 * numba.get_num_threads())


def compile_shading(key: str) -> None:
    """Compile (or load) the per-pixel pass and ``key``'s row-kernel entry point."""
    if key not in BUILT_IN_KEYS:  # it becomes source (jit/entry_points.py)
        raise ValueError(f"kernel key {key!r}: not one of the built-in shaders' keys (shading.shader.BUILT_IN_KEYS)")
    shade_per_pixel(*shading_arguments(key))


def compile_steps(key: str) -> list[tuple[list[str], object]]:
    """[(the claims it fulfils, step)] in the companion's order, the order the frame needs
    them in: the raster, then the shading."""
    return [([kernel_name(rasterize_bands)], lambda: raster_bands(*raster_arguments())),
            ([entry_name("lit", key), kernel_name(shade_chunks_plain)], lambda: compile_shading(key))]


def start_companion(frame_settings, key: str) -> bool:
    """Start the companion for a first frame of these RenderSettings lit by ``key``, if
    that frame shades per pixel (the other interpolations and the edge-only modes are
    cheap to compile: not worth a process). True if one was started."""
    from .frame import PER_PIXEL
    from ..jit import companion

    if not (frame_settings.fills and frame_settings.interpolation == PER_PIXEL and key in BUILT_IN_KEYS):
        return False
    return companion.start(__name__, [key], claims(key))


def main(argv: list[str]) -> int:
    """The companion: compile, then say so (jit/companion.py waits for the line)."""
    for names, step in compile_steps(argv[0]):
        step()
        for name in names:
            print(f"compiled {name}", flush=True)
    return 0
