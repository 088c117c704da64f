"""The rasterizer: exact integer edge functions, analytic row spans, a z-buffer, and a
visibility buffer, in horizontal bands that run in parallel (work_queue.run_shared).

Coverage: pixel centre p is inside a triangle (stored with positive area) when every edge
function E_ab(p) = (xb - xa)(py - ya) - (yb - ya)(px - xa) is > 0, or = 0 on an edge the
triangle owns. An edge owns its points when it runs upwards (dy < 0) or is horizontal
and runs right (dy = 0, dx > 0): exactly one of the two triangles sharing an edge (which
run it in opposite directions) owns it, so a pixel on a shared edge is drawn exactly
once. With window rows growing downwards and triangles stored with positive area (they
run clockwise on the screen), these are the left and the top edges: the top-left rule.
Coordinates are integers (1/256 pixel), so the edge functions are exact, and each row's
span is found exactly (a floating-point estimate settled by integer tests, see
_clamp_span), not by testing the bounding box.

Depth: z in window space is affine in screen space and is interpolated from the screen
barycentrics; smaller is nearer. Equal depths go to the lower triangle index, so the
result does not depend on the order in which triangles arrive.
"""
from __future__ import annotations

import functools
import math

import numpy as np
from numba import njit

from .framebuffer import DEPTH_CLEAR
from .setup import ROW_HI, ROW_LO, SUB, X0, X1, X2, Y0, Y1, Y2, Z0, Z1, Z2
from .work_queue import run_shared, take

__all__ = ["raster_bands", "rasterize_bands", "band_layout", "screen_barycentrics", "DEPTH_CLEAR"]


