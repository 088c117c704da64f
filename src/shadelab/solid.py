"""The solid a scene describes: its body and its certified polyhedron (the one place that
builds them from the scene's keys)."""
from __future__ import annotations

from .geometry import Mesh
from .geometry.bodies import build_body

__all__ = ["body_of", "body_key", "mesh_of", "cone_of"]

_BODY_KEYS = ("body.kind", "body.a", "body.b", "body.height", "body.plane", "body.planes", "body.angle",
              "body.sides", "body.cut", "body.file")


def body_of(scene):
    """The scene's body: a geometry.ConvexBody (or MeshBody for body.kind = "mesh")."""
    return build_body({name: _get(scene, name) for name in _BODY_KEYS})


def body_key(scene) -> tuple | None:
    """What ``body_of(scene)`` depends on, as a hashable tuple (lists made tuples), or None
    for a mesh file's body, which depends on the file's contents too."""
    if _get(scene, "body.kind") == "mesh":
        return None
    return tuple(_frozen(_get(scene, name)) for name in _BODY_KEYS)


def _frozen(value):
    return tuple(map(_frozen, value)) if isinstance(value, (list, tuple)) else value


def _get(scene, name):
    try:
        return scene[name]
    except KeyError:  # a mapping of checked values leaves optional keys out
        return None


def mesh_of(scene, body=None) -> Mesh:
    """The scene's polyhedron (of ``body`` if given: the scene's body, already built)."""
    body = body if body is not None else body_of(scene)
    return body.tessellate(tolerance=scene["tessellation.tolerance"], segments=scene["tessellation.segments"])


def cone_of(scene):
    """The scene's truncated elliptic cone in the first version's terms (TruncatedEllipticCone:
    its rims, mu, cap normal), for code written against that body (grading variant 1).
    SceneError where the scene's body is not such a cone (another kind, or a plane the
    general body accepts but that does not cross every generatrix)."""
    from .errors import SceneError
    from .geometry import TruncatedEllipticCone

    if _get(scene, "body.kind") != "truncated_elliptic_cone" or _get(scene, "body.planes"):
        raise SceneError("body.kind: this needs the lab's truncated elliptic cone (body.kind = "
                         "\"truncated_elliptic_cone\" without body.planes)")
    return TruncatedEllipticCone(scene["body.a"], scene["body.b"], scene["body.height"], scene["body.plane"])
