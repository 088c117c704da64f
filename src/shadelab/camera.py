"""The camera: the eye on +Z looking at the origin, its view and projection matrices,
and near/far planes fitted to the object's bounding sphere."""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from .linalg import look_at, orthographic, perspective

__all__ = ["Camera", "fit_near_far"]

# The near plane never comes closer than this fraction of the far one: depth precision
# in float32 NDC falls off as far / near grows.
_NEAR_FLOOR = 1e-4
# ... nor further than this fraction of far short of it: a body 1e-20 the size of its
# distance would otherwise give near == far in floating point (and a division by zero).
# A body that thin in depth is far below a pixel in size, so nothing visible is lost.
_SEPARATION = 1e-6


def fit_near_far(distance_to_centre: float, radius: float) -> tuple[float, float]:
    """Planes that enclose the bounding sphere with a 5% margin, the near one kept in front
    of the eye (a body around or behind the eye is clipped, never mirrored). Every floor is
    relative to the frame's own size, so any scale of the scene gives 0 < near < far."""
    reach = 1.05 * radius
    size = max(abs(distance_to_centre), reach)
    far = max(distance_to_centre + reach, _SEPARATION * size)
    near = max(distance_to_centre - reach, _NEAR_FLOOR * far)
    return min(near, far * (1.0 - _SEPARATION)), far


@functools.lru_cache(maxsize=64)
def _view_from_world(distance: float) -> np.ndarray:
    """The view matrix of the eye at (0, 0, distance): the same frame after frame while the
    distance stays, and look_at's small numpy steps took 0.1-0.2 ms of every frame's set-up."""
    m = look_at((0.0, 0.0, distance), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0))
    m.setflags(write=False)  # callers get copies
    return m


@dataclass(frozen=True)
class Camera:
    projection: str  # "perspective" | "orthographic"
    fov: float  # vertical, degrees
    distance: float  # eye at (0, 0, distance), world units
    near: float
    far: float
    aspect: float

    @classmethod
    def fitted(cls, projection: str, fov: float, distance: float, centre_world, radius_world: float,
               aspect: float) -> "Camera":
        """The camera with near and far planes around the sphere (centre, radius), world units."""
        # Only depth along the view axis matters for the planes.
        near, far = fit_near_far(distance - float(centre_world[2]), radius_world)
        return cls(projection, fov, distance, near, far, aspect)

    @property
    def eye_world(self) -> np.ndarray:
        return np.array([0.0, 0.0, self.distance])

    def view_from_world(self) -> np.ndarray:
        return _view_from_world(self.distance).copy()

    def clip_from_view(self) -> np.ndarray:
        if self.projection == "perspective":
            return perspective(self.fov, self.aspect, self.near, self.far)
        # Orthographic frames what the perspective camera sees at the target's distance.
        half_h = self.distance * math.tan(math.radians(self.fov) / 2.0)
        half_w = half_h * self.aspect
        return orthographic(-half_w, half_w, -half_h, half_h, self.near, self.far)

    def view_dir_world(self):
        """Orthographic: the constant unit direction towards the viewer; perspective: None."""
        return np.array([0.0, 0.0, 1.0]) if self.projection == "orthographic" else None
