"""Buffers of one frame, and the resolve: supersample average, optional sRGB, 8 bits."""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

__all__ = ["Framebuffer", "resolve", "store_rgb"]


class Framebuffer:
    """Depth, visibility and colour buffers of (height, width) samples, reused while the
    size stays the same.

    Colours go straight to 8 bits when nothing is left to do with them (one sample per
    pixel, linear output): ``direct``. Otherwise they are kept as float32 in ``colour``
    for the resolve (supersample average, sRGB encoding)."""

    def __init__(self, width: int, height: int):
        self.width, self.height = width, height
        self.depth = np.empty((height, width), np.float32)
        self.vis_tri = np.empty((height, width), np.int32)
        self.vis_l1 = np.empty((height, width), np.float32)
        self.vis_l2 = np.empty((height, width), np.float32)
        self._colour = None
        self.direct = True
        self.image = None

    def begin(self, direct: bool) -> None:
        """Start a frame: a fresh 8-bit image (the caller keeps it), float colour if needed."""
        self.direct = direct
        if direct:
            self.image = np.empty((self.height, self.width, 3), np.uint8)
        elif self._colour is None:
            self._colour = np.empty((self.height, self.width, 3), np.float32)

    @property
    def colour(self) -> np.ndarray:
        """Float colour (the resolve's input); a 1 x 1 placeholder in direct frames."""
        return self._colour if not self.direct else _PLACEHOLDER_F

    @property
    def target(self) -> np.ndarray:
        """The 8-bit image (direct frames); a 1 x 1 placeholder otherwise."""
        return self.image if self.direct else _PLACEHOLDER_U8

    def fill(self, rgb: np.ndarray) -> None:
        if self.direct:
            self.image[:] = np.floor(np.clip(rgb, 0, 1) * 255 + 0.5).astype(np.uint8)
        else:
            self._colour[:] = rgb

    def finish(self, k: int, srgb: bool) -> np.ndarray:
        return self.image if self.direct else resolve(self._colour, k, srgb)


_PLACEHOLDER_F = np.zeros((1, 1, 3), np.float32)
_PLACEHOLDER_U8 = np.zeros((1, 1, 3), np.uint8)


@njit(cache=True, error_model="numpy", inline="always")
def store_rgb(colour, image, direct, y, x, r, g, b):
    """Write one sample: quantised to 8 bits (direct) or kept as float for the resolve."""
    if direct:
        image[y, x, 0] = np.uint8(min(max(r, 0.0), 1.0) * 255.0 + 0.5)
        image[y, x, 1] = np.uint8(min(max(g, 0.0), 1.0) * 255.0 + 0.5)
        image[y, x, 2] = np.uint8(min(max(b, 0.0), 1.0) * 255.0 + 0.5)
    else:
        colour[y, x, 0], colour[y, x, 1], colour[y, x, 2] = r, g, b


@njit(cache=True, error_model="numpy", inline="always")
def _encode_srgb(x):
    """IEC 61966-2-1 sRGB transfer function for x in [0, 1]."""
    if x <= 0.0031308:
        return 12.92 * x
    return 1.055 * x ** (1.0 / 2.4) - 0.055


@njit(cache=True, error_model="numpy", parallel=True, nogil=True)
def _resolve(colour, k, srgb, out):
    height, width = out.shape[0], out.shape[1]
    inv = 1.0 / (k * k)
    for y in prange(height):
        for x in range(width):
            for c in range(3):
                acc = 0.0
                for dy in range(k):
                    for dx in range(k):
                        acc += colour[y * k + dy, x * k + dx, c]
                v = min(max(acc * inv, 0.0), 1.0)  # averaged in linear light
                if srgb:
                    v = _encode_srgb(v)
                out[y, x, c] = np.uint8(math.floor(v * 255.0 + 0.5))


def resolve(colour: np.ndarray, k: int, srgb: bool) -> np.ndarray:
    """(H k, W k, 3) float32 in [0, 1] -> (H, W, 3) uint8, box-filtered k x k."""
    out = np.empty((colour.shape[0] // k, colour.shape[1] // k, 3), np.uint8)
    _resolve(colour, k, srgb, out)
    return out
