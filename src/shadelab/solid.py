"""The solid a scene describes: its body and its certified polyhedron."""
from __future__ import annotations

from .geometry import Mesh, TruncatedEllipticCone

__all__ = ["body_of", "mesh_of"]


def body_of(scene) -> TruncatedEllipticCone:
    return TruncatedEllipticCone(scene["body.a"], scene["body.b"], scene["body.height"], scene["body.plane"])


def mesh_of(scene) -> Mesh:
    return body_of(scene).tessellate(tolerance=scene["tessellation.tolerance"],
                                     segments=scene["tessellation.segments"])
