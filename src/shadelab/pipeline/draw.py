"""One frame (or tile) drawn into a framebuffer: the stages in order.

    vertex stage -> clip / cull / set-up -> bin into bands -> raster (z-buffer +
    visibility buffer) -> shade -> edges -> light marker

``draw`` is the only code that runs these stages; the renderer (renderer.py) calls it
for the image, its tiles and the instruments' pass alike, and the float buffers
(buffers.py) read back what it left in the framebuffer. The shader is the Frame's
(shading/shader.py): this module calls it and never decodes it.
"""
from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from ..jit.specialise import call_fast
from .frame import FLAT, GOURAUD, Frame
from .framebuffer import Framebuffer
from .lines import LineStyle, draw_lines
from .raster import band_layout, raster_bands
from .setup import Bands, Triangles, bin_triangles, setup_triangles
from .shade_pass import Surface, per_pixel_inputs, shade_interpolated, shade_per_pixel
from .tonemap import tone_map_rows
from .vertex_stage import transform_directions, transform_points, vertex_stage

__all__ = ["Drawn", "draw", "lit_sides", "surface_of"]

_EDGE_BIAS = 0.01  # line depth-test bias, as a fraction of the body's radius in view depth
_NO_COLOURS = np.zeros((2, 1, 3))


class Drawn(NamedTuple):
    """What a frame (or tile) drew, in the spaces the names say."""

    p_world: np.ndarray  # (N, 3) render vertices
    p_clip: np.ndarray  # (N, 4)
    n_world: np.ndarray  # (N, 3) unit
    setup: Triangles


def draw(frame: Frame, fb: Framebuffer) -> Drawn:
    """Draw ``frame`` into ``fb`` (sized to frame.samples); fb.finish then resolves it."""
    settings, data = frame.settings, frame.mesh
    w, h = frame.samples
    p_world, p_clip, n_world, window = vertex_stage(frame.world_from_model, frame.clip_from_world,
                                                    data.mesh.positions, frame.vertex_normals, w, h)
    setup = setup_triangles(p_clip, data.mesh.triangles, w, h, settings.cull, window)
    drawn = Drawn(p_world, p_clip, n_world, setup)
    threads = numba.get_num_threads()  # asked once a frame (2 us a question)
    band_height, order = band_layout(h, threads)
    starts, entries = call_fast(bin_triangles, setup.tri_i, band_height, len(order))
    raster_bands(setup, Bands(starts, entries, band_height, order), fb.vis)
    fb.begin(direct=(settings.ssaa == 1 and not settings.srgb))
    if settings.fills:
        _shade(frame, drawn, fb, threads)
    else:
        fb.fill(settings.background)
    if settings.edges:
        _draw_edges(frame, p_clip, setup, fb)
    if frame.light_marker:
        from .overlay import draw_light_marker

        draw_light_marker(frame, fb, setup.tri_i)
    return drawn


def lit_sides(frame: Frame, normals: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(2, n, 3) tone-mapped colours of points (n, 3) with unit normals (n, 3): front
    faces, then back faces (lit from behind) when the frame does not cull. Flat polygons
    and Gouraud vertices are lit here, for the image and the float buffers alike."""
    out = np.zeros((2, len(normals), 3))
    tone = frame.settings.tone
    for side in range(1 if frame.settings.cull else 2):
        lit = frame.shader.lit_points(normals, points, flip=side == 1)
        tone_map_rows(lit, lit.shape[1], tone)
        out[side] = lit.T
    return out


def surface_of(frame: Frame, drawn: Drawn, vertex_colour=_NO_COLOURS, polygon_colour=_NO_COLOURS) -> Surface:
    """The mesh as the shading pass reads it (world space), with these colours."""
    data = frame.mesh
    return Surface(data.mesh.triangles, data.mesh.triangle_polygon, drawn.p_world, drawn.n_world,
                   transform_directions(frame.world_from_model, data.polygon_normals), vertex_colour,
                   polygon_colour)


def _shade(frame: Frame, drawn: Drawn, fb: Framebuffer, threads: int) -> None:
    data, settings = frame.mesh, frame.settings
    mode = settings.interpolation
    vertex_colour = polygon_colour = _NO_COLOURS
    if mode == GOURAUD:
        vertex_colour = lit_sides(frame, drawn.n_world, drawn.p_world)
    elif mode == FLAT:
        face_n_world = transform_directions(frame.world_from_model, data.polygon_normals)
        polygon_colour = lit_sides(frame, face_n_world, transform_points(frame.world_from_model,
                                                                         data.polygon_centroids))
    surface = surface_of(frame, drawn, vertex_colour, polygon_colour)
    background = fb.background(settings.background)
    if mode in (FLAT, GOURAUD):
        shade_interpolated(fb.vis, drawn.setup, surface, fb.target, mode == FLAT, background)
    else:
        single_space, planes = per_pixel_inputs(frame, drawn, surface)
        # Chunks of rows, taken by the threads as they come free (work_queue.py): many
        # small ones, so that a thread delayed near the end holds up little.
        shade_per_pixel(fb.vis, planes, fb.target, frame.shader.lit_entry, single_space.params, settings.tone,
                        background, 16 * threads)


def _draw_edges(frame: Frame, p_clip, setup, fb: Framebuffer) -> None:
    data, settings = frame.mesh, frame.settings
    if settings.mode == "shaded_edges":
        rgb = np.zeros(3, np.float32)
    else:  # lines in the colour that stands out from the background
        luminance = float(np.dot(settings.background, [0.2126, 0.7152, 0.0722]))
        rgb = np.full(3, 0.0 if luminance > 0.5 else 0.92, np.float32)
    style = LineStyle(settings.ssaa, settings.mode != "wireframe", _edge_bias(frame), rgb)
    draw_lines(p_clip, data.edges, data.edge_faces, style, fb.vis, setup.tri_i,
              data.mesh.triangle_polygon, fb.target)


def _edge_bias(frame: Frame) -> float:
    """_EDGE_BIAS of the body's radius, as a window-depth difference at its centre."""
    cam = frame.camera
    s = float(np.cbrt(abs(np.linalg.det(frame.world_from_model[:3, :3]))))
    delta = _EDGE_BIAS * s * frame.mesh.radius
    n, f = cam.near, cam.far
    if cam.projection == "orthographic":
        return delta / (f - n)
    d = max(n, cam.distance - frame.world_from_model[2, 3])
    return f * n * delta / ((f - n) * d * d)
