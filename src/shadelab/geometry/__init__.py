"""Bodies, their certified tessellation, the Mesh, and mesh export.

The export names (export.py: glTF, PLY, OBJ writers) are imported when first used."""
from .cone import TruncatedEllipticCone
from .mesh import Mesh
from .tessellate import MAX_SEGMENTS, tessellate

__all__ = ["TruncatedEllipticCone", "Mesh", "tessellate", "export_mesh", "MeshForm", "PbrMaterial", "MESH_FORMATS",
           "MAX_SEGMENTS"]

_EXPORT = ("MESH_FORMATS", "MeshForm", "PbrMaterial", "export_mesh")


def __getattr__(name: str):
    if name in _EXPORT:
        from . import export

        return getattr(export, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
