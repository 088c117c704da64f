"""The light marker the viewer draws into a frame: a disc at the light, depth-tested
against the z-buffer, and a line from the light down to the origin (dimmed where the
body hides it), so the light's place in 3D can be read."""
from __future__ import annotations

import numpy as np
from numba import njit

from ..linalg import window_from_ndc
from .framebuffer import store_rgb
from .lines import LineStyle, draw_lines
from .vertex_stage import to_clip

__all__ = ["draw_light_marker"]

_MARKER_RGB = np.array([1.0, 0.85, 0.2], np.float32)


@njit(cache=True, error_model="numpy", nogil=True)
def _disc(target, depth, cx, cy, z, radius, rgb, rgb_hidden):
    height, width = depth.shape
    r = int(radius) + 1
    for y in range(max(0, int(cy) - r), min(height, int(cy) + r + 1)):
        for x in range(max(0, int(cx) - r), min(width, int(cx) + r + 1)):
            dx, dy = x + 0.5 - cx, y + 0.5 - cy
            if dx * dx + dy * dy > radius * radius:
                continue
            hidden = z > depth[y, x]
            c = rgb_hidden if hidden else rgb
            # A dark rim, a fifth of the radius (1.5 of 7 pixels at full size): a fixed 1.5 made
            # the whole disc rim, a black square, in a frame drawn at a quarter size.
            if dx * dx + dy * dy > (radius * (1.0 - 1.5 / 7.0)) ** 2 and not hidden:
                store_rgb(target, y, x, 0.0, 0.0, 0.0)
            else:
                store_rgb(target, y, x, c[0], c[1], c[2])


def draw_light_marker(frame, fb, tri_i) -> None:
    """Draw the marker into the frame's buffers (samples: ssaa times the pixels), its disc
    scaled by frame.light_marker."""
    k = frame.settings.ssaa
    light = frame.light.position
    points = np.stack([light, np.zeros(3)])
    p_clip = to_clip(frame.clip_from_world, points)
    faces = np.full((1, 2), -1, np.int64)
    # The guide line: drawn depth-tested over a fainter copy, so its hidden part reads as hidden.
    faint = (0.45 * _MARKER_RGB).astype(np.float32)
    seg = np.array([[0, 1]], np.int64)
    empty = np.zeros(1, np.int64)
    draw_lines(p_clip, seg, faces, LineStyle(k, False, 0.0, faint), fb.vis, tri_i, empty, fb.target)
    draw_lines(p_clip, seg, faces, LineStyle(k, True, 0.0, _MARKER_RGB), fb.vis, tri_i, empty, fb.target)
    c = p_clip[0]
    if c[3] <= 0 or not (-c[3] <= c[2] <= c[3]):
        return  # the light is behind the eye or outside the depth range
    x, y, z = window_from_ndc(c[0] / c[3], c[1] / c[3], c[2] / c[3], fb.width, fb.height)
    _disc(fb.target, fb.depth, x, y, z, 7.0 * k * frame.light_marker, _MARKER_RGB, faint)
