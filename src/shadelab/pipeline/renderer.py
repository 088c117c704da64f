"""The renderer: the one way to draw a frame, ``render_frame(frame, request) -> FrameResult``.

    scene -> Frame (frame_for: the only place the scene is read)
          -> render_frame(frame, request): draw.py's stages, then the image, a tile of it,
             the float buffers or a term view, as the request asks

Every way of drawing goes through ``Renderer.render_frame``: the image (``render``), a
tile or strip (``render_tile``: the viewer's refinement, export tiles), the float buffers
(``render_buffers``), term views, the probe (probe.py) and the warm-up (warmup.py). They
vary only the FrameRequest. The instruments read the FrameResult; nothing calls back
into the renderer.

A Renderer is kept across frames: the mesh is re-tessellated only when the body or the
accuracy changes, buffers are reused while the size stays, and the kernels are compiled
once (and cached on disk by numba).
"""
from __future__ import annotations

import functools
import math
import sys
import threading
from dataclasses import dataclass, replace
from typing import Callable

import numpy as np
from numba import types
from numba.core import event
from numba.core.caching import NullCache

from ..errors import SceneError
from ..scene import WORLD_MAX, check_tile, frame_size
from ..solid import body_key, body_of, mesh_of
from ..threading_layer import renderer_lock
from .buffers import MAX_BUFFER_PIXELS, encode_view, read_buffers
from .draw import Drawn, draw
from .frame import Frame, frame_from_scene
from .framebuffer import Framebuffer
from .legend import burn_legend
from .term_views import Legend, term_view
from .vertex_stage import MeshData

__all__ = ["Renderer", "Frame", "Drawn", "FrameRequest", "FrameResult", "render_frame", "TILE_SAMPLES"]

TILE_SAMPLES = 1 << 24  # larger frames are rendered in tiles of at most this many samples
TILE_SIDE = 4096  # samples: the side of those tiles


# The polyhedra last tessellated in this process, by body key, most recent last: every
# Renderer of the scene's body and accuracy shares one (tessellating and the MeshData took
# 5-50 ms for the lab's bodies, seconds for the torus hull at 1e-4), as do the grader's
# submissions of one variant and a notebook's views. Nothing changes a MeshData once made
# (its plane keys are filled once, under this lock's caller's renderer lock or none: the
# same values either way). A mesh file's body is read again each time its key changes, as
# before, since its file can change under the same path.
_MESHES: dict[tuple, MeshData] = {}
_MESHES_KEPT = 8
_MESHES_LOCK = threading.Lock()


def _shared_mesh(scene, key: tuple) -> MeshData:
    shared = body_key(scene) is not None  # None: a mesh file's body
    if shared:
        with _MESHES_LOCK:
            data = _MESHES.pop(key, None)
            if data is not None:
                _MESHES[key] = data
                return data
    body = body_of(scene)
    data = MeshData.of(mesh_of(scene, body), body.centre())
    if shared:
        with _MESHES_LOCK:
            _MESHES[key] = data
            while len(_MESHES) > _MESHES_KEPT:
                del _MESHES[next(iter(_MESHES))]
    return data


@dataclass(frozen=True)
class FrameRequest:
    """What a caller asks of a frame; every way of drawing is one of these.

    tile: output pixels (x0, y0, x1, y1) of the frame, drawn exactly as they are in the
    whole frame (None: the whole frame). buffers: the float buffers too (buffers.py), with
    the colour image they were read from; the frame is then drawn at one sample per pixel,
    as the buffers are. progress(done, total): called after each tile of a frame over
    TILE_SAMPLES samples; returning False stops the render (the result is cancelled)."""

    tile: tuple[int, int, int, int] | None = None
    buffers: bool = False
    progress: Callable[[int, int], bool | None] | None = None


@dataclass(frozen=True, eq=False)
class FrameResult:
    """What render_frame made of a frame.

    image: (h, w, 3) uint8, what frame.settings.show names (the colour image or a term
    view), of the tile if one was asked; None when cancelled. legend: the term view's
    (None for the colour image). buffers: the float buffers (BUFFER_KEYS), when asked or
    needed by a term view; colour_image: the colour image, one sample per pixel, they
    were read from; window_depth: its z-buffer (window depth per pixel in [0, 1];
    framebuffer.DEPTH_CLEAR, 2.0, off the body).
    drawn: the vertices and set-up triangles of the last pass drawn."""

    frame: Frame
    image: np.ndarray | None
    legend: Legend | None = None
    buffers: dict | None = None
    colour_image: np.ndarray | None = None
    window_depth: np.ndarray | None = None
    drawn: Drawn | None = None

    @property
    def cancelled(self) -> bool:
        return self.image is None


