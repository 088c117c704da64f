"""4x4 homogeneous matrices, column-vector convention: p' = M @ p, so
``clip_from_model = clip_from_view @ view_from_world @ world_from_model`` reads
right to left. Angles in degrees. Projections follow OpenGL: NDC in [-1, 1]^3,
the camera looking down its -Z axis."""
from __future__ import annotations

import math

import numpy as np

from .vectors import normalized

__all__ = ["scale", "translate", "look_at", "perspective", "orthographic", "window_from_ndc"]


def scale(factor: float) -> np.ndarray:
    """Uniform scale about the origin."""
    return np.diag([factor, factor, factor, 1.0])


def translate(offset) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = offset
    return m


def look_at(eye, target, up=(0.0, 1.0, 0.0)) -> np.ndarray:
    """view_from_world: the eye at the origin looking down -Z, ``up`` towards +Y."""
    eye, target, up = (np.asarray(v, dtype=float) for v in (eye, target, up))
    forward = normalized(target - eye)  # scaled first: an eye 1e-30 from the target is fine
    right = normalized(_cross(forward, up))
    true_up = _cross(right, forward)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = right, true_up, -forward
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b of two 3-vectors (np.cross costs ten times as much for one pair, every frame)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def perspective(fov_y_degrees: float, aspect: float, near: float, far: float) -> np.ndarray:
    """clip_from_view, as gluPerspective: z_ndc = -1 at the near plane, +1 at the far one."""
    f = 1.0 / math.tan(math.radians(fov_y_degrees) / 2.0)
    # 2 far near / (near - far) as 2 near * (far / (near - far)): far * near alone
    # overflows (or underflows) where the planes are 1e160 (1e-160) away.
    return np.array([
        [f / aspect, 0, 0, 0],
        [0, f, 0, 0],
        [0, 0, (far + near) / (near - far), 2.0 * near * (far / (near - far))],
        [0, 0, -1, 0],
    ], dtype=float)


def orthographic(left: float, right: float, bottom: float, top: float, near: float, far: float) -> np.ndarray:
    """clip_from_view, as glOrtho."""
    return np.array([
        [2.0 / (right - left), 0, 0, -(right + left) / (right - left)],
        [0, 2.0 / (top - bottom), 0, -(top + bottom) / (top - bottom)],
        [0, 0, -2.0 / (far - near), -(far + near) / (far - near)],
        [0, 0, 0, 1],
    ], dtype=float)


def window_from_ndc(x_ndc, y_ndc, z_ndc, width, height):
    """Window coordinates of NDC (x, y, z) (scalars or arrays; numba compiles it too):
    x_w = (x + 1) / 2 * width, y_w = (1 - y) / 2 * height (row 0 at the top),
    z_w = (z + 1) / 2 in [0, 1]. Pixel centres are at half-integers. The one definition
    of this mapping: set-up, lines, the light marker and the viewer all use it."""
    return (x_ndc + 1.0) * 0.5 * width, (1.0 - y_ndc) * 0.5 * height, (z_ndc + 1.0) * 0.5
