"""Polygon edges as lines: clipped in homogeneous clip space, anti-aliased in the window
(coverage-weighted), and depth-tested against the filled surface.

A line pixel is visible when its depth is within ``bias`` of the z-buffer's, or when the
z-buffer there holds one of the two polygons the edge belongs to (so a visible edge on a
steeply inclined face is never eaten by depth rounding). Hidden edges fail both. Nothing
here knows the mesh is convex.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ..jit.specialise import call_fast
from .framebuffer import to_8bit
from .setup import ORIG, plane_distance, window_xyz
from .work_queue import run_shared, take

__all__ = ["draw_lines", "LineStyle"]


class LineStyle(NamedTuple):
    thickness: int  # the line's width in samples (the ssaa factor: one output pixel)
    depth_test: bool  # tested against the filled surface (not for wireframe)
    bias: float  # window-depth slack of the test
    rgb: np.ndarray  # (3,) float32 display colour


@njit(cache=True, error_model="numpy")
def _clip_segment(a, b):
    """Parametric range [t0, t1] of segment a-b (clip space) inside all six planes."""
    t0, t1 = 0.0, 1.0
    for k in range(6):
        da = plane_distance(k, a[0], a[1], a[2], a[3])
        db = plane_distance(k, b[0], b[1], b[2], b[3])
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
    return window_xyz((a[0] + t * (b[0] - a[0])) / w, (a[1] + t * (b[1] - a[1])) / w, (a[2] + t * (b[2] - a[2])) / w,
                      width, height)


@njit(cache=True, error_model="numpy")
def _visible(px, py, z, face0, face1, bias, vis, tri_i, tri_poly):
    if z <= vis.depth[py, px] + bias:
        return True
    t = vis.tri[py, px]
    if t < 0:
        return True
    if face0 < 0 and face1 < 0:
        # A line of no polygon (the light marker's guide): depth alone. Its caller passes
        # no polygon table, which must not be read (unchecked, it read past its end, and
        # the marker flickered with whatever memory lay there).
        return False
    o = tri_i[t, ORIG]
    if o < 0:
        o = -1 - o
    poly = tri_poly[o]
    return poly == face0 or poly == face1


@njit(cache=True, error_model="numpy")
def _box_overlap(centre, lo, hi):
    """Length of [centre - 1/2, centre + 1/2] inside [lo, hi]: a one-pixel box filter."""
    return max(0.0, min(centre + 0.5, hi) - max(centre - 0.5, lo))


@njit(cache=True, error_model="numpy")
def _blend(target, y, x, alpha, rgb, levels):
    """The line over what is there, by coverage alpha, in linear light (the direct image
    holds linear 8-bit values). Stays in [0, 1]: a convex combination of two colours in it."""
    image, colour = target.image, target.colour
    if target.direct:  # in levels, alpha in 1/256ths: v + alpha (line - v), rounded
        a = np.int32(alpha * 256.0 + 0.5)
        for c in range(3):
            v = np.int32(image[y, x, c])
            image[y, x, c] = np.uint8(v + (((np.int32(levels[c]) - v) * a + 128) >> 8))
    else:
        for c in range(3):
            colour[y, x, c] += alpha * (rgb[c] - colour[y, x, c])


@njit(cache=True, error_model="numpy")
def _draw_segment(w, row_lo, row_hi, face0, face1, style, vis, tri_i, tri_poly, target, levels):
    """One anti-aliased segment between window points w = (xa, ya, za, xb, yb, zb), only
    into rows [row_lo, row_hi)."""
    xa, ya, za, xb, yb, zb = w[0], w[1], w[2], w[3], w[4], w[5]
    half_width, depth_test, bias, rgb = 0.5 * style.thickness, style.depth_test, style.bias, style.rgb
    width = vis.depth.shape[1]
    dx, dy = xb - xa, yb - ya
    length = math.sqrt(dx * dx + dy * dy)
    if length < 1e-9:
        return
    ux, uy = dx / length, dy / length
    major_x = abs(dx) >= abs(dy)
    # Walk the major axis. In each column (row, for a steep line) the line spans
    # half_width / cos(angle) either side of its centre along the minor axis, and a
    # sample's coverage across the line is the overlap of its own unit interval with that
    # span: the exact area of the sample under the line's two edges wherever they cross it
    # (a trapezoid's area is its height at the middle), and a column's samples add up to
    # exactly the span, so a line is equally bright at every angle and sub-pixel position.
    if major_x:
        ma, na, slope, cos_angle, lo, hi = xa, ya, dy / dx, abs(ux), min(xa, xb), max(xa, xb)
    else:
        ma, na, slope, cos_angle, lo, hi = ya, xa, dx / dy, abs(uy), min(ya, yb), max(ya, yb)
    span = half_width / cos_angle
    reach = span + 0.5  # along the minor axis, from the line's centre to the farthest covered sample centre
    lo, hi = lo - reach, hi + reach
    if major_x:
        if abs(slope) > 1e-12:  # only the columns whose samples can fall in the band's rows
            c0 = xa + (row_lo - reach - ya) / slope
            c1 = xa + (row_hi + reach - ya) / slope
            lo, hi = max(lo, min(c0, c1)), min(hi, max(c0, c1))
        elif not (row_lo - reach <= ya <= row_hi + reach):
            return
    else:
        lo, hi = max(lo, row_lo - 0.5), min(hi, row_hi + 0.5)
    m_first, m_last = (0, width - 1) if major_x else (row_lo, row_hi - 1)
    n_first, n_last = (row_lo, row_hi - 1) if major_x else (0, width - 1)
    m0 = max(int(math.floor(lo)), m_first)
    m1 = min(int(math.ceil(hi)), m_last)
    # Moving one sample along the minor axis moves the foot along the line by the
    # direction's minor component.
    along_step = uy if major_x else ux
    along_m = ux if major_x else uy
    along_n0 = (0.5 - xa) * ux + (0.5 - ya) * uy  # the foot of sample (0, 0)
    for m in range(m0, m1 + 1):
        minor_at = na + (m + 0.5 - ma) * slope
        n0 = max(int(math.floor(minor_at - reach - 0.5)), n_first)
        n1 = min(int(math.ceil(minor_at + reach - 0.5)), n_last)
        offset = n0 + 0.5 - minor_at
        along = along_n0 + m * along_m + n0 * along_step
        for n in range(n0, n1 + 1):
            alpha = _box_overlap(offset, -span, span) * _box_overlap(along, 0.0, length)
            if alpha > 0.0:
                px, py = (m, n) if major_x else (n, m)
                visible = True
                if depth_test:
                    z = za + min(max(along / length, 0.0), 1.0) * (zb - za)  # z / w is affine along the line
                    visible = _visible(px, py, z, face0, face1, bias, vis, tri_i, tri_poly)
                if visible:
                    _blend(target, py, px, alpha, rgb, levels)
            offset += 1.0
            along += along_step


def draw_lines(p_clip, segments, faces, style, vis, tri_i, tri_poly, target) -> None:
    """Draw segments (E, 2) of vertex indices into the frame (framebuffer.Target),
    anti-aliased and, if style.depth_test, tested against the visibility buffer; faces
    (E, 2) are the polygons beside each segment (-1 for none); tri_i the set-up triangles,
    tri_poly the polygon of each mesh triangle.

    Each line is a rectangle ``thickness`` wide along the segment; a sample's coverage is
    its area under the rectangle (across the line: exact where the line's edges cross the
    sample, see _draw_segment; at the two ends, times a one-sample box along the line),
    and the line is blended over the frame by that coverage. Lines that crowd together (side edges near a
    silhouette) so add up to what they really cover instead of each painting whole
    samples. Every sample is visited once per segment and depth-tested at its foot on
    the segment.

    Bands of rows are drawn in parallel (work_queue.run_shared), each with every segment
    in order, so a sample's blends happen in the same order whatever the number of threads."""
    height, width = vis.depth.shape
    windows, levels = call_fast(_line_windows, p_clip, segments, style.rgb, width, height)
    bands = min(height, 64)
    run_shared(_draw_bands, bands, bands, windows, levels, faces, style, vis, tri_i, tri_poly, target)


