"""Lighting: the microfacet terms, the four models with their row kernels, presets."""
from .shader import Shader, shader_for

__all__ = ["Shader", "shader_for"]
