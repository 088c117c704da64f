"""The renderer: one frame through the whole pipeline.

    scene -> Mesh (cached) -> vertex stage -> clip / cull / set-up -> bin into bands
          -> raster (z-buffer + visibility buffer) -> shade -> edges -> resolve -> image

A Renderer is kept across frames: the mesh is re-tessellated only when the body or the
accuracy changes, buffers are reused while the size stays, and the kernels are compiled
once (and cached on disk by numba).
"""
from __future__ import annotations

import functools
import math
import sys
import threading
from dataclasses import dataclass

import numba
import numpy as np

from ..camera import Camera
from ..errors import SceneError
from ..linalg import Quaternion, scale, translate
from ..shading.models import pack_params
from ..solid import body_of
from .framebuffer import Framebuffer
from .lines import draw_lines
from .raster import band_layout, raster_bands
from .setup import bin_triangles, setup_triangles
from .shade_pass import FLAT, GOURAUD, PHONG, shade_pixels, shade_points, world_positions
from .tonemap import tone_settings
from .vertex_stage import MeshData, transform_directions, transform_points, vertex_stage

__all__ = ["Renderer", "Frame", "vertex_normals"]

TILE_SAMPLES = 1 << 24  # larger frames are rendered in tiles of at most this many samples
_MODES = {"flat": FLAT, "gouraud": GOURAUD, "phong": PHONG}
_BODY_KEYS = ("body.a", "body.b", "body.height", "body.plane", "tessellation.tolerance", "tessellation.segments")
_EDGE_BIAS = 0.01  # line depth-test bias, as a fraction of the body's radius in view depth


@dataclass(frozen=True)
class Frame:
    """Everything a frame was made of, in the spaces the names say."""

    width: int  # output pixels
    height: int
    ssaa: int
    world_from_model: np.ndarray
    view_from_world: np.ndarray
    clip_from_view: np.ndarray
    camera: Camera
    params: np.ndarray  # the shading parameter block
    material: dict
    light: dict

    @property
    def clip_from_world(self) -> np.ndarray:
        return self.clip_from_view @ self.view_from_world


def vertex_normals(mesh, scene) -> np.ndarray:
    """(N, 3) the model-space vertex normals the frame interpolates: per-pixel shading with
    render.side_interpolation = "generatrix" takes the weighted ones (geometry/tessellate.py),
    everything else the unit normals (Gouraud lights them at the vertices)."""
    if scene["render.shading"] == "phong" and scene["render.side_interpolation"] == "generatrix":
        return mesh.interpolation_normals
    return mesh.normals


def _ndc_from_tile(x0, y0, x1, y1, width, height) -> np.ndarray:
    """Maps the NDC rectangle of window pixels [x0, x1) x [y0, y1) onto [-1, 1]^2, so a
    tile renders exactly as its part of the whole frame (applied to clip coordinates)."""
    nx0, nx1 = 2.0 * x0 / width - 1.0, 2.0 * x1 / width - 1.0
    ny0, ny1 = 1.0 - 2.0 * y1 / height, 1.0 - 2.0 * y0 / height  # NDC y grows upwards
    m = np.eye(4)
    m[0, 0], m[0, 3] = 2.0 / (nx1 - nx0), -(nx1 + nx0) / (nx1 - nx0)
    m[1, 1], m[1, 3] = 2.0 / (ny1 - ny0), -(ny1 + ny0) / (ny1 - ny0)
    return m  # x_clip' = a x_clip + b w_clip: row 3 (w) is untouched


def _check_finite(frame: Frame) -> None:
    """The scene's ranges keep every matrix finite; should a combination still escape
    them, the frame is refused, naming what sets its scale, rather than drawn from NaN."""
    matrices = (frame.world_from_model, frame.view_from_world, frame.clip_from_view, frame.params)
    cam = frame.camera
    if all(np.isfinite(m).all() for m in matrices) and 0.0 < cam.near < cam.far < math.inf:
        return
    raise SceneError("object.scale, object.translation, camera.distance: this combination gives a frame whose "
                     "matrices are not finite; bring the sizes closer to each other")


