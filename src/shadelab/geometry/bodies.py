"""The lab's bodies in their own words, each built as one ConvexBody (or read from a mesh
file): what ``body.kind`` and the other body keys of a scene mean, and the presets.

Every plane a scene gives, in ``body.planes``, keeps A x + B y + C z + D <= 0: its normal
(A, B, C) points out of the kept part. ``body.plane`` (scene files of the first version)
keeps the side that does not hold the cone's apex.
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import SceneError
from .convex_body import ConvexBody
from .ellipsoid import Ellipsoid
from .projective import HyperboloidSheet, Paraboloid
from .quadric import EllipticCone, EllipticCylinder

__all__ = ["KINDS", "PRESETS", "build_body", "MAX_PLANES", "MAX_SIDES"]

MAX_PLANES = 64
MAX_SIDES = 256

# body.kind -> what it is, in the lab's words (the schema's doc and the docs say these).
KINDS = {
    "truncated_elliptic_cone": "right elliptic cone (base semi-axes a, b, apex at height) cut by body.plane "
                               "(the side without the apex is kept)",
    "cone": "right elliptic cone: base semi-axes a, b in z = 0, apex at z = height",
    "cone_sector": "sector of the elliptic cone, body.angle degrees wide (at most 180) about the axis",
    "cylinder": "right elliptic cylinder: semi-axes a, b, from z = 0 to z = height",
    "cylinder_sector": "sector of the elliptic cylinder, body.angle degrees wide (at most 180)",
    "prism": "right prism: base a regular body.sides-gon inscribed in the ellipse a, b, height",
    "pyramid": "pyramid: base a regular body.sides-gon inscribed in the ellipse a, b, apex at height",
    "ellipsoid": "ellipsoid of semi-axes a, b, height / 2 about the origin (a sphere where they are equal), "
                 "cut by body.planes",
    "spherical_segment": "segment of the sphere of radius a: the part below z = body.cut (a plane across it)",
    "ellipsoid_segment": "segment of the ellipsoid a, b, height / 2: the part below z = body.cut",
    "paraboloid_segment": "elliptic paraboloid z >= (x/a)^2 + (y/b)^2 up to z = height, cut by body.planes",
    "truncated_hyperboloid": "one sheet of the two-sheet hyperboloid (z/c)^2 - (x/a)^2 - (y/b)^2 >= 1 "
                             "(c = body.cut, its vertex height) up to z = height, cut by body.planes",
    "torus_hull": "convex hull of the torus of major radius a and tube radius b (axis z): two discs and "
                  "the outer half of the torus, cut by body.planes",
    "polyhedron": "convex polyhedron given by body.planes only",
    "mesh": "any mesh file (body.file: OBJ, PLY, STL, glTF), drawn as it is",
}

# One per lab variant: the body keys each sets (explicit keys given with it override).
PRESETS = {
    "truncated_elliptic_cone": {"body.kind": "truncated_elliptic_cone", "body.a": 1.0, "body.b": 0.6,
                                "body.height": 2.0, "body.plane": (0.0, 0.3, 1.0, -1.2)},
    "cone_sector": {"body.kind": "cone_sector", "body.a": 1.0, "body.b": 1.0, "body.height": 1.6,
                    "body.angle": 120.0},
    "cylinder_sector": {"body.kind": "cylinder_sector", "body.a": 1.0, "body.b": 1.0, "body.height": 1.2,
                        "body.angle": 150.0},
    "elliptic_cylinder": {"body.kind": "cylinder", "body.a": 1.0, "body.b": 0.6, "body.height": 1.5,
                          "body.planes": ((0.0, 0.5, 1.0, -1.5),)},
    "sphere": {"body.kind": "ellipsoid", "body.a": 1.0, "body.b": 1.0, "body.height": 2.0},
    "spherical_segment": {"body.kind": "spherical_segment", "body.a": 1.0, "body.cut": 0.4},
    "ellipsoid_segment": {"body.kind": "ellipsoid_segment", "body.a": 1.2, "body.b": 0.8, "body.height": 1.4,
                          "body.cut": 0.3},
    "paraboloid_segment": {"body.kind": "paraboloid_segment", "body.a": 0.8, "body.b": 0.6, "body.height": 1.5},
    "truncated_hyperboloid": {"body.kind": "truncated_hyperboloid", "body.a": 0.5, "body.b": 0.5,
                              "body.height": 2.0, "body.cut": 0.8},
    "torus_hull": {"body.kind": "torus_hull", "body.a": 1.0, "body.b": 0.35},
    "prism": {"body.kind": "prism", "body.a": 1.0, "body.b": 1.0, "body.height": 1.2, "body.sides": 6},
    "pyramid": {"body.kind": "pyramid", "body.a": 1.0, "body.b": 1.0, "body.height": 1.5, "body.sides": 4},
    "truncated_pyramid": {"body.kind": "pyramid", "body.a": 1.0, "body.b": 1.0, "body.height": 2.0,
                          "body.sides": 5, "body.planes": ((0.0, 0.0, 1.0, -1.0),)},
}


def _sector_planes(angle_deg: float) -> list[tuple[float, float, float, float]]:
    """The two half-spaces through the z axis that keep angles in [-angle/2, angle/2]
    about +x (measured in the base plane)."""
    h = math.radians(angle_deg) / 2.0
    return [(-math.sin(h), math.cos(h), 0.0, 0.0), (-math.sin(h), -math.cos(h), 0.0, 0.0)]


def _polygon_planes(a, b, sides, height=None):
    """Side planes of the prism (height None: vertical) or pyramid (apex at height) over
    the regular polygon (a cos, b sin)(2 pi k / sides)."""
    t = 2 * math.pi * np.arange(sides + 1) / sides
    corners = np.stack([a * np.cos(t), b * np.sin(t), np.zeros_like(t)], axis=1)
    out = []
    for p0, p1 in zip(corners[:-1], corners[1:]):
        up = np.array([0.0, 0.0, 1.0]) if height is None else np.array([0.0, 0.0, height]) - p0
        n = np.cross(p1 - p0, up)
        n /= np.linalg.norm(n)
        out.append((*n, -float(n @ p0)))
    return out


def _legacy_plane(plane, h) -> tuple[float, ...]:
    """body.plane as a kept half-space: the side not holding the apex (0, 0, h)."""
    A, B, C, D = plane
    largest = max(abs(c) for c in plane)
    if largest == 0 or math.hypot(A, B, C) == 0:
        raise SceneError(f"body.plane = {list(plane)!r}: is degenerate (A = B = C = 0)")
    A, B, C, D = (c / largest for c in plane)
    f_apex = C * h + D
    if abs(f_apex) <= 1e-12 * (abs(C * h) + abs(D)):
        f_origin = D
        if abs(f_origin) <= 1e-12 * max(abs(A), abs(B), abs(C), abs(D)):
            raise SceneError(f"body.plane = {list(plane)!r}: contains the axis, so neither side is the one "
                             "without the apex; give the side to keep in body.planes instead")
        sign = -1.0 if f_origin > 0 else 1.0  # keep the base centre's side
        return tuple(sign * c for c in (A, B, C, D))
    sign = 1.0 if f_apex > 0 else -1.0  # f(apex) > 0 after the sign: the apex is cut away
    return tuple(sign * c for c in (A, B, C, D))


def _legacy_refusal(plane, h, error: SceneError) -> SceneError:
    """The refusal of a truncated_elliptic_cone, in terms of its body.plane."""
    A, B, C, D = plane
    where = ""
    if C != 0 and A == 0 and B == 0:
        z = -D / C
        where = " (it lies above the apex)" if z >= h else (" (it lies below the base)" if z <= 0 else "")
    reason = str(error).split(": ", 1)[1] if ": " in str(error) else str(error)
    return SceneError(f"body.plane = {list(plane)!r}: the side without the apex{where}: {reason}")


def build_body(values) -> ConvexBody:
    """The body a scene's values describe (``values`` maps "body.kind" etc. to validated values)."""
    kind = values["body.kind"]
    a, b, h = values["body.a"], values["body.b"], values["body.height"]
    planes = [tuple(p) for p in values.get("body.planes") or ()]
    words = kind.replace("_", " ")
    base, top = (0.0, 0.0, -1.0, 0.0), (0.0, 0.0, 1.0, -h)
    if kind == "mesh":
        from .mesh_body import MeshBody

        return MeshBody(values.get("body.file"))
    if kind in ("truncated_elliptic_cone", "cone", "cone_sector"):
        extra = []
        if kind == "truncated_elliptic_cone":
            extra = [_legacy_plane(values["body.plane"], h)]
        elif kind == "cone_sector":
            extra = _sector_planes(values["body.angle"])
            words = f"cone sector of {values['body.angle']:g} degrees"
        try:
            return ConvexBody(EllipticCone(a, b, h), [base] + extra + planes, kind, words)
        except SceneError as error:
            if kind != "truncated_elliptic_cone" or planes:
                raise
            raise _legacy_refusal(values["body.plane"], h, error) from None
    if kind in ("cylinder", "cylinder_sector"):
        extra = _sector_planes(values["body.angle"]) if kind == "cylinder_sector" else []
        if kind == "cylinder_sector":
            words = f"cylinder sector of {values['body.angle']:g} degrees"
        return ConvexBody(EllipticCylinder(a, b), [base, top] + extra + planes, kind, words)
    if kind in ("ellipsoid", "spherical_segment", "ellipsoid_segment"):
        c = h / 2.0
        if kind == "spherical_segment":
            b, c = a, a
        extra = []
        if kind != "ellipsoid":
            cut = values["body.cut"]
            extra = [(0.0, 0.0, 1.0, -cut)]
            words = f"{words} below z = {cut:g}"
        return ConvexBody(Ellipsoid(a, b, c), extra + planes, kind, words)
    if kind == "torus_hull":
        from .torus_hull import TorusHull

        return TorusHull(a, b, planes)
    if kind == "paraboloid_segment":
        return ConvexBody(Paraboloid(a, b), [top] + planes, kind, f"paraboloid segment up to z = {h:g}")
    if kind == "truncated_hyperboloid":
        c = values["body.cut"]
        if not 0 < c < h:
            raise SceneError(f"body.cut = {c!r}: the hyperboloid's vertex height must lie between 0 and "
                             f"body.height = {h!r}")
        return ConvexBody(HyperboloidSheet(a, b, c), [top] + planes, kind,
                          f"hyperboloid sheet from its vertex z = {c:g} up to z = {h:g}")
    if kind == "prism":
        n = values["body.sides"]
        return ConvexBody(None, [base, top] + _polygon_planes(a, b, n) + planes, kind, f"{n}-sided prism")
    if kind == "pyramid":
        n = values["body.sides"]
        return ConvexBody(None, [base] + _polygon_planes(a, b, n, h) + planes, kind, f"{n}-sided pyramid")
    if kind == "polyhedron":
        if len(planes) < 4:
            raise SceneError(f"body.planes = {len(planes)} planes: a polyhedron (body.kind = \"polyhedron\") "
                             "needs at least 4")
        return ConvexBody(None, planes, kind, "polyhedron")
    raise SceneError(f"body.kind = {kind!r}: unknown")
