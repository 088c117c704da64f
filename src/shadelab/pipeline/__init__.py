"""shadelab's own rendering pipeline: no OpenGL, no Qt; renders headless anywhere."""
from .renderer import Frame, Renderer

__all__ = ["Renderer", "Frame"]
