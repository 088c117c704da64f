"""Unit quaternions for the object's orientation (no gimbal lock), read and written as
X/Y/Z angles in degrees: R = Rz(z) Ry(y) Rx(x), i.e. X applied first, about fixed axes."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Quaternion"]


@dataclass(frozen=True)
class Quaternion:
    """w + x i + y j + z k, kept at unit length."""

    w: float = 1.0
    x: float = 0.0
    y: float = 0.0
    z: float = 0.0

    @classmethod
    def from_axis_angle(cls, axis, degrees: float) -> "Quaternion":
        return cls(*_axis_angle(axis, degrees))

    @classmethod
    def from_euler_xyz(cls, angles) -> "Quaternion":
        x, y, z = angles
        # In plain tuples (the same operations as the methods'): seven frozen Quaternions
        # cost 40-50 us of every frame's set-up.
        qx = _axis_angle((1, 0, 0), x)
        qy = _axis_angle((0, 1, 0), y)
        qz = _axis_angle((0, 0, 1), z)
        return cls(*_product(_product(qz, qy), qx))

    def __mul__(self, o: "Quaternion") -> "Quaternion":
        """Hamilton product: (self * o) rotates by o first, then by self."""
        return Quaternion(*_product((self.w, self.x, self.y, self.z), (o.w, o.x, o.y, o.z)))

    def normalized(self) -> "Quaternion":
        return Quaternion(*_normalized(self.w, self.x, self.y, self.z))

    def matrix3(self) -> np.ndarray:
        w, x, y, z = self.w, self.x, self.y, self.z
        return np.array([
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ])

    def matrix(self) -> np.ndarray:
        m = np.eye(4)
        m[:3, :3] = self.matrix3()
        return m

    def to_euler_xyz(self) -> tuple[float, float, float]:
        """Angles (x, y, z) in degrees with R = Rz Ry Rx; y in [-90, 90]. At y = +-90
        (gimbal lock of the angles, not of the quaternion) x is set to 0."""
        r = self.matrix3()
        sy = -r[2, 0]
        if abs(sy) >= 1.0 - 1e-12:
            y = math.copysign(90.0, sy)
            x = 0.0
            z = math.degrees(math.atan2(-r[0, 1], r[1, 1]))
        else:
            y = math.degrees(math.asin(sy))
            x = math.degrees(math.atan2(r[2, 1], r[2, 2]))
            z = math.degrees(math.atan2(r[1, 0], r[0, 0]))
        return x, y, z


def _normalized(w: float, x: float, y: float, z: float) -> tuple[float, float, float, float]:
    n = math.sqrt(w ** 2 + x ** 2 + y ** 2 + z ** 2)
    if n == 0.0 or not math.isfinite(n):
        return 1.0, 0.0, 0.0, 0.0
    return w / n, x / n, y / n, z / n


def _axis_angle(axis, degrees: float) -> tuple[float, float, float, float]:
    # Plain floats, not numpy: three of these make every frame's orientation, and
    # np.asarray with np.linalg.norm took 10-30 us of the frame's set-up each.
    x, y, z = float(axis[0]), float(axis[1]), float(axis[2])
    n = math.sqrt(x * x + y * y + z * z)
    if n == 0.0 or not math.isfinite(degrees):
        return 1.0, 0.0, 0.0, 0.0
    half = math.radians(degrees) / 2.0
    s = math.sin(half) / n
    return _normalized(math.cos(half), x * s, y * s, z * s)


def _product(a, b) -> tuple[float, float, float, float]:
    """The Hamilton product a * b, normalised."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return _normalized(aw * bw - ax * bx - ay * by - az * bz,
                       aw * bx + ax * bw + ay * bz - az * by,
                       aw * by - ax * bz + ay * bw + az * bx,
                       aw * bz + ax * by - ay * bx + az * bw)
