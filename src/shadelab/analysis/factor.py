"""The specular factor S exactly as the renderer computes it: the one place where
analysis/ touches shading/.

Everything here goes through the renderer's own scalar kernel
(``shading.models.specular_factor`` on the parameter block of ``pack_params``), so a
lobe or an albedo curve is the S of the pixels, not a second implementation of the
formulas. The surface frame is fixed: n = +z, directions are unit vectors in that frame.
If shading/ changes its entry point, only ``_s`` and ``material_params`` change.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..shading.material import Material
from ..shading.models import pack_params, specular_factor

__all__ = ["material_params", "s_at", "s_many"]

# pack_params needs a light and an eye; S itself only reads the material part of the
# block (the directions are passed explicitly), so any placeholder values do.
_NO_LIGHT = {"position": (0.0, 0.0, 1.0), "ambient": (0.0,) * 3, "diffuse": (0.0,) * 3, "specular": (1.0,) * 3}


def material_params(material) -> np.ndarray:
    """The renderer's parameter block for a Material (``Scene.material()``); a mapping of
    its fields (a frame record's material table) is made into one, validated. A model
    file's block (model "user") is usermodel/analysis.py's."""
    if not isinstance(material, Material):
        material = Material.of(material)
    if material.model == "user":
        from ..usermodel.analysis import analysis_params

        return analysis_params(material)
    return pack_params(material, _NO_LIGHT, (0.0, 0.0, 1.0))


# Not inlined: the albedo and lobe kernels then share one compiled copy (compiling the
# renderer's Cook-Torrance into each of them tripled the first-run compile time).
@njit(cache=True, error_model="numpy")
def _s(params, lx, ly, lz, vx, vy, vz):
    """S for unit l and v about the normal n = +z: the renderer's kernel, nothing else."""
    return specular_factor(params, 0.0, 0.0, 1.0, lx, ly, lz, vx, vy, vz)


@njit(cache=True, error_model="numpy")
def s_at(params, lx, ly, lz, vx, vy, vz):
    """One S (the scalar entry point, for tests and probes)."""
    return _s(params, lx, ly, lz, vx, vy, vz)


@njit(cache=True, error_model="numpy", nogil=True)
def _s_rows(params, l, v, out):
    for i in range(l.shape[0]):
        out[i] = _s(params, l[i, 0], l[i, 1], l[i, 2], v[i, 0], v[i, 1], v[i, 2])


def s_many(params: np.ndarray, l: np.ndarray, v: np.ndarray, material=None) -> np.ndarray:
    """S for (k, 3) arrays of unit l and v (n = +z); ``material`` of model "user": its
    model file's S (usermodel/analysis.py), else the built-in kernel's."""
    l = np.ascontiguousarray(l, dtype=np.float64)
    v = np.ascontiguousarray(v, dtype=np.float64)
    out = np.empty(l.shape[0])
    rows = _s_rows
    if material is not None and material.model == "user":
        from ..usermodel.analysis import user_kernel

        rows = user_kernel(_s_rows, material)
    rows(params, l, v, out)
    return out