_RADIUS_MAX = math.sqrt(3.0) * WORLD_MAX


def _check_finite(frame: Frame) -> None:
    """The scene's ranges keep every matrix finite; should a combination still escape
    them, the frame is refused, naming what sets its scale, rather than drawn from NaN."""
    m = frame.world_from_model
    cam = frame.camera
    # The scene checks scale x the body's largest size; a mesh file's size is known only
    # here. A body the scene allows has a bounding radius of at most sqrt(3) x its largest
    # size (its box's half-diagonal), which float32 still holds with room to spare. The
    # linear part is the scale times a rotation: its first column's length is the scale
    # (plain floats: the determinant's cube root in numpy cost 10 us a frame).
    x, y, z = m[0, 0].item(), m[1, 0].item(), m[2, 0].item()
    scale = math.sqrt(x * x + y * y + z * z)
    if not scale * frame.mesh.radius <= _RADIUS_MAX:
        raise SceneError(f"object.scale x the body's radius = {scale:.6g} x {frame.mesh.radius:.6g}: at most "
                         f"{_RADIUS_MAX:.3g} (the float buffers hold world lengths in float32)")
    if (0.0 < cam.near < cam.far < math.inf and all(np.isfinite(a).all() for a in (
            m, frame.view_from_world, frame.clip_from_view, frame.shader.params))):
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
        # Only a kernel cached on disk makes "first run only" true: one without a disk
        # cache is compiled in every process and must not say it on every run.
        if isinstance(getattr(ev.data.get("dispatcher"), "_cache", None), NullCache):
            return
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
    """Draws Frames (render_frame); keep one across frames."""

    _warm = False  # kernels compiled in this process

    def __init__(self):
        # One frame at a time: a frame's buffers, mesh and records are this object's state,
        # so threads sharing a Renderer take turns. A Frame itself is an immutable snapshot.
        self.lock = renderer_lock()  # under numba's workqueue layer, one lock for all Renderers
        self._body_key = None
        self.mesh_data: MeshData | None = None
        self._framebuffer: Framebuffer | None = None
        self.last: FrameResult | None = None  # the last frame's result
        self.drawn: Drawn | None = None  # the last pass's vertices and set-up triangles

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
            self.mesh_data = _shared_mesh(scene, key)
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

    # ---- the one way in -------------------------------------------------------------
    @_locked
    def render_frame(self, frame: Frame, request: FrameRequest = FrameRequest()) -> FrameResult:
        """Draw ``frame`` as ``request`` asks (see FrameRequest and FrameResult)."""
        notice = None if Renderer._warm else _CompileNotice()
        try:
            if request.buffers or frame.settings.show != "colour":
                result = self._instruments(frame, request.tile)
            else:
                image = self._colour(frame, request.tile, request.progress)
                result = FrameResult(frame, image, drawn=self.drawn)
        finally:
            if notice is not None:
                notice.stop()
        Renderer._warm = True
        self.last = result
        return result

    def _colour(self, frame: Frame, tile, progress) -> np.ndarray | None:
        """The colour image of the frame (or of its tile): in tiles of at most TILE_SAMPLES."""
        if tile is not None:
            frame = frame.tile(*check_tile(tile, frame.width, frame.height))
        k = frame.settings.ssaa
        if frame.width * frame.height * k * k <= TILE_SAMPLES:
            image = self._drawn(frame)[1]
            if progress is not None:
                progress(1, 1)
            return image
        size = max(1, TILE_SIDE // k)
        out = np.empty((frame.height, frame.width, 3), np.uint8)
        tiles = [(x, y, min(frame.width, x + size), min(frame.height, y + size))
                 for y in range(0, frame.height, size) for x in range(0, frame.width, size)]
        for done, (x0, y0, x1, y1) in enumerate(tiles, 1):
            out[y0:y1, x0:x1] = self._drawn(replace(frame.tile(x0, y0, x1, y1), light_marker=0.0))[1]
            if progress is not None and progress(done, len(tiles)) is False:
                return None
        self._framebuffer = None  # tile-sized buffers are not worth keeping
        return out

    def _instruments(self, frame: Frame, tile) -> FrameResult:
        """The instruments' pass: the whole frame at one sample per pixel, its float
        buffers read back, and the image the frame shows (the term view, whose ranges are
        the whole frame's, or the colour image); a tile is cut from them."""
        if frame.width * frame.height > MAX_BUFFER_PIXELS:
            raise SceneError(f"render.width x render.height = {frame.width} x {frame.height}: float buffers are "
                             f"made for at most {MAX_BUFFER_PIXELS} pixels")
        settings = frame.settings
        one = replace(frame, settings=replace(settings, ssaa=1, show="colour"), light_marker=0.0)
        drawn, colour = self._drawn(one)
        fb = self._framebuffer
        buffers = read_buffers(one, drawn, fb)
        depth = np.array(fb.depth, np.float32)
        legend = None
        if settings.show == "colour":
            image = colour
        else:
            view, legend = term_view(buffers, settings.show, settings.show_scale, settings.background,
                                     frame.material.model, 2.0 ** settings.exposure)
            image = encode_view(view)
            # Burnt in here, so `shadelab render`, image export and the live view agree.
            image = burn_legend(image, legend) if settings.legend else image
        if tile is not None:
            x0, y0, x1, y1 = check_tile(tile, frame.width, frame.height)
            image = np.ascontiguousarray(image[y0:y1, x0:x1])
        return FrameResult(frame, image, legend, buffers, colour, depth, drawn)

    def _drawn(self, frame: Frame) -> tuple[Drawn, np.ndarray]:
        """draw.py's stages into this renderer's buffers, and the resolved image."""
        w, h = frame.samples
        fb = self._framebuffer
        if fb is None:
            fb = self._framebuffer = Framebuffer(w, h)
        elif (fb.width, fb.height) != (w, h):
            fb.resize(w, h)
        drawn = draw(frame, fb)
        self.drawn = drawn
        return drawn, fb.finish(frame.settings.ssaa, frame.settings.srgb)

    # ---- thin doors over render_frame (no second path behind them) -------------------
    @_locked
    def render(self, scene, width: int | None = None, height: int | None = None,
               light_marker: bool | float = False, mesh=None, progress=None) -> np.ndarray | None:
        """The scene as a (height, width, 3) uint8 image (size from the scene unless given):
        render_frame's image. light_marker: draw the light (the viewer's overlay), a number
        scaling its size; mesh: draw this Mesh instead of the scene's body; progress: see
        FrameRequest."""
        frame = self.frame_for(scene, width, height, mesh, light_marker)
        return self.render_frame(frame, FrameRequest(progress=progress)).image

    @_locked
    def render_tile(self, scene, width: int, height: int, tile, light_marker: bool | float = False) -> np.ndarray:
        """Pixels [x0, x1) x [y0, y1) of the width x height frame, ``tile = (x0, y0, x1, y1)``,
        exactly as they are in the whole frame (its term view too, when render.show asks)."""
        frame = self.frame_for(scene, width, height, None, light_marker)
        tile = check_tile(tile, frame.width, frame.height)  # None, or an empty tile, is no tile
        return self.render_frame(frame, FrameRequest(tile=tile)).image

    @_locked
    def render_buffers(self, scene, width: int | None = None, height: int | None = None, mesh=None) -> dict:
        """The float buffers of the scene's frame (pipeline/buffers.py: keys, dtypes and
        what each means), one sample per pixel at the pixel centre."""
        return self.render_frame(self.frame_for(scene, width, height, mesh), FrameRequest(buffers=True)).buffers

    # ---- the last frame, for callers that keep only the Renderer ----------------------
    @property
    def frame(self) -> Frame | None:
        """The last frame rendered (whole, even if a tile was asked)."""
        return self.last.frame if self.last else None

    @property
    def legend(self) -> Legend | None:
        """The last frame's term-view legend (None for the colour image)."""
        return self.last.legend if self.last else None

    @property
    def framebuffer(self) -> Framebuffer | None:
        """The last pass's buffers, in samples (ssaa x the output size)."""
        return self._framebuffer


def render_frame(frame: Frame, request: FrameRequest = FrameRequest(), renderer: Renderer | None = None
                 ) -> FrameResult:
    """``renderer.render_frame(frame, request)``, with a Renderer of its own if none is given."""
    return (renderer if renderer is not None else Renderer()).render_frame(frame, request)
