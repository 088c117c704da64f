"""shadelab: see how a lit, tessellated solid comes to look the way it does."""
from .errors import SceneError
from .geometry import MAX_SEGMENTS, Mesh, TruncatedEllipticCone, export_mesh
from .pipeline import Renderer
from .scene import Scene

__all__ = ["SceneError", "Scene", "Renderer", "TruncatedEllipticCone", "Mesh", "export_mesh", "MAX_SEGMENTS"]
__version__ = "0.1.0"
