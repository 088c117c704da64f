"""The shader contract: what the pipeline calls to light a frame, and all it knows of a model.

A Frame carries a Shader (``shader_for``: the material lit by the light, seen from the
eye). The pipeline (pipeline/) calls only these, and never decodes the model, its
parameter block or its kernel key:

- ``lit_points(normals, points, flip)``: (3, k) colours before the tone map, float64
  (flat polygons, Gouraud vertices);
- ``term_points(normals, points)``: (N_TERM_ROWS, k) terms as TERM_ROWS lays them out,
  float64 (the float buffers of flat and Gouraud frames, the probe; ``term_rows_key``);
- ``eye``: where the float32 pass puts its origin, and ``single_params(origin, scale)``:
  the float32 parameter block in that frame (world points p as (p - origin) * scale);
- ``lit_entry`` and ``terms_entry``: addresses of C functions
  ``void f(float32 *params, int64 count, float32 *normals, float32 *points, float32 *out,
  int64 width)`` lighting ``count`` samples of (3, width) float32 normals and points into
  (3, width) colours or (N_TERM_ROWS, width) terms; the per-pixel pass and the float
  buffers' read-back call them through ``call_rows``, compiled once for every shader.
- ``has_terms``: whether D, F and G exist (else the float buffers hold 0 there and their
  ``has_terms`` flag is false; the term kernels' own NaN never leaves pipeline/buffers.py).

The four built-in models are one Shader each, made from the parameter block and the
keyed row kernels of models.py and term_kernel.py (entry points: entry_points.py). A
fifth shader, a student's model file (issue #34), plugs in by being another object with
these members: compile its S (and D, F, G) with numba into two cfuncs of the signature
above (entry_points._SOURCE shows how one is made), give its own parameter block and
``single_params``, and have ``shader_for`` return it for its material. Nothing in
pipeline/ changes.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .entry_points import call_rows, lit_entry, terms_entry
from .models import CHOSEN_KEY, EYE, KERNEL_KEYS, LIGHT, N_PARAMS, kernel_key, pack_params, shade_samples
from ..jit.specialise import call_keyed
from .term_kernel import N_TERM_ROWS, TERM_ROWS, shade_terms

__all__ = ["Shader", "shader_for", "term_rows_key", "built_in_key", "built_in_lit_entry", "BUILT_IN_KEYS", "PARAMS_LENGTH", "call_rows", "N_TERM_ROWS", "TERM_ROWS", "LIGHT_FAR"]

# A light this far (in the float32 frame's units: times the body's reach) is taken as
# this far: its direction from any vertex then changes by under 1e-12 rad, far below
# float32's 6e-8, and its squared distance (1e24) stays finite in float32.
LIGHT_FAR = 1e12


@dataclass(frozen=True, eq=False)
class Shader:
    """A built-in model's shader. key: the row kernel's compile-time key
    (models.kernel_key); params: the float64 parameter block (models.pack_params);
    has_terms: the model has D, F and G (Cook-Torrance)."""

    key: str
    params: np.ndarray
    has_terms: bool = False

    def lit_points(self, normals: np.ndarray, points: np.ndarray, flip: bool = False) -> np.ndarray:
        """(3, k) colours before tone mapping of points (k, 3) with unit normals (k, 3),
        negated if flip: the row kernel over them."""
        n = np.ascontiguousarray(-normals.T if flip else normals.T, dtype=np.float64)
        out = np.empty_like(n)
        call_keyed(shade_samples, 0, self.key, self.params, n.shape[1], n,
                   np.ascontiguousarray(points.T, dtype=np.float64), out)
        return out

    def term_points(self, normals: np.ndarray, points: np.ndarray) -> np.ndarray:
        """(N_TERM_ROWS, k) terms (TERM_ROWS) of points (k, 3) with unit normals (k, 3)."""
        n = np.ascontiguousarray(normals.T, dtype=np.float64)
        out = np.empty((N_TERM_ROWS, n.shape[1]))
        call_keyed(shade_terms, 0, term_rows_key(self.key), self.params, n.shape[1], n,
                   np.ascontiguousarray(points.T, dtype=np.float64), out)
        return out

    @property
    def eye(self) -> np.ndarray:
        """(3,) the eye, world space: the float32 pass's origin."""
        return np.array(self.params[EYE:EYE + 3], np.float64)

    def single_params(self, origin: np.ndarray, scale: float) -> np.ndarray:
        """The float32 block in the frame where world points p are (p - origin) * scale
        (l and v are the same unit vectors there: only the rounding changes)."""
        light = (self.params[LIGHT:LIGHT + 3] - origin) * scale
        distance = float(np.linalg.norm(light))
        if distance > LIGHT_FAR:
            light *= LIGHT_FAR / distance
        out = self.params.astype(np.float32)
        out[EYE:EYE + 3] = (self.params[EYE:EYE + 3] - origin) * scale
        out[LIGHT:LIGHT + 3] = light
        return out

    @cached_property
    def lit_entry(self) -> int:
        """The float32 row kernel's C entry point (3 rows out)."""
        return lit_entry(self.key)

    @cached_property
    def terms_entry(self) -> int:
        """The float32 term kernel's C entry point (N_TERM_ROWS rows out)."""
        return terms_entry(self.key)


def term_rows_key(key: str) -> str:
    """The key of the float64 term kernel ``Shader.term_points`` runs for a row kernel's
    ``key``: Cook-Torrance's composition with its terms chosen from the parameter block at
    run time (models.CHOSEN_KEY, the scalar path's), one compile for all 24 choices of D,
    G, F and normalisation; the other models' own key. Its rows are few (flat polygons'
    centroids, Gouraud's vertices, the probe's point) and no image is made of them: the
    colour is ``lit_points``' keyed kernel, and the per-pixel terms the keyed float32
    ``terms_entry``. Keyed per choice they were 24 compiles of 0.6-0.9 CPU-s each (2-core
    VM); the chosen terms cost the float64 rows about a seventh more time a sample."""
    return CHOSEN_KEY if key.startswith("cook_torrance/") else key


def shader_for(material, light, eye_world, view_dir_world=None) -> Shader:
    """The shader of a Material lit by ``light``, seen from the eye (``view_dir_world``:
    the direction towards the viewer of an orthographic camera); model "user": the
    model file's (usermodel/shader.py), with these same members."""
    if material.model == "user":
        from ..usermodel.shader import user_shader

        return user_shader(material, light, eye_world, view_dir_world)
    return Shader(kernel_key(material), pack_params(material, light, eye_world, view_dir_world),
                  material.has_microfacet_terms)


# What a second process may compile ahead of a cold first frame (pipeline/prefill.py), told
# through the contract so that pipeline/ still never reads the models' module: the built-in
# shaders' row-kernel keys and the length of their parameter block (single_params').
BUILT_IN_KEYS = KERNEL_KEYS
PARAMS_LENGTH = N_PARAMS


def built_in_key(material) -> str | None:
    """The row-kernel key of a built-in model's shader (``Shader.key``); None for a model
    file, whose kernels are compiled when it is loaded."""
    return None if material.model == "user" else kernel_key(material)


def built_in_lit_entry(key: str) -> int:
    """The float32 row kernel's C entry point of the built-in shader keyed ``key``
    (``Shader.lit_entry`` without a parameter block: the companion compiles it ahead)."""
    return lit_entry(key)
