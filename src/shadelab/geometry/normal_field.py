"""A surface whose normal is not an affine function of the point: the torus's tube.

On a quadric the gradient 2 A p + b is affine in p, so vertex attributes interpolated
linearly over a triangle can follow the normal; on the torus no vertex attributes can
(docs/bodies.md: "Why the torus creases"). Its normal is instead evaluated per pixel,
from the interpolated point p itself:

    g = p - c,   q = g - (g . a) a,   n(p) = g - R q / |q|

(c the centre, a the unit axis, R the major radius): the direction from the nearest point
of the tube's axis circle to p. At a point of the torus it is the outward normal, exactly;
at any other point p (the polyhedron's chord point, at most the tolerance inside) it is
the exact normal of the concentric torus through p, i.e. the true normal at the point
reached from p along the tube circle's radius: the point the shading tests carry p to.

A mesh with such a part carries a ``TorusTube`` (Mesh.normal_field): the field in model
space and which triangles it covers; the per-pixel pass (pipeline/normal_field.py) and
the frame record's plain-OpenGL redraw evaluate it; flat and Gouraud shading light
vertex normals, exact there, and never read it."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["TorusTube"]


@dataclass(frozen=True, eq=False)
class TorusTube:
    """The normal field of a torus's tube, model space."""

    centre: np.ndarray  # (3,) float64
    axis: np.ndarray  # (3,) float64, unit
    major_radius: float  # R: the axis circle's radius
    triangles: np.ndarray  # (T,) bool: the mesh's triangles on the tube

    def normals(self, x: np.ndarray) -> np.ndarray:
        """Unit normals n(x) / |n(x)| at points x (k, 3) (any point off the axis circle and
        the axis; the tube's points are)."""
        g = np.asarray(x, float) - self.centre
        q = g - np.outer(g @ self.axis, self.axis)
        n = g - self.major_radius * q / np.linalg.norm(q, axis=1, keepdims=True)
        return n / np.linalg.norm(n, axis=1, keepdims=True)

    def record(self) -> dict:
        """As the frame record holds it (plain JSON): kind, centre, axis, major_radius and
        the indices of the triangles on the tube."""
        return {"kind": "torus_tube", "centre": self.centre.tolist(), "axis": self.axis.tolist(),
                "major_radius": float(self.major_radius),
                "triangles": np.flatnonzero(self.triangles).tolist()}
