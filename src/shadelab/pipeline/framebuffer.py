"""Buffers of one frame, and the resolve: supersample average, optional sRGB, 8 bits."""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

__all__ = ["Framebuffer", "resolve"]


class Framebuffer:
    """Depth, visibility and colour buffers of (height, width) samples, reused while the
    size stays the same."""

    def __init__(self, width: int, height: int):
        self.width, self.height = width, height
        self.depth = np.empty((height, width), np.float32)
        self.vis_tri = np.empty((height, width), np.int32)
        self.vis_l1 = np.empty((height, width), np.float32)
        self.vis_l2 = np.empty((height, width), np.float32)
        self.colour = np.empty((height, width, 3), np.float32)


@njit(cache=True, inline="always")
def _encode_srgb(x):
    """IEC 61966-2-1 sRGB transfer function for x in [0, 1]."""
    if x <= 0.0031308:
        return 12.92 * x
    return 1.055 * x ** (1.0 / 2.4) - 0.055


@njit(cache=True, parallel=True, nogil=True)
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