@functools.lru_cache(maxsize=16)
def band_layout(height: int, threads: int) -> tuple[int, np.ndarray]:
    """(rows per band, the order the work queue hands bands out in). About eight bands a
    thread: tall enough that a slender triangle is set up a few times only, small enough
    to balance. The order is every threads-th band, then the ones between: made when each
    thread had a fixed contiguous share of it, so that the body was shared between them;
    with the queue (work_queue.py) it only decides which bands are taken last.
    Kept per (height, threads) and shared, so not to be written to: the same every frame.
    (Not flagged read-only: numba would type, and compile, raster_bands once more for it.)"""
    band_height = max(8, -(-height // (8 * threads)))
    n_bands = -(-height // band_height)
    order = np.concatenate([np.arange(k, n_bands, threads) for k in range(threads)]).astype(np.int64)
    return band_height, order


@njit(cache=True, error_model="numpy")
def _edge(xa, ya, xb, yb, py):
    """(E at the centre of column 0 of row py, step per column, owner bias) for edge a->b."""
    dx, dy = xb - xa, yb - ya
    start = dx * (py - ya) - dy * (SUB // 2 - xa)
    bias = 0 if (dy < 0 or (dy == 0 and dx > 0)) else -1
    return start + bias, -dy * SUB, bias


@njit(cache=True, error_model="numpy", inline="always")
def screen_barycentrics(tri_i, t, x, y):
    """(l1, l2): the screen-space barycentrics of set-up triangle t's vertices 1 and 2 at
    the centre of sample (x, y), from the raster's own exact edge functions (E over twice
    the area, unbiased). The raster keeps no barycentrics: the passes that need them (the
    Gouraud pass, the float buffers, the tests) ask here, for the samples they read,
    which saves the raster writing two float32 buffers (8 bytes a sample) that it never
    reads: at 800 x 600 / 64 segments the raster took 0.33-0.51 ms against 0.61-0.85 with
    them (the round medians of 3 alternated processes, 2-core VM, 2026-12-20)."""
    x0, y0 = np.int64(tri_i[t, X0]), np.int64(tri_i[t, Y0])
    x1, y1 = np.int64(tri_i[t, X1]), np.int64(tri_i[t, Y1])
    x2, y2 = np.int64(tri_i[t, X2]), np.int64(tri_i[t, Y2])
    px, py = np.int64(x) * SUB + SUB // 2, np.int64(y) * SUB + SUB // 2
    inv_area = 1.0 / float((x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0))
    e1 = (x0 - x2) * (py - y2) - (y0 - y2) * (px - x2)  # _edge(x2, y2, x0, y0) at column x, no bias
    e2 = (x1 - x0) * (py - y0) - (y1 - y0) * (px - x0)  # _edge(x0, y0, x1, y1)
    return float(e1) * inv_area, float(e2) * inv_area


@njit(cache=True, error_model="numpy")
def _clamp_span(value, step, inv_step, lo, hi):
    """Narrow [lo, hi] to the columns i with value + step * i >= 0, exactly.

    A 64-bit integer division per edge and row is the rasterizer's cost on slender
    triangles, so the boundary is estimated in floating point (off by at most one:
    the quotient is far below 2^52) and then settled with exact integer tests."""
    if step > 0:
        i = np.int64(math.ceil(-value * inv_step))
        if value + step * i < 0:
            i += 1
        elif value + step * (i - 1) >= 0:
            i -= 1
        lo = max(lo, i)
    elif step < 0:
        i = np.int64(math.floor(-value * inv_step))
        if value + step * i < 0:
            i -= 1
        elif value + step * (i + 1) >= 0:
            i += 1
        hi = min(hi, i)
    elif value < 0:
        hi = -1
    return lo, hi


@njit(cache=True, error_model="numpy", inline="always")
def _fill_span(depth, tri, lo, n, t, z0, dz1, dz2, l1_lo, l2_lo, dl1, dl2):
    """The depth test and the writes over n columns of one row from column lo: every
    column read and written back, the winner chosen by selects, so that the loop has no
    branch and LLVM vectorises it."""
    at = np.uint64(lo)  # unsigned: numba's negative-index wrap would hide the stride from LLVM
    for k in range(n):
        i = at + np.uint64(k)
        l1 = l1_lo + dl1 * k
        l2 = l2_lo + dl2 * k
        z = np.float32(z0 + l1 * dz1 + l2 * dz2)
        d, old = depth[i], tri[i]
        win = (z < d) | ((z == d) & (t < old))
        depth[i] = z if win else d
        tri[i] = t if win else old


@njit(cache=True, error_model="numpy")
def _raster_triangle(t, tri_i, tri_f, y_lo, y_hi, vis):
    depth, vis_tri, spans = vis.depth, vis.tri, vis.spans
    width = depth.shape[1]
    # Stored as int32 (half the memory traffic); the edge functions need 64 bits.
    x0, y0 = np.int64(tri_i[t, X0]), np.int64(tri_i[t, Y0])
    x1, y1 = np.int64(tri_i[t, X1]), np.int64(tri_i[t, Y1])
    x2, y2 = np.int64(tri_i[t, X2]), np.int64(tri_i[t, Y2])
    inv_area = 1.0 / float((x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0))
    z0 = tri_f[t, Z0]
    dz1, dz2 = tri_f[t, Z1] - z0, tri_f[t, Z2] - z0
    first = max(np.int64(tri_i[t, ROW_LO]), y_lo)
    last = min(np.int64(tri_i[t, ROW_HI]), y_hi - 1)
    if first > last:
        return
    # Edge functions at column 0 of the first row (biased by the fill rule), their step
    # per column (s) and per row (r = dx * SUB): after this, a row costs additions.
    py = first * SUB + SUB // 2
    e0, s0, b0 = _edge(x1, y1, x2, y2, py)  # opposite vertex 0
    e1, s1, b1 = _edge(x2, y2, x0, y0, py)  # opposite vertex 1 -> lambda 1
    e2, s2, b2 = _edge(x0, y0, x1, y1, py)  # opposite vertex 2 -> lambda 2
    r0, r1, r2 = (x2 - x1) * SUB, (x0 - x2) * SUB, (x1 - x0) * SUB
    inv0 = 1.0 / float(s0) if s0 != 0 else 0.0
    inv1 = 1.0 / float(s1) if s1 != 0 else 0.0
    inv2 = 1.0 / float(s2) if s2 != 0 else 0.0
    dl1, dl2 = float(s1) * inv_area, float(s2) * inv_area
    # Above the middle vertex the edge joining the middle and bottom vertices (opposite the
    # top one) cannot bind, below it the edge opposite the bottom one: strictly inside
    # either part, the other two edges' wedge lies wholly on its inner side.
    y_mid = max(min(y0, y1), min(max(y0, y1), y2))
    top = 0 if y0 <= y1 and y0 <= y2 else (1 if y1 <= y2 else 2)
    bottom = 0 if y0 > y1 and y0 > y2 else (1 if y1 > y2 else 2)
    if bottom == top:  # a horizontal triangle is degenerate and never stored; keep all edges
        bottom = -1
    py = first * SUB + SUB // 2
    for row in range(first, last + 1):
        lo, hi = np.int64(0), width - 1  # typed, not a literal 0: one _clamp_span, not two
        skip = top if py < y_mid else (bottom if py > y_mid else -1)
        if skip != 0:
            lo, hi = _clamp_span(e0, s0, inv0, lo, hi)
        if skip != 1:
            lo, hi = _clamp_span(e1, s1, inv1, lo, hi)
        if skip != 2:
            lo, hi = _clamp_span(e2, s2, inv2, lo, hi)
        if lo <= hi:
            spans[row, 0] = min(spans[row, 0], lo)
            spans[row, 1] = max(spans[row, 1], hi)
            # Barycentrics (for the depth) from the unbiased edge values at the span's first
            # column, then per column as first + step * k (not summed: no chain from column
            # to column).
            l1_lo = float(e1 - b1 + s1 * lo) * inv_area
            l2_lo = float(e2 - b2 + s2 * lo) * inv_area
            _fill_span(depth[row], vis_tri[row], lo, hi - lo + 1, t, z0, dz1, dz2, l1_lo, l2_lo, dl1, dl2)
        e0 += r0
        e1 += r1
        e2 += r2
        py += SUB


@njit(cache=True, error_model="numpy", nogil=True)
def rasterize_bands(queue, setup, bands, vis):
    """raster_bands' work in one thread: bands taken from ``queue`` until none is left."""
    # Bundles are unpacked once: numba 0.6x lost stores made through a tuple's field inside
    # prange (``vis.depth[y, x] = ...``) when this was a parallel loop; the names stay.
    depth, vis_tri, spans, order, starts, entries, band_height = (vis.depth, vis.tri, vis.spans, bands.order,
                                                                  bands.starts, bands.entries, bands.height)
    tri_i, tri_f = setup.tri_i, setup.tri_f
    height, width = depth.shape
    n_bands = order.shape[0]
    j = take(queue)
    while j < n_bands:
        band = order[j]
        y_lo = band * band_height
        y_hi = min(height, y_lo + band_height)
        for y in range(y_lo, y_hi):
            for x in range(spans[y, 0], spans[y, 1] + 1):
                depth[y, x] = DEPTH_CLEAR
                vis_tri[y, x] = -1
            spans[y, 0], spans[y, 1] = width, -1
        for k in range(starts[band], starts[band + 1]):
            _raster_triangle(entries[k], tri_i, tri_f, y_lo, y_hi, vis)
        j = take(queue)


def raster_bands(setup, bands, vis) -> None:
    """Clear and fill the depth and visibility buffers (framebuffer.VisBuffer), band by
    band in parallel, the threads taking bands in ``bands.order`` (band_layout) from a
    queue as they come free (work_queue.run_shared: serial kernels in a thread pool, not
    numba's parallel loop, which cost a third more to compile). Only the spans of the
    last frame are cleared: everything else is clear already (VisBuffer)."""
    run_shared(rasterize_bands, len(bands.order), setup, bands, vis)
