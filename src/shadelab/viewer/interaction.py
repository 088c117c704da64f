"""Mouse gestures as geometry, without Qt: the arcball, the roll, and moving things in
the view plane. View space here is world space turned to the screen: x right, y up,
z towards the viewer (the camera sits on +Z and looks at the origin)."""
from __future__ import annotations

import math

import numpy as np

from ..linalg import Quaternion

__all__ = ["sphere_point", "arcball", "roll", "view_plane_delta"]


def sphere_point(x: float, y: float, width: int, height: int) -> np.ndarray:
    """The point of the unit sphere under window pixel (x, y) (row 0 at the top); the
    sphere fills the smaller side of the window. Outside it, the nearest rim point."""
    radius = 0.5 * min(width, height)
    u = (x - 0.5 * width) / radius
    v = (0.5 * height - y) / radius
    d2 = u * u + v * v
    if d2 <= 1.0:
        return np.array([u, v, math.sqrt(1.0 - d2)])
    d = math.sqrt(d2)
    return np.array([u / d, v / d, 0.0])


def arcball(p0: np.ndarray, p1: np.ndarray) -> Quaternion:
    """The rotation taking sphere point p0 to p1 (so the surface follows the cursor)."""
    axis = np.cross(p0, p1)
    s = float(np.linalg.norm(axis))
    if s < 1e-12:
        return Quaternion()
    return Quaternion.from_axis_angle(axis, math.degrees(math.atan2(s, float(np.dot(p0, p1)))))


def roll(x0: float, y0: float, x1: float, y1: float, width: int, height: int) -> Quaternion:
    """Rotation about the view axis by the angle the cursor turned about the window centre
    (counter-clockwise on screen is positive about +Z)."""
    cx, cy = 0.5 * width, 0.5 * height
    a0 = math.atan2(cy - y0, x0 - cx)
    a1 = math.atan2(cy - y1, x1 - cx)
    return Quaternion.from_axis_angle((0.0, 0.0, 1.0), math.degrees(a1 - a0))


def view_plane_delta(dx_pixels: float, dy_pixels: float, depth: float, fov_degrees: float, height: int,
                     projection: str, distance: float) -> np.ndarray:
    """World displacement that moves a point at view ``depth`` by (dx, dy) window pixels."""
    reach = distance if projection == "orthographic" or depth <= 1e-6 else depth
    per_pixel = 2.0 * reach * math.tan(math.radians(fov_degrees) / 2.0) / height
    return np.array([dx_pixels * per_pixel, -dy_pixels * per_pixel, 0.0])
