"""The Shader of a user model (shading/shader.py's contract): the model file's compiled
row kernels (compiled.py) over a parameter block that is the built-in block
(models.pack_params: eye, light, intensities, reflectances) followed by the file's
parameters in PARAMETERS' order. ``eye`` and ``single_params`` are the built-in
Shader's own (the block starts the same way)."""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..shading.models import pack_params
from ..shading.shader import Shader
from ..shading.term_kernel import N_TERM_ROWS
from .compiled import CompiledModel, compiled_model
from .model_file import read_model_file

__all__ = ["UserShader", "user_shader", "user_params", "compiled_for"]


def compiled_for(material) -> CompiledModel:
    """The compiled model of a Material whose model is "user", checked over the grid at
    its parameter values (UserModelError otherwise)."""
    made = compiled_model(read_model_file(material.user_model))
    made.check_directions(material.user_values())
    return made


_LAMBERT: dict = {}  # Material -> the same material as Lambert (made once, not every frame: 26 us)


def _as_lambert(material):
    twin = _LAMBERT.get(material)
    if twin is None:
        if len(_LAMBERT) > 64:
            _LAMBERT.clear()
        twin = _LAMBERT[material] = material.with_model("lambert")
    return twin


def user_params(material, made: CompiledModel, light, eye_world, view_dir_world=None) -> np.ndarray:
    """The block: pack_params' (the material as if Lambert: S is the file's), then the
    file's parameters (the material's values, else the file's defaults)."""
    base = pack_params(_as_lambert(material), light, eye_world, view_dir_world)
    values = material.user_values()
    extra = [values.get(p.name, p.default) for p in made.source.model.parameters]
    return np.concatenate([base, np.asarray(extra, np.float64)])


@dataclass(frozen=True, eq=False)
class UserShader(Shader):
    """A model file's shader: ``made`` is its CompiledModel."""

    made: CompiledModel = None

    def lit_points(self, normals: np.ndarray, points: np.ndarray, flip: bool = False) -> np.ndarray:
        n = np.ascontiguousarray(-normals.T if flip else normals.T, dtype=np.float64)
        out = np.empty_like(n)
        self.made.kernels64["lit_rows"](self.params, n.shape[1], n,
                                        np.ascontiguousarray(points.T, dtype=np.float64), out)
        return out

    def term_points(self, normals: np.ndarray, points: np.ndarray) -> np.ndarray:
        n = np.ascontiguousarray(normals.T, dtype=np.float64)
        out = np.empty((N_TERM_ROWS, n.shape[1]))
        self.made.kernels64["terms_rows"](self.params, n.shape[1], n,
                                          np.ascontiguousarray(points.T, dtype=np.float64), out)
        return out

    def not_finite_points(self, normals: np.ndarray, points: np.ndarray) -> np.ndarray:
        """(k,) bool: where lit_points draws the error colour (the file's S not finite
        where n.l > 0), from the kernel's own test, not from the colour."""
        n = np.ascontiguousarray(normals.T, dtype=np.float64)
        out = np.empty(n.shape[1])
        self.made.kernels64["bad_rows"](self.params, n.shape[1], n, np.ascontiguousarray(points.T, dtype=np.float64),
                                        out)
        return out > 0.0

    @cached_property
    def lit_entry(self) -> int:
        return self.made.lit_cfunc.address

    @cached_property
    def terms_entry(self) -> int:
        return self.made.terms_cfunc.address


_LAST: list = [None]  # [(key, UserShader)], one tuple: read whole by each thread (the viewer's two)


def _light_key(light) -> tuple:
    get = light.get if isinstance(light, dict) else (lambda k: getattr(light, k))
    return tuple(np.asarray(get(k), np.float64).tobytes() for k in ("position", "ambient", "diffuse", "specular"))


def user_shader(material, light, eye_world, view_dir_world=None) -> UserShader:
    """shading.shader_for's answer for model "user": the last one again for the same
    compiled file, material, light and eye (a drag turns the body, not the light or the
    eye: the block is the same; made anew it cost a frame 20-100 us, 1-2% of it)."""
    made = compiled_for(material)
    key = (made, material, _light_key(light), np.asarray(eye_world, np.float64).tobytes(),
           None if view_dir_world is None else np.asarray(view_dir_world, np.float64).tobytes())
    last = _LAST[0]
    if last is not None and last[0] == key:
        return last[1]
    shader = UserShader("user", user_params(material, made, light, eye_world, view_dir_world),
                        made.source.model.has_terms, made)
    _LAST[0] = (key, shader)
    return shader