def _compile_notice(delay: float = 1.0) -> threading.Timer:
    """Say so on stderr if the first frame is slow because numba is compiling."""
    timer = threading.Timer(delay, lambda: sys.stderr.write(
        "shadelab: compiling the rendering kernels (first run only; cached on disk afterwards)...\n"))
    timer.daemon = True
    timer.start()
    return timer


def _locked(method):
    """The method, run holding the renderer's lock."""
    @functools.wraps(method)
    def run(self, *args, **kwargs):
        with self.lock:
            return method(self, *args, **kwargs)
    return run


class Renderer:
    """Renders scenes to (height, width, 3) uint8 arrays. Keep one across frames."""

    _warm = False  # kernels compiled in this process

    def __init__(self):
        # One frame at a time: a frame's buffers, mesh and records are this object's state,
        # so threads sharing a Renderer take turns (compound reads hold it too: frame_record).
        self.lock = threading.RLock()
        self._mesh_key = None
        self.mesh_data: MeshData | None = None
        self._framebuffer: Framebuffer | None = None
        self.frame: Frame | None = None
        self._last = None

    # ---- the solid ------------------------------------------------------------
    @_locked
    def mesh_for(self, scene, mesh=None) -> MeshData:
        """The scene's polyhedron (re-tessellated only when the body or accuracy changed),
        or ``mesh``, any closed or open Mesh, turned about its bounding-box centre."""
        if mesh is not None:
            if self.mesh_data is None or self.mesh_data.mesh is not mesh:
                centre = 0.5 * (mesh.positions.min(axis=0) + mesh.positions.max(axis=0))
                self.mesh_data = MeshData.of(mesh, centre)
                self._mesh_key = None
            return self.mesh_data
        key = tuple(scene[k] for k in _BODY_KEYS)
        if key != self._mesh_key:
            body = body_of(scene)
            mesh = body.tessellate(tolerance=scene["tessellation.tolerance"],
                                   segments=scene["tessellation.segments"])
            self.mesh_data = MeshData.of(mesh, body.centre())
            self._mesh_key = key
        return self.mesh_data

    @property
    def mesh(self):
        return self.mesh_data.mesh if self.mesh_data else None

    # ---- the frame ------------------------------------------------------------
    @_locked
    def frame_for(self, scene, width: int | None = None, height: int | None = None, mesh=None,
                  fit_light: bool = False, tile=None) -> Frame:
        """Matrices and parameters of a frame. fit_light: the depth range also holds the
        light; tile: (x0, y0, x1, y1), the part of the width x height image to draw."""
        data = self.mesh_for(scene, mesh)
        width = width or scene["render.width"]
        height = height or scene["render.height"]
        rotation = Quaternion.from_euler_xyz(scene["object.rotation"])
        s = scene["object.scale"]
        # Turn and scale about the body's centre, then place the centre at the translation.
        world_from_model = (translate(scene["object.translation"]) @ scale(s) @ rotation.matrix()
                            @ translate(-data.centre))
        centre, radius = np.asarray(scene["object.translation"], float), s * data.radius
        if fit_light:  # the smallest sphere holding the body's sphere and the light
            light = np.asarray(scene["light.position"], float)
            gap = float(np.linalg.norm(light - centre))
            if gap > radius:
                new_radius = 0.5 * (gap + radius)
                centre = centre + (light - centre) * ((new_radius - radius) / gap)
                radius = new_radius
        camera = Camera.for_scene(scene, centre, radius, width / height)
        material = dict(scene.material(), model=scene["material.model"])
        light = {k: scene[f"light.{k}"] for k in ("position", "ambient", "diffuse", "specular")}
        params = pack_params(material, light, camera.eye_world, camera.view_dir_world())
        clip_from_view = camera.clip_from_view()
        if tile is not None:
            x0, y0, x1, y1 = tile
            clip_from_view = _ndc_from_tile(x0, y0, x1, y1, width, height) @ clip_from_view
            width, height = x1 - x0, y1 - y0
        frame = Frame(width, height, scene["render.ssaa"], world_from_model, camera.view_from_world(),
                      clip_from_view, camera, params, material, light)
        _check_finite(frame)
        return frame

    def _buffers(self, width: int, height: int) -> Framebuffer:
        fb = self._framebuffer
        if fb is None or (fb.width, fb.height) != (width, height):
            fb = self._framebuffer = Framebuffer(width, height)
        return fb

    @_locked
    def render(self, scene, width: int | None = None, height: int | None = None,
               light_marker: bool | float = False, mesh=None, progress=None) -> np.ndarray:
        """The scene as a (height, width, 3) uint8 image (size from the scene unless given).

        light_marker: draw the light (the viewer's overlay), a number scaling its size (a
        frame drawn at half size to be shown enlarged draws it at 0.5); mesh: draw this Mesh instead
        of the scene's body. Frames over TILE_SAMPLES samples are drawn tile by tile, and
        ``progress(done, total)`` is called after each tile; if it returns False the render
        stops and returns None."""
        width = width or scene["render.width"]
        height = height or scene["render.height"]
        k = scene["render.ssaa"]
        timer = None if Renderer._warm else _compile_notice()
        try:
            if width * height * k * k <= TILE_SAMPLES:
                image = self._render(scene, width, height, light_marker, mesh)
                if progress is not None:
                    progress(1, 1)
            else:
                image = self._render_tiled(scene, width, height, mesh, progress, max(1, 4096 // k))
        finally:
            if timer is not None:
                timer.cancel()
        Renderer._warm = True
        return image

    def render_tile(self, scene, width: int, height: int, tile, light_marker: bool | float = False) -> np.ndarray:
        """Pixels [x0, x1) x [y0, y1) of the width x height frame, ``tile = (x0, y0, x1, y1)``,
        exactly as they are in the whole frame (the viewer refines in strips, so that a new
        gesture need not wait for a whole supersampled frame)."""
        image = self._render(scene, width, height, light_marker, None, tuple(tile))
        Renderer._warm = True
        return image

    def _render_tiled(self, scene, width, height, mesh, progress, size):
        out = np.empty((height, width, 3), np.uint8)
        tiles = [(x, y, min(width, x + size), min(height, y + size))
                 for y in range(0, height, size) for x in range(0, width, size)]
        for done, tile in enumerate(tiles, 1):
            x0, y0, x1, y1 = tile
            out[y0:y1, x0:x1] = self._render(scene, width, height, False, mesh, tile)
            if progress is not None and progress(done, len(tiles)) is False:
                return None
        self._framebuffer = None  # tile-sized buffers are not worth keeping
        return out

    def _render(self, scene, width, height, light_marker, mesh, tile=None) -> np.ndarray:
        frame = self.frame = self.frame_for(scene, width, height, mesh, fit_light=bool(light_marker), tile=tile)
        k = frame.ssaa
        w, h = frame.width * k, frame.height * k
        data = self.mesh_data
        mesh = data.mesh
        fb = self._buffers(w, h)
        mode = scene["render.mode"]
        p_world, p_clip, n_world = vertex_stage(frame.world_from_model, frame.clip_from_world, mesh.positions,
                                                vertex_normals(mesh, scene))
        tri_i, tri_f, weights = setup_triangles(p_clip, mesh.triangles, w, h, bool(scene["render.cull"]))
        self._last = (p_world, tri_i, tri_f, weights)
        band_height, order = band_layout(h, numba.get_num_threads())
        starts, entries = bin_triangles(tri_i, band_height, len(order))
        raster_bands(tri_i, tri_f, starts, entries, band_height, order, w, h, fb.depth, fb.vis_tri, fb.vis_l1,
                     fb.vis_l2)
        background = np.asarray(scene["render.background"], np.float64)
        srgb = bool(scene["render.srgb"])
        fb.begin(direct=(k == 1 and not srgb))
        if mode in ("shaded", "shaded_edges"):
            self._shade(scene, frame, data, p_world, n_world, tri_i, tri_f, weights, fb, background)
        else:
            fb.fill(background)
        if mode != "shaded":
            self._draw_edges(frame, data, p_clip, tri_i, fb, mode, background, k)
        if light_marker:
            from .overlay import draw_light_marker

            draw_light_marker(frame, fb, tri_i, k, 1.0 if light_marker is True else float(light_marker))
        return fb.finish(k, srgb)

    @property
    def framebuffer(self) -> Framebuffer | None:
        """The last frame's buffers, in samples (ssaa x the output size)."""
        return self._framebuffer

    @_locked
    def world_positions(self) -> np.ndarray:
        """(H, W, 3) world point seen at each sample of the last frame; NaN where none."""
        p_world, tri_i, tri_f, weights = self._last
        fb = self._framebuffer
        out = np.empty((fb.height, fb.width, 3))
        world_positions(fb.vis_tri, fb.vis_l1, fb.vis_l2, tri_i, tri_f, weights, self.mesh.triangles, p_world, out)
        return out

    def _shade(self, scene, frame, data, p_world, n_world, tri_i, tri_f, weights, fb, background):
        mesh = data.mesh
        mode = _MODES[scene["render.shading"]]
        face_n_world = transform_directions(frame.world_from_model, data.polygon_normals)
        two_sided = not scene["render.cull"]
        tone = tone_settings(scene)
        vertex_colour = np.zeros((2, 1, 3))
        polygon_colour = np.zeros((2, 1, 3))
        if mode == GOURAUD:
            vertex_colour = self._lit(frame.params, tone, n_world, p_world, two_sided)
        elif mode == FLAT:
            centroids = transform_points(frame.world_from_model, data.polygon_centroids)
            polygon_colour = self._lit(frame.params, tone, face_n_world, centroids, two_sided)
        shade_pixels(fb.vis_tri, fb.vis_l1, fb.vis_l2, tri_i, tri_f, weights, mesh.triangles,
                     mesh.triangle_polygon, mode, p_world, n_world, face_n_world, vertex_colour, polygon_colour,
                     frame.params, tone, background, fb.colour, fb.target, fb.direct, 4 * numba.get_num_threads())

    @staticmethod
    def _lit(params, tone, normals, points, two_sided) -> np.ndarray:
        out = np.zeros((2, len(normals), 3))
        shade_points(params, normals, points, False, tone, out[0])
        if two_sided:
            shade_points(params, normals, points, True, tone, out[1])
        return out

    def _draw_edges(self, frame, data, p_clip, tri_i, fb, mode, background, k):
        if mode == "shaded_edges":
            rgb = np.zeros(3, np.float32)
        else:  # lines in the colour that stands out from the background
            luminance = float(np.dot(background, [0.2126, 0.7152, 0.0722]))
            rgb = np.full(3, 0.0 if luminance > 0.5 else 0.92, np.float32)
        depth_test = mode != "wireframe"
        bias = self._edge_bias(frame, data)
        draw_lines(p_clip, data.edges, data.edge_faces, k, depth_test, bias, fb.depth, fb.vis_tri, tri_i,
                   data.mesh.triangle_polygon, fb.colour, fb.target, fb.direct, rgb)

    @staticmethod
    def _edge_bias(frame, data) -> float:
        """_EDGE_BIAS of the body's radius, as a window-depth difference at its centre."""
        cam = frame.camera
        s = float(np.cbrt(abs(np.linalg.det(frame.world_from_model[:3, :3]))))
        delta = _EDGE_BIAS * s * data.radius
        n, f = cam.near, cam.far
        if cam.projection == "orthographic":
            return delta / (f - n)
        d = max(n, cam.distance - frame.world_from_model[2, 3])
        # f n delta / ((f - n) d^2), in factors that stay in range at any scale (d >= n).
        return (delta / (f - n)) * (f / d) * (n / d)
