"""The renderer: one frame through the whole pipeline.

    scene -> Frame (frame_for: the only place the scene is read) -> vertex stage
          -> clip / cull / set-up -> bin into bands -> raster (z-buffer + visibility buffer)
          -> shade -> edges -> resolve -> image

A Renderer is kept across frames: the mesh is re-tessellated only when the body or the
accuracy changes, buffers are reused while the size stays, and the kernels are compiled
once (and cached on disk by numba).
"""
from __future__ import annotations

import functools
import math
import sys
import threading
from dataclasses import replace
from typing import NamedTuple

import numba
import numpy as np
from numba import types
from numba.core import event

from ..errors import SceneError
from ..scene import check_tile, frame_size
from ..threading_layer import renderer_lock
from ..shading.entry_points import lit_entry
from ..shading.specialise import call_fast
from ..solid import body_of, mesh_of
from .frame import FLAT, GOURAUD, Frame, frame_from_scene
from .framebuffer import Framebuffer
from .lines import LineStyle, draw_lines
from .raster import band_layout, raster_bands
from .setup import Bands, Triangles, bin_triangles, setup_triangles
from .shade_pass import Surface, per_pixel_inputs, shade_interpolated, shade_per_pixel
from .tonemap import tone_map_rows
from .vertex_stage import MeshData, transform_directions, transform_points, vertex_stage

__all__ = ["Renderer", "Frame", "Drawn"]

TILE_SAMPLES = 1 << 24  # larger frames are rendered in tiles of at most this many samples
_EDGE_BIAS = 0.01  # line depth-test bias, as a fraction of the body's radius in view depth
_NO_COLOURS = np.zeros((2, 1, 3))


class Drawn(NamedTuple):
    """What the last frame (or tile) drew, in the spaces the names say."""

    p_world: np.ndarray  # (N, 3) render vertices
    p_clip: np.ndarray  # (N, 4)
    n_world: np.ndarray  # (N, 3) unit
    setup: Triangles


def _check_finite(frame: Frame) -> None:
    """The scene's ranges keep every matrix finite; should a combination still escape
    them, the frame is refused, naming what sets its scale, rather than drawn from NaN."""
    matrices = (frame.world_from_model, frame.view_from_world, frame.clip_from_view, frame.shader.params)
    cam = frame.camera
    if np.isfinite(np.concatenate([m.ravel() for m in matrices])).all() and 0.0 < cam.near < cam.far < math.inf:
        return
    raise SceneError("object.scale, object.translation, camera.distance: this combination gives a frame whose "
                     "matrices are not finite; bring the sizes closer to each other")


def _locked(method):
    """The method, run holding the renderer's lock."""
    @functools.wraps(method)
    def run(self, *args, **kwargs):
        with self.lock:
            return method(self, *args, **kwargs)
    return run


class _CompileNotice(event.Listener):
    """Says on stderr that the first frame is slow because numba is compiling: once the
    frame has run for ``delay`` seconds and numba has compiled something meanwhile (at
    the delay, or at a compile that starts later). Not when it only loads cached kernels,
    which took 1.5-2.5 s on the busy 2-core VM (and said "compiling" on every run there).
    A listener on numba's compile event, which a load from the disk cache does not fire;
    the first try of a literal-keyed kernel, typed with a plain str and abandoned at once,
    is no compilation. The event is process-wide: a compile in another thread during the
    first frame counts as well (the viewer's warm-up steps say their own progress)."""

    TEXT = "shadelab: compiling the rendering kernels (first run only; cached on disk afterwards)...\n"

    def __init__(self, delay: float = 1.0):
        self.compiled = False
        self._due = self._said = False
        self._lock = threading.Lock()
        self._timer = threading.Timer(delay, self._delay_passed)
        self._timer.daemon = True
        event.register("numba:compile", self)
        self._timer.start()

    def on_start(self, ev):
        if not any(t == types.unicode_type for t in ev.data.get("args", ())):
            with self._lock:
                self.compiled = True
            self._say_if_due()

    def on_end(self, ev):
        pass

    def _delay_passed(self):
        with self._lock:
            self._due = True
        self._say_if_due()

    def _say_if_due(self):
        with self._lock:
            say = self._due and self.compiled and not self._said
            self._said = self._said or say
        if say:
            sys.stderr.write(self.TEXT)

    def stop(self):
        self._timer.cancel()
        event.unregister("numba:compile", self)


