"""Bodies, their certified tessellation, the Mesh, and mesh export."""
from .cone import TruncatedEllipticCone
from .export import MESH_FORMATS, MeshForm, PbrMaterial, export_mesh
from .mesh import Mesh
from .tessellate import MAX_SEGMENTS, tessellate

__all__ = ["TruncatedEllipticCone", "Mesh", "tessellate", "export_mesh", "MeshForm", "PbrMaterial", "MESH_FORMATS",
           "MAX_SEGMENTS"]
