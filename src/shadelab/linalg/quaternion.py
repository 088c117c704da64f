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
        # Plain floats, not numpy: three of these make every frame's orientation, and
        # np.asarray with np.linalg.norm took 10-30 us of the frame's set-up each.
        x, y, z = float(axis[0]), float(axis[1]), float(axis[2])
        n = math.sqrt(x * x + y * y + z * z)
        if n == 0.0 or not math.isfinite(degrees):
            return cls()
        half = math.radians(degrees) / 2.0
        s = math.sin(half) / n
        return cls(math.cos(half), x * s, y * s, z * s).normalized()

    @classmethod
    def from_euler_xyz(cls, angles) -> "Quaternion":
        x, y, z = angles
        qx = cls.from_axis_angle((1, 0, 0), x)
        qy = cls.from_axis_angle((0, 1, 0), y)
        qz = cls.from_axis_angle((0, 0, 1), z)
        return qz * qy * qx

    def __mul__(self, o: "Quaternion") -> "Quaternion":
        """Hamilton product: (self * o) rotates by o first, then by self."""
        return Quaternion(
            self.w * o.w - self.x * o.x - self.y * o.y - self.z * o.z,
            self.w * o.x + self.x * o.w + self.y * o.z - self.z * o.y,
            self.w * o.y - self.x * o.z + self.y * o.w + self.z * o.x,
            self.w * o.z + self.x * o.y - self.y * o.x + self.z * o.w,
        ).normalized()

    def normalized(self) -> "Quaternion":
        n = math.sqrt(self.w ** 2 + self.x ** 2 + self.y ** 2 + self.z ** 2)
        if n == 0.0 or not math.isfinite(n):
            return Quaternion()
        return Quaternion(self.w / n, self.x / n, self.y / n, self.z / n)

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