@njit(cache=True, error_model="numpy", nogil=True)
def _line_windows(p_clip, segments, rgb, width, height):
    """(windows (E, 6): each segment's clipped ends in the window, NaN first where it is
    wholly outside; levels: the line colour in 8-bit levels, for direct frames)."""
    count = segments.shape[0]
    windows = np.empty((count, 6))
    for e in range(count):
        a, b = p_clip[segments[e, 0]], p_clip[segments[e, 1]]
        t0, t1 = _clip_segment(a, b)
        if t0 > t1:
            windows[e, 0] = np.nan  # wholly outside
            continue
        windows[e, 0], windows[e, 1], windows[e, 2] = _to_window(a, b, t0, width, height)
        windows[e, 3], windows[e, 4], windows[e, 5] = _to_window(a, b, t1, width, height)
    levels = np.empty(3, np.int32)
    for c in range(3):
        levels[c] = np.int32(to_8bit(rgb[c]))
    return windows, levels


@njit(cache=True, error_model="numpy", nogil=True)
def _draw_band(band, bands, windows, levels, faces, style, vis, tri_i, tri_poly, target):
    """Every segment into rows [band * height // bands, (band + 1) * height // bands)."""
    height = vis.depth.shape[0]
    thickness = style.thickness
    row_lo = band * height // bands
    row_hi = (band + 1) * height // bands
    for e in range(windows.shape[0]):
        w = windows[e]
        if math.isnan(w[0]):
            continue
        if max(w[1], w[4]) < row_lo - 2.0 * thickness or min(w[1], w[4]) > row_hi + 2.0 * thickness:
            continue  # the segment keeps well clear of the band (its reach is under 2 widths)
        _draw_segment(w, row_lo, row_hi, faces[e, 0], faces[e, 1], style, vis, tri_i, tri_poly, target, levels)


@njit(cache=True, error_model="numpy", nogil=True)
def _draw_bands(queue, bands, windows, levels, faces, style, vis, tri_i, tri_poly, target):
    """draw_lines' work in one thread: bands taken from ``queue`` until none is left.

    A band is a function of its own (_draw_band), not the loop's body: with the segment
    loop in the same function as the queue's atomic take, the pass ran 14.4-15.8 ms
    where the same loop without the take ran 10.4-11.1 (800 x 600 / 512 segments, shaded
    with edges, one thread, the same inputs in one process, **loaded** 2-core VM, minima
    of 15 calls, three rounds; not understood: LLVM's code for the segment loop differs)."""
    band = take(queue)
    while band < bands:
        _draw_band(band, bands, windows, levels, faces, style, vis, tri_i, tri_poly, target)
        band = take(queue)
