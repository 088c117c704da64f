"""shadelab's own rendering pipeline: no OpenGL, no Qt; renders headless anywhere."""
from .frame import Frame, Light, RenderSettings
from .renderer import Renderer

__all__ = ["Renderer", "Frame", "RenderSettings", "Light"]
