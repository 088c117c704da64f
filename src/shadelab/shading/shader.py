"""The Shader a Frame carries: the model's parameter block and its kernels, chosen here so
that the pipeline never decodes a model."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .models import kernel_key, pack_params, shade_samples
from .specialise import call_keyed

__all__ = ["Shader", "shader_for"]


@dataclass(frozen=True, eq=False)
class Shader:
    """key: the row kernel's compile-time key (models.kernel_key); params: the block."""

    key: str
    params: np.ndarray

    def shade_rows(self, n: np.ndarray, p: np.ndarray, out: np.ndarray) -> None:
        """The row kernel over n, p (3, k) unit normals and world points into out (3, k)."""
        call_keyed(shade_samples, 0, self.key, self.params, n.shape[1], n, p, out)

    def lit_points(self, normals: np.ndarray, points: np.ndarray, flip: bool = False) -> np.ndarray:
        """Colours before tone mapping, (3, k), of points (k, 3) with unit normals (k, 3),
        negated if flip: the point kernel (flat polygons, Gouraud vertices) is the row kernel."""
        n = np.ascontiguousarray(-normals.T if flip else normals.T, dtype=np.float64)
        out = np.empty_like(n)
        self.shade_rows(n, np.ascontiguousarray(points.T, dtype=np.float64), out)
        return out


def shader_for(material, light, eye_world, view_dir_world=None) -> Shader:
    """The shader of a Material lit by ``light``, seen from the eye."""
    return Shader(kernel_key(material), pack_params(material, light, eye_world, view_dir_world))
