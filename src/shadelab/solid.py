"""The solid a scene describes: its body and its certified polyhedron (the one place that
builds them from the scene's keys)."""
from __future__ import annotations

from .geometry import Mesh, TruncatedEllipticCone

__all__ = ["body_of", "mesh_of"]


def body_of(scene) -> TruncatedEllipticCone:
    return TruncatedEllipticCone(scene["body.a"], scene["body.b"], scene["body.height"], scene["body.plane"])


def mesh_of(scene, body: TruncatedEllipticCone | None = None) -> Mesh:
    """The scene's polyhedron (of ``body`` if given: the scene's body, already built)."""
    body = body if body is not None else body_of(scene)
    return body.tessellate(tolerance=scene["tessellation.tolerance"], segments=scene["tessellation.segments"])
