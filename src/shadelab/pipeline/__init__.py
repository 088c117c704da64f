"""shadelab's own rendering pipeline: no OpenGL, no Qt; renders headless anywhere.

The one way in: ``render_frame(frame, request) -> FrameResult`` (renderer.py), with the
Frame from ``Renderer.frame_for(scene)``; docs/architecture.md maps the modules."""
from .frame import Frame, Light, RenderSettings
from .renderer import FrameRequest, FrameResult, Renderer, render_frame

__all__ = ["Renderer", "Frame", "RenderSettings", "Light", "FrameRequest", "FrameResult", "render_frame"]
