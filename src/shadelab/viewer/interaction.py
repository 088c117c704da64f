"""Mouse gestures as geometry, without Qt: the arcball, the roll, and moving things in
the view plane. View space here is world space turned to the screen: x right, y up,
z towards the viewer (the camera sits on +Z and looks at the origin)."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..linalg import Quaternion

__all__ = ["sphere_point", "arcball", "roll", "view_plane_delta", "View", "scale_limits", "zoomed", "framing_scale"]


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


# Zoom keeps the body's bounding sphere between these on-screen diameters, and in front of
# the eye: its near side at least _FRONT_GAP of the way from the eye to its centre.
MIN_DIAMETER_PX = 8.0
MAX_DIAMETER_VIEWPORTS = 3.0  # times the viewport's larger side
_FRONT_GAP = 0.1


@dataclass(frozen=True)
class View:
    """What the camera makes of a sphere: the scene's camera and the viewport in pixels."""

    distance: float  # eye to the origin, along +Z
    fov_degrees: float  # vertical
    projection: str
    width_px: int
    height_px: int

    @classmethod
    def of(cls, scene, width_px: int, height_px: int) -> "View":
        return cls(scene["camera.distance"], scene["camera.fov"], scene["camera.projection"], width_px, height_px)

    @property
    def tan_half(self) -> float:
        return math.tan(math.radians(self.fov_degrees) / 2.0)

    def diameter_px(self, radius: float, depth: float) -> float:
        """On-screen diameter of a sphere of ``radius`` whose centre is ``depth`` in front
        of the eye (perspective: of its silhouette cone, exact; orthographic: 2r scaled)."""
        if self.projection == "orthographic":
            t = radius / self.distance
        else:
            t = radius / math.sqrt(max(depth * depth - radius * radius, 1e-300))  # tan of the half-angle
        return t / self.tan_half * self.height_px


def scale_limits(radius_model: float, depth: float, view: View) -> tuple[float, float]:
    """(smallest, largest) object.scale for which the body's bounding sphere (``radius_model``
    at scale 1, centre ``depth`` in front of the eye) is at least MIN_DIAMETER_PX across, at
    most MAX_DIAMETER_VIEWPORTS viewports across, and wholly in front of the eye."""
    biggest = MAX_DIAMETER_VIEWPORTS * max(view.width_px, view.height_px)
    # Both diameters grow monotonically with the radius: solve each for it in closed form.
    k = view.height_px / view.tan_half  # diameter_px = k * t, t = r / sqrt(d^2 - r^2) or r / distance

    def radius_for(diameter):
        t = diameter / k
        if view.projection == "orthographic":
            return t * view.distance
        return depth * t / math.sqrt(1.0 + t * t)

    lo = radius_for(MIN_DIAMETER_PX)
    hi = min(radius_for(biggest), (1.0 - _FRONT_GAP) * depth) if depth > 0 else radius_for(biggest)
    return lo / radius_model, max(lo, hi) / radius_model


def zoomed(scale: float, notches: float, limits: tuple[float, float]) -> float:
    """Scale after ``notches`` wheel notches (x1.1 each), kept within ``limits``. A scale
    already outside them (typed in the panel) is never pulled in by the wheel turned the
    other way: the wheel only refuses to go further out of bounds."""
    lo, hi = limits
    new = scale * 1.1 ** notches
    if notches > 0:
        return min(new, max(scale, hi))
    return max(new, min(scale, lo))


def framing_scale(radius_model: float, view: View, fill: float = 0.85) -> float:
    """object.scale at which the body's bounding sphere, centred at the origin, spans
    ``fill`` of the viewport's smaller extent (Home: frame the body)."""
    aspect = view.width_px / view.height_px
    # Half-extent of the view at the origin's depth, as tan of the half-angle, along the
    # narrower side: the sphere must fit there.
    t = fill * view.tan_half * min(1.0, aspect)
    if view.projection == "orthographic":
        return t * view.distance / radius_model
    return view.distance * t / math.sqrt(1.0 + t * t) / radius_model  # silhouette half-angle atan(t)
