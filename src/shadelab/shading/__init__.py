"""Lighting: the microfacet terms, the four models with their row kernels, presets.

``Shader`` and ``shader_for`` (shader.py, which defines kernels) are imported when first
used: the scene reads ``shading.material`` and ``shading.presets`` without numba."""
from .material import Material

__all__ = ["Material", "Shader", "shader_for"]


def __getattr__(name: str):
    if name in ("Shader", "shader_for"):
        from . import shader

        return getattr(shader, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
