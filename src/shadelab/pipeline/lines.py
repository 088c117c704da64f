"""Polygon edges as lines: clipped in homogeneous clip space, anti-aliased in the window
(coverage-weighted), and depth-tested against the filled surface.

A line pixel is visible when its depth is within ``bias`` of the z-buffer's, or when the
z-buffer there holds one of the two polygons the edge belongs to (so a visible edge on a
steeply inclined face is never eaten by depth rounding). Hidden edges fail both. Nothing
here knows the mesh is convex.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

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


@njit(cache=True, error_model="numpy", inline="always")
def _box_overlap(centre, lo, hi):
    """Length of [centre - 1/2, centre + 1/2] inside [lo, hi]: a one-pixel box filter."""
    return max(0.0, min(centre + 0.5, hi) - max(centre - 0.5, lo))


@njit(cache=True, error_model="numpy", inline="always")
def _blend(colour, image, direct, y, x, alpha, rgb):
    """The line over what is there, by coverage alpha, in linear light (the direct image
    holds linear 8-bit values)."""
    if direct:
        for c in range(3):
            v = image[y, x, c] / 255.0
            image[y, x, c] = np.uint8(min(max(v + alpha * (rgb[c] - v), 0.0), 1.0) * 255.0 + 0.5)
    else:
        for c in range(3):
            colour[y, x, c] += alpha * (rgb[c] - colour[y, x, c])


@njit(cache=True, error_model="numpy", nogil=True)
def draw_lines(p_clip, segments, faces, thickness, depth_test, bias, depth, vis_tri, tri_i, tri_poly,
               colour, image, direct, rgb):
    """Draw segments (E, 2) of vertex indices into the frame, anti-aliased; faces (E, 2)
    are the polygons beside each segment (-1 for none). thickness: the line's width in
    samples (the ssaa factor, so one output pixel).

    Each line is a rectangle ``thickness`` wide along the segment, prefiltered with a
    one-sample box: a sample's coverage is the overlap of the box around its centre with
    the rectangle, across the line times along it (separable), and the line is blended
    over the frame by that coverage. Lines that crowd together (side edges near a
    silhouette) so add up to what they really cover instead of each painting whole
    samples. Every sample is visited once per segment and depth-tested at its foot on
    the segment."""
    height, width = depth.shape
    half_width = 0.5 * thickness
    for e in range(segments.shape[0]):
        a, b = p_clip[segments[e, 0]], p_clip[segments[e, 1]]
        t0, t1 = _clip_segment(a, b)
        if t0 > t1:
            continue
        xa, ya, za = _to_window(a, b, t0, width, height)
        xb, yb, zb = _to_window(a, b, t1, width, height)
        dx, dy = xb - xa, yb - ya
        length = math.sqrt(dx * dx + dy * dy)
        if length < 1e-9:
            continue
        ux, uy = dx / length, dy / length
        major_x = abs(dx) >= abs(dy)
        # Along the major axis, the samples whose centres lie within the rectangle's reach;
        # across it, those within (half width + half a sample) of the line, measured
        # perpendicularly, which is that much / cos(angle) along the minor axis.
        slope = dy / dx if major_x else dx / dy
        cos_angle = abs(ux) if major_x else abs(uy)
        reach = (half_width + 0.5) / cos_angle
        lo_major = min(xa, xb) if major_x else min(ya, yb)
        hi_major = max(xa, xb) if major_x else max(ya, yb)
        m0 = int(math.floor(lo_major - reach))
        m1 = int(math.ceil(hi_major + reach))
        for m in range(m0, m1 + 1):
            mc = m + 0.5
            minor_at = (ya + (mc - xa) * slope) if major_x else (xa + (mc - ya) * slope)
            n0 = int(math.floor(minor_at - reach - 0.5))
            n1 = int(math.ceil(minor_at + reach - 0.5))
            for nn in range(n0, n1 + 1):
                px, py = (m, nn) if major_x else (nn, m)
                if px < 0 or px >= width or py < 0 or py >= height:
                    continue
                cx, cy = px + 0.5 - xa, py + 0.5 - ya
                along = cx * ux + cy * uy
                across = -cx * uy + cy * ux
                alpha = _box_overlap(across, -half_width, half_width) * _box_overlap(along, 0.0, length)
                if alpha <= 0.0:
                    continue
                f = min(max(along / length, 0.0), 1.0)
                z = za + f * (zb - za)  # z / w is affine along the projected line
                if depth_test and not _visible(px, py, z, faces[e, 0], faces[e, 1], bias, depth,
                                               vis_tri, tri_i, tri_poly):
                    continue
                _blend(colour, image, direct, py, px, alpha, rgb)