class Renderer:
    """Renders scenes to (height, width, 3) uint8 arrays. Keep one across frames."""

    _warm = False  # kernels compiled in this process

    def __init__(self):
        # One frame at a time: a frame's buffers, mesh and records are this object's state,
        # so threads sharing a Renderer take turns. A Frame itself is an immutable snapshot.
        self.lock = renderer_lock()  # under numba's workqueue layer, one lock for all Renderers
        self._body_key = None
        self.mesh_data: MeshData | None = None
        self._framebuffer: Framebuffer | None = None
        self.frame: Frame | None = None  # the last frame rendered (whole, even if drawn in tiles)
        self.drawn: Drawn | None = None
        self.legend = None  # the last term view's legend (pipeline/term_views.Legend), None for colour

    # ---- the scene, read here only -----------------------------------------------
    @_locked
    def mesh_for(self, scene, mesh=None) -> MeshData:
        """The scene's polyhedron (re-tessellated only when the body or accuracy changed),
        or ``mesh``, any closed or open Mesh, turned about its bounding-box centre."""
        if mesh is not None:
            if self.mesh_data is None or self.mesh_data.mesh is not mesh:
                centre = 0.5 * (mesh.positions.min(axis=0) + mesh.positions.max(axis=0))
                self.mesh_data = MeshData.of(mesh, centre)
                self._body_key = None
            return self.mesh_data
        key = scene.body_key()
        if key != self._body_key:
            body = body_of(scene)
            self.mesh_data = MeshData.of(mesh_of(scene, body), body.centre())
            self._body_key = key
        return self.mesh_data

    @_locked
    def frame_for(self, scene, width: int | None = None, height: int | None = None, mesh=None,
                  light_marker: bool | float = False) -> Frame:
        """The typed Frame of ``scene`` (at its size unless given): matrices, camera, render
        settings, light, material and shader, and the mesh. Nothing after this reads the
        scene. light_marker: draw the viewer's light marker (the depth range holds it)."""
        width, height = frame_size(scene, width, height)  # the library is checked as the CLI is
        frame = frame_from_scene(scene, self.mesh_for(scene, mesh), width, height, light_marker)
        _check_finite(frame)
        return frame

    @property
    def mesh(self):
        return self.mesh_data.mesh if self.mesh_data else None

    # ---- the frame ------------------------------------------------------------------
    @_locked
    def render(self, scene, width: int | None = None, height: int | None = None,
               light_marker: bool | float = False, mesh=None, progress=None) -> np.ndarray:
        """The scene as a (height, width, 3) uint8 image (size from the scene unless given).

        light_marker: draw the light (the viewer's overlay), a number scaling its size (a
        frame drawn at half size to be shown enlarged draws it at 0.5); mesh: draw this Mesh
        instead of the scene's body. See render_frame for ``progress``."""
        return self.render_frame(self.frame_for(scene, width, height, mesh, light_marker), progress)

    @_locked
    def render_tile(self, scene, width: int, height: int, tile, light_marker: bool | float = False) -> np.ndarray:
        """Pixels [x0, x1) x [y0, y1) of the width x height frame, ``tile = (x0, y0, x1, y1)``,
        exactly as they are in the whole frame (the viewer refines in strips, so that a new
        gesture need not wait for a whole supersampled frame)."""
        frame = self.frame = self.frame_for(scene, width, height, None, light_marker)
        image = self._render(frame.tile(*check_tile(tile, frame.width, frame.height)))
        Renderer._warm = True
        return image

    @_locked
    def render_buffers(self, scene, width: int | None = None, height: int | None = None, mesh=None) -> dict:
        """The float buffers of the scene's frame (pipeline/buffers.py: keys, dtypes and
        what each means), one sample per pixel at the pixel centre."""
        from .buffers import frame_buffers

        return frame_buffers(self, self.frame_for(scene, width, height, mesh))

    @_locked
    def render_frame(self, frame: Frame, progress=None) -> np.ndarray | None:
        """The frame as a (height, width, 3) uint8 image. Frames over TILE_SAMPLES samples
        are drawn tile by tile, and ``progress(done, total)`` is called after each tile; if
        it returns False the render stops and returns None."""
        if frame.settings.show != "colour":
            return self._render_term_view(frame)
        self.frame = frame
        self.legend = None
        k = frame.settings.ssaa
        notice = None if Renderer._warm else _CompileNotice()
        try:
            if frame.width * frame.height * k * k <= TILE_SAMPLES:
                image = self._render(frame)
                if progress is not None:
                    progress(1, 1)
            else:
                image = self._render_tiled(frame, progress, max(1, 4096 // k))
        finally:
            if notice is not None:
                notice.stop()
        Renderer._warm = True
        return image

    def _render_term_view(self, frame: Frame) -> np.ndarray:
        """The frame's term view (render.show) as 8 bits; its legend is left in self.legend."""
        from .buffers import encode_view, frame_buffers
        from .legend import burn_legend
        from .term_views import term_view

        settings = frame.settings
        buffers = frame_buffers(self, frame)
        view, self.legend = term_view(buffers, settings.show, settings.show_scale, settings.background,
                                      frame.material["model"], 2.0 ** settings.exposure)
        self.frame = frame
        image = encode_view(view)
        # Burnt in here, so `shadelab render`, image export and the live view agree.
        return burn_legend(image, self.legend) if settings.legend else image

    def _render_tiled(self, frame, progress, size):
        out = np.empty((frame.height, frame.width, 3), np.uint8)
        tiles = [(x, y, min(frame.width, x + size), min(frame.height, y + size))
                 for y in range(0, frame.height, size) for x in range(0, frame.width, size)]
        for done, (x0, y0, x1, y1) in enumerate(tiles, 1):
            out[y0:y1, x0:x1] = self._render(replace(frame.tile(x0, y0, x1, y1), light_marker=0.0))
            if progress is not None and progress(done, len(tiles)) is False:
                return None
        self._framebuffer = None  # tile-sized buffers are not worth keeping
        return out

    def _buffers(self, width: int, height: int) -> Framebuffer:
        fb = self._framebuffer
        if fb is None:
            fb = self._framebuffer = Framebuffer(width, height)
        elif (fb.width, fb.height) != (width, height):
            fb.resize(width, height)
        return fb

    def _render(self, frame: Frame) -> np.ndarray:
        settings, data = frame.settings, frame.mesh
        w, h = frame.samples
        fb = self._buffers(w, h)
        p_world, p_clip, n_world = vertex_stage(frame.world_from_model, frame.clip_from_world,
                                                data.mesh.positions, frame.vertex_normals)
        setup = setup_triangles(p_clip, data.mesh.triangles, w, h, settings.cull)
        self.drawn = Drawn(p_world, p_clip, n_world, setup)
        band_height, order = band_layout(h, numba.get_num_threads())
        starts, entries = call_fast(bin_triangles, setup.tri_i, band_height, len(order))
        call_fast(raster_bands, setup, Bands(starts, entries, band_height, order), fb.vis)
        fb.begin(direct=(settings.ssaa == 1 and not settings.srgb))
        if settings.fills:
            self._shade(frame, p_world, n_world, setup, fb)
        else:
            fb.fill(settings.background)
        if settings.edges:
            self._draw_edges(frame, p_clip, setup, fb)
        if frame.light_marker:
            from .overlay import draw_light_marker

            draw_light_marker(frame, fb, setup.tri_i)
        return fb.finish(settings.ssaa, settings.srgb)

    @property
    def framebuffer(self) -> Framebuffer | None:
        """The last frame's buffers, in samples (ssaa x the output size)."""
        return self._framebuffer

    def _shade(self, frame, p_world, n_world, setup, fb):
        data, settings, shader = frame.mesh, frame.settings, frame.shader
        face_n_world = transform_directions(frame.world_from_model, data.polygon_normals)
        mode = settings.interpolation
        vertex_colour = polygon_colour = _NO_COLOURS
        tone = settings.tone
        if mode == GOURAUD:
            vertex_colour = self._lit(shader, tone, n_world, p_world, not settings.cull)
        elif mode == FLAT:
            centroids = transform_points(frame.world_from_model, data.polygon_centroids)
            polygon_colour = self._lit(shader, tone, face_n_world, centroids, not settings.cull)
        surface = Surface(data.mesh.triangles, data.mesh.triangle_polygon, p_world, n_world, face_n_world,
                          vertex_colour, polygon_colour)
        background = fb.background(settings.background)
        if mode in (FLAT, GOURAUD):
            call_fast(shade_interpolated, fb.vis, setup, surface, fb.target, mode == FLAT, background)
        else:
            single_space, planes = per_pixel_inputs(frame, self.drawn, surface)
            # Chunks of rows, taken by the threads as they come free (work_queue.py): many
            # small ones, so that a thread delayed near the end holds up little.
            call_fast(shade_per_pixel, fb.vis, planes, fb.target, lit_entry(shader.key), single_space.params, tone,
                      background, 16 * numba.get_num_threads())

    @staticmethod
    def _lit(shader, tone, normals, points, two_sided) -> np.ndarray:
        """(2, n, 3) tone-mapped colours: front faces, then back faces (lit from behind) if
        two-sided."""
        out = np.zeros((2, len(normals), 3))
        for side in range(2 if two_sided else 1):
            lit = shader.lit_points(normals, points, flip=side == 1)
            tone_map_rows(lit, lit.shape[1], tone)
            out[side] = lit.T
        return out

    def _draw_edges(self, frame, p_clip, setup, fb):
        data, settings = frame.mesh, frame.settings
        if settings.mode == "shaded_edges":
            rgb = np.zeros(3, np.float32)
        else:  # lines in the colour that stands out from the background
            luminance = float(np.dot(settings.background, [0.2126, 0.7152, 0.0722]))
            rgb = np.full(3, 0.0 if luminance > 0.5 else 0.92, np.float32)
        style = LineStyle(settings.ssaa, settings.mode != "wireframe", self._edge_bias(frame), rgb)
        call_fast(draw_lines, p_clip, data.edges, data.edge_faces, style, fb.vis, setup.tri_i,
                  data.mesh.triangle_polygon, fb.target)

    @staticmethod
    def _edge_bias(frame) -> float:
        """_EDGE_BIAS of the body's radius, as a window-depth difference at its centre."""
        cam = frame.camera
        s = float(np.cbrt(abs(np.linalg.det(frame.world_from_model[:3, :3]))))
        delta = _EDGE_BIAS * s * frame.mesh.radius
        n, f = cam.near, cam.far
        if cam.projection == "orthographic":
            return delta / (f - n)
        d = max(n, cam.distance - frame.world_from_model[2, 3])
        return f * n * delta / ((f - n) * d * d)
