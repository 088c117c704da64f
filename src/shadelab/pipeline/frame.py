"""The Frame: everything one frame is made of, typed, and the one place that reads a Scene.

``frame_from_scene`` turns the scene's dotted keys into typed values once; every stage
after it (the tiles, the shading pass, the edges, the light marker, the frame record,
the viewer) reads the Frame, never the scene.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..camera import Camera
from ..linalg import Quaternion, translate
from ..scene import SCHEMA
from ..shading import Material, Shader, shader_for
from ..usermodel.scene_keys import user_model_stamp
from .tonemap import tone_settings
from .vertex_stage import MeshData

__all__ = ["Frame", "RenderSettings", "Light", "frame_from_scene", "settings_of", "FLAT", "GOURAUD", "PER_PIXEL",
           "MODES", "INTERPOLATIONS"]

# Interpolation of the lighting over a triangle (scene key render.shading).
FLAT, GOURAUD, PER_PIXEL = 0, 1, 2
INTERPOLATIONS = ("flat", "gouraud", "phong")  # the scene's names, indexed by the constants
MODES = ("shaded", "wireframe", "hidden_line", "shaded_edges")


@dataclass(frozen=True)
class RenderSettings:
    """How a frame is drawn (the scene's [render] table, typed)."""

    mode: str  # one of MODES
    interpolation: int  # FLAT, GOURAUD or PER_PIXEL
    side_interpolation: str  # "generatrix" | "triangle": per-pixel normals on the cone's side
    tonemap: str  # one of tonemap.TONEMAPS
    exposure: float  # stops
    cull: bool  # back faces dropped; False leaves only the z-buffer and lights back faces two-sided
    ssaa: int  # k x k samples per pixel
    srgb: bool
    background: np.ndarray  # (3,) linear RGB in [0, 1]
    show: str = "colour"  # the colour image, or a term view (pipeline/term_views.py)
    show_scale: str = "auto"
    legend: bool = False  # shadelab render burns the term view's legend in

    @property
    def tone(self) -> np.ndarray:
        """(2,) the tone map's operator code and gain, as the kernels take them."""
        return tone_settings(self.tonemap, self.exposure)

    @property
    def weighted_side_normals(self) -> bool:
        """Per-pixel shading along the generatrices (Mesh.interpolation_normals)."""
        return self.interpolation == PER_PIXEL and self.side_interpolation == "generatrix"

    @property
    def fills(self) -> bool:
        return self.mode in ("shaded", "shaded_edges")

    @property
    def edges(self) -> bool:
        return self.mode != "shaded"


@dataclass(frozen=True)
class Light:
    """The point light, world space; intensities RGB (may exceed 1)."""

    position: np.ndarray
    ambient: np.ndarray
    diffuse: np.ndarray
    specular: np.ndarray


@dataclass(frozen=True, eq=False)
class Frame:
    """Everything a frame is made of, in the spaces the names say. ``width`` x ``height``
    are output pixels of this frame (of the tile, for a tile)."""

    width: int
    height: int
    world_from_model: np.ndarray
    view_from_world: np.ndarray
    clip_from_view: np.ndarray
    camera: Camera
    settings: RenderSettings
    light: Light
    material: Material  # every material value, preset resolved (shading/material.py)
    shader: Shader
    mesh: MeshData
    light_marker: float = 0.0  # draw the viewer's light marker, at this size (1: full; 0: not at all)

    @property
    def clip_from_world(self) -> np.ndarray:
        return self.clip_from_view @ self.view_from_world

    @property
    def vertex_normals(self) -> np.ndarray:
        """(N, 3) the model-space vertex normals this frame interpolates: the weighted ones
        (geometry/tessellate.py) for per-pixel shading along the generatrices, otherwise
        the unit normals (Gouraud lights them at the vertices)."""
        mesh = self.mesh.mesh
        return mesh.interpolation_normals if self.settings.weighted_side_normals else mesh.normals

    @property
    def normal_field(self):
        """The mesh's normal field (geometry/normal_field.py: the torus hull's tube) where
        this frame evaluates it per pixel: with the smooth interpolation, as vertex_normals'
        weighted ones; None otherwise ("triangle" interpolates unit normals on every body,
        and shows the torus's crease too)."""
        return self.mesh.mesh.normal_field if self.settings.weighted_side_normals else None

    @property
    def samples(self) -> tuple[int, int]:
        """(width, height) in samples: the buffers' size."""
        k = self.settings.ssaa
        return self.width * k, self.height * k

    def tile(self, x0: int, y0: int, x1: int, y1: int) -> "Frame":
        """The part [x0, x1) x [y0, y1) of this frame's pixels, as a frame of its own that
        renders exactly as its part of the whole."""
        ndc_from_ndc = _ndc_from_tile(x0, y0, x1, y1, self.width, self.height)
        return replace(self, width=x1 - x0, height=y1 - y0, clip_from_view=ndc_from_ndc @ self.clip_from_view)


def _ndc_from_tile(x0, y0, x1, y1, width, height) -> np.ndarray:
    """Maps the NDC rectangle of window pixels [x0, x1) x [y0, y1) onto [-1, 1]^2 (applied
    to clip coordinates; row 3, w, is untouched)."""
    nx0, nx1 = 2.0 * x0 / width - 1.0, 2.0 * x1 / width - 1.0
    ny0, ny1 = 1.0 - 2.0 * y1 / height, 1.0 - 2.0 * y0 / height  # NDC y grows upwards
    m = np.eye(4)
    m[0, 0], m[0, 3] = 2.0 / (nx1 - nx0), -(nx1 + nx0) / (nx1 - nx0)
    m[1, 1], m[1, 3] = 2.0 / (ny1 - ny0), -(ny1 + ny0) / (ny1 - ny0)
    return m


def _light_of(scene) -> Light:
    return Light(*(np.asarray(scene[f"light.{k}"], float) for k in ("position", "ambient", "diffuse", "specular")))


def settings_of(scene) -> RenderSettings:
    """The scene's [render] table, typed (a builder: it reads the scene's keys)."""
    return RenderSettings(scene["render.mode"], INTERPOLATIONS.index(scene["render.shading"]),
                          scene["render.side_interpolation"], scene["render.tonemap"], float(scene["render.exposure"]),
                          bool(scene["render.cull"]), int(scene["render.ssaa"]), bool(scene["render.srgb"]),
                          np.asarray(scene["render.background"], float), scene["render.show"],
                          scene["render.show_scale"], bool(scene["render.legend"]))


def frame_from_scene(scene, data: MeshData, width: int | None = None, height: int | None = None,
                     light_marker: bool | float = False) -> Frame:
    """The frame of ``scene`` drawing ``data`` (its polyhedron, or any mesh), at the
    scene's size unless given. light_marker: draw the light's marker (a number scales its
    size: a frame drawn at half size to be shown enlarged draws it at 0.5); the depth range
    then also holds the light."""
    width = width or scene["render.width"]
    height = height or scene["render.height"]
    translation = np.asarray(scene["object.translation"], float)
    s = scene["object.scale"]
    rotation = Quaternion.from_euler_xyz(scene["object.rotation"]).matrix3()
    # Turn and scale about the body's centre, then place the centre at the translation:
    # translate(translation) @ scale(s) @ rotation @ translate(-centre), the first three
    # made at once. They are exactly s R and the translation (the products' other terms are
    # zeros; "+ 0.0" makes a -0 entry +0, as their sum does), and four small numpy products
    # cost more than the rest of the frame's set-up.
    placed = np.eye(4)
    placed[:3, :3] = s * rotation + 0.0
    placed[:3, 3] = translation
    world_from_model = placed @ translate(-data.centre)
    light = _light_of(scene)
    centre, radius = translation, s * data.radius
    if light_marker:  # the smallest sphere holding the body's sphere and the light
        gap = float(np.linalg.norm(light.position - centre))
        if gap > radius:
            new_radius = 0.5 * (gap + radius)
            centre = centre + (light.position - centre) * ((new_radius - radius) / gap)
            radius = new_radius
    camera = Camera.fitted(scene["camera.projection"], scene["camera.fov"], scene["camera.distance"],
                           centre, radius, width / height)
    material = _material_of(scene)
    shader = shader_for(material, light, camera.eye_world, camera.view_dir_world())
    return Frame(width, height, world_from_model, camera.view_from_world(), camera.clip_from_view(), camera,
                 settings_of(scene), light, material, shader, data,
                 (1.0 if light_marker is True else float(light_marker)))


# Scene.material() builds and validates a Material (40-70 us, 2-4% of a small frame);
# for the built-in models it is a function of the scene's material.* values alone, which
# change far less often than the frames (a drag, an animation), so the last one is kept
# with its values.
_MATERIAL_NAMES = tuple(name for name in SCHEMA if name.startswith("material."))
_last_material: tuple = ((), None)


def _frozen(value):
    """``value`` as a hashable equal-comparing key (lists and tables as tuples)."""
    if isinstance(value, (list, tuple)):
        return tuple(_frozen(v) for v in value)
    if isinstance(value, dict):
        return tuple(sorted((k, _frozen(v)) for k, v in value.items()))
    return type(value), value  # 1 and 1.0 and True stay apart


def _material_of(scene) -> Material:
    """scene.material(), the last one again while the scene's material values are the same."""
    global _last_material
    values = getattr(scene, "values", None)
    if values is None:
        return scene.material()
    key = tuple(_frozen(values.get(name)) for name in _MATERIAL_NAMES)
    # A user model's Material also holds its file's defaults, which an edit of the file
    # changes under the same keys: the file's text (its digest) is part of the key.
    if values.get("material.model") == "user":
        key += (user_model_stamp(values),)
    last_key, material = _last_material
    if material is None or key != last_key:
        material = scene.material()
        _last_material = (key, material)
    return material
