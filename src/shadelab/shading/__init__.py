"""Lighting: the microfacet terms, the four models with their row kernels, presets."""
from .material import Material
from .shader import Shader, shader_for

__all__ = ["Material", "Shader", "shader_for"]
