"""Polygon edges as lines: clipped in homogeneous clip space, stepped along in the window,
and depth-tested against the filled surface.

A line pixel is visible when its depth is within ``bias`` of the z-buffer's, or when the
z-buffer there holds one of the two polygons the edge belongs to (so a visible edge on a
steeply inclined face is never eaten by depth rounding). Hidden edges fail both. Nothing
here knows the mesh is convex.
"""
from __future__ import annotations

import math

from numba import njit

from .framebuffer import store_rgb
from .setup import GUARD, ORIG

__all__ = ["draw_lines"]


@njit(cache=True, error_model="numpy", inline="always")
def _distance(k, p):
    if k == 0:
        return p[3] + p[2]
    if k == 1:
        return p[3] - p[2]
    if k == 2:
        return GUARD * p[3] + p[0]
    if k == 3:
        return GUARD * p[3] - p[0]
    if k == 4:
        return GUARD * p[3] + p[1]
    return GUARD * p[3] - p[1]


@njit(cache=True, error_model="numpy")
def _clip_segment(a, b):
    """Parametric range [t0, t1] of segment a-b (clip space) inside all six planes."""
    t0, t1 = 0.0, 1.0
    for k in range(6):
        da, db = _distance(k, a), _distance(k, b)
        if da < 0.0 and db < 0.0:
            return 1.0, 0.0
        if da < 0.0:
            t0 = max(t0, da / (da - db))
        elif db < 0.0:
            t1 = min(t1, da / (da - db))
    return t0, t1


@njit(cache=True, error_model="numpy")
def _to_window(a, b, t, width, height):
    w = a[3] + t * (b[3] - a[3])
    x = (a[0] + t * (b[0] - a[0])) / w
    y = (a[1] + t * (b[1] - a[1])) / w
    z = (a[2] + t * (b[2] - a[2])) / w
    return (x + 1.0) * 0.5 * width, (1.0 - y) * 0.5 * height, (z + 1.0) * 0.5


@njit(cache=True, error_model="numpy")
def _visible(px, py, z, face0, face1, bias, depth, vis_tri, tri_i, tri_poly):
    if z <= depth[py, px] + bias:
        return True
    t = vis_tri[py, px]
    if t < 0:
        return True
    o = tri_i[t, ORIG]
    if o < 0:
        o = -1 - o
    poly = tri_poly[o]
    return poly == face0 or poly == face1


@njit(cache=True, error_model="numpy", nogil=True)
def draw_lines(p_clip, segments, faces, thickness, depth_test, bias, depth, vis_tri, tri_i, tri_poly,
               target, rgb):
    """Draw segments (E, 2) of vertex indices into the frame (see store_rgb); faces (E, 2)
    are the polygons beside each segment (-1 for none). thickness in samples (the ssaa
    factor)."""
    height, width = depth.shape
    half = thickness // 2
    for e in range(segments.shape[0]):
        a, b = p_clip[segments[e, 0]], p_clip[segments[e, 1]]
        t0, t1 = _clip_segment(a, b)
        if t0 > t1:
            continue
        xa, ya, za = _to_window(a, b, t0, width, height)
        xb, yb, zb = _to_window(a, b, t1, width, height)
        steps = max(1, int(math.ceil(max(abs(xb - xa), abs(yb - ya)))))
        for s in range(steps + 1):
            f = s / steps
            cx = int(math.floor(xa + f * (xb - xa))) - half
            cy = int(math.floor(ya + f * (yb - ya))) - half
            z = za + f * (zb - za)  # z / w is affine along the projected line
            for dy in range(thickness):
                py = cy + dy
                if py < 0 or py >= height:
                    continue
                for dx in range(thickness):
                    px = cx + dx
                    if px < 0 or px >= width:
                        continue
                    if depth_test and not _visible(px, py, z, faces[e, 0], faces[e, 1], bias, depth,
                                                   vis_tri, tri_i, tri_poly):
                        continue
                    store_rgb(target, py, px, rgb[0], rgb[1], rgb[2])
