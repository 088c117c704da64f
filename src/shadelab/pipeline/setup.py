"""Primitive assembly: clipping in homogeneous clip space, the perspective divide, the
viewport, back-face culling, and triangle setup for the rasterizer (numba).

Clipping runs against the near and far planes and a guard band (|x|, |y| <= GUARD * w)
that keeps window coordinates small enough for exact 64-bit edge functions. A
triangle with no vertex outside any plane takes the fast path; a triangle wholly
outside one plane is dropped early. Clipped vertices are kept as barycentric weights
over the *original* triangle, so every attribute is interpolated from the mesh's own
vertices and the visibility buffer can name original triangles.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ..linalg import window_from_ndc
from ..jit.specialise import call_fast
from .work_queue import run_shared, take

__all__ = ["SUB", "GUARD", "Triangles", "Bands", "setup_triangles", "window_vertex", "new_window", "bin_triangles", "plane_distance", "window_xyz",
           "TRI_I_COLS", "TRI_F_COLS"]

SUB = 256  # sub-pixel steps per pixel: window coordinates are snapped to 1/256 pixel, as GPUs do
GUARD = 4.0  # guard band, in NDC units: primitives are clipped at |x|, |y| <= GUARD * w

# Per output triangle, int32 (window coordinates stay below 2^28 inside the guard band
# at 16384 x 8 samples): fixed-point window x, y of 3 vertices, the original triangle
# (negative -1 - t when back-facing), the weights reference (-1 identity, -2 vertices 1 and 2
# swapped, k >= 0 a row of ``weights``), and the first and last pixel rows it covers.
X0, Y0, X1, Y1, X2, Y2, ORIG, WREF, ROW_LO, ROW_HI = range(10)
TRI_I_COLS = 10
# float64: window depth z in [0, 1] and 1/w of the three vertices.
Z0, Z1, Z2, IW0, IW1, IW2 = range(6)
TRI_F_COLS = 6
window_xyz = njit(cache=True, error_model="numpy")(window_from_ndc)  # for the kernels here and in lines.py
_MAX_OUT = 7  # a triangle clipped by 6 planes is at most a 9-gon: 7 triangles


class Triangles(NamedTuple):
    """Set-up triangles: rows with ROW_LO > ROW_HI are empty slots."""

    tri_i: np.ndarray  # (M, TRI_I_COLS) int32
    tri_f: np.ndarray  # (M, TRI_F_COLS) float64
    weights: np.ndarray  # (K, 3, 3) float64: clipped vertices as weights over the original's


class Bands(NamedTuple):
    """Triangles binned into horizontal bands of ``height`` rows, handed out in ``order``."""

    starts: np.ndarray  # (n_bands + 1,) int64 offsets into entries
    entries: np.ndarray  # int64 triangle indices
    height: int
    order: np.ndarray  # int64 band indices


@njit(cache=True, error_model="numpy")
def plane_distance(k, x, y, z, w):
    """Signed distance-like value of clip-space (x, y, z, w) to clip plane k (0 near,
    1 far, 2..5 the guard band's left, right, bottom, top); >= 0 is inside."""
    if k == 0:
        return w + z  # near: z >= -w
    if k == 1:
        return w - z  # far
    if k == 2:
        return GUARD * w + x
    if k == 3:
        return GUARD * w - x
    if k == 4:
        return GUARD * w + y
    return GUARD * w - y


@njit(cache=True, error_model="numpy")
def _outcode(x, y, z, w):
    code = 0
    for k in range(6):
        if plane_distance(k, x, y, z, w) < 0.0:
            code |= 1 << k
    return code


@njit(cache=True, error_model="numpy")
def _lex_less(p, i, j):
    """p[i] < p[j] comparing (x, y, z, w): a canonical order for an edge's endpoints."""
    for c in range(4):
        if p[i, c] != p[j, c]:
            return p[i, c] < p[j, c]
    return False


@njit(cache=True, error_model="numpy")
def _clip_polygon(poly, count, planes, scratch):
    """Sutherland-Hodgman against each plane bit in ``planes``. poly: (16, 7) rows of
    x, y, z, w, b0, b1, b2. The intersection on an edge is computed from its endpoints
    in canonical order, so two triangles sharing an edge get bit-identical new vertices."""
    src, dst = poly, scratch
    in_scratch = False
    for k in range(6):
        if not planes & (1 << k) or count == 0:
            continue
        n = 0
        for i in range(count):
            j = (i + 1) % count
            di = plane_distance(k, src[i, 0], src[i, 1], src[i, 2], src[i, 3])
            dj = plane_distance(k, src[j, 0], src[j, 1], src[j, 2], src[j, 3])
            if di >= 0.0:
                for c in range(7):
                    dst[n, c] = src[i, c]
                n += 1
            if (di >= 0.0) != (dj >= 0.0):
                a, b, da, db = i, j, di, dj
                if _lex_less(src, j, i):
                    a, b, da, db = j, i, dj, di
                t = da / (da - db)
                for c in range(7):
                    dst[n, c] = src[a, c] + t * (src[b, c] - src[a, c])
                n += 1
        count = n
        src, dst = dst, src
        in_scratch = not in_scratch
    if in_scratch:
        for i in range(count):
            for c in range(7):
                poly[i, c] = src[i, c]
    return count


@njit(cache=True, error_model="numpy")
def _project(v, r, width, height):
    """Window x, y (fixed point), depth and 1/w of clip-space row r of v."""
    inv_w = 1.0 / v[r, 3]
    x, y, z = window_xyz(v[r, 0] * inv_w, v[r, 1] * inv_w, v[r, 2] * inv_w, width, height)
    fx = np.int64(math.floor(x * SUB + 0.5))
    fy = np.int64(math.floor(y * SUB + 0.5))
    return fx, fy, min(max(z, 0.0), 1.0), inv_w


@njit(cache=True, error_model="numpy")
def _emit(out_i, out_f, slot, v, r0, r1, r2, width, height, cull, orig, wref):
    """Project rows r0, r1, r2 of v (clip x, y, z, w first) and write one set-up
    triangle; False if it is dropped (degenerate, culled or off screen)."""
    x0, y0, z0, w0 = _project(v, r0, width, height)
    x1, y1, z1, w1 = _project(v, r1, width, height)
    x2, y2, z2, w2 = _project(v, r2, width, height)
    return _emit_window(out_i, out_f, slot, x0, y0, z0, w0, x1, y1, z1, w1, x2, y2, z2, w2, width, height, cull,
                        orig, wref)


@njit(cache=True, error_model="numpy")
def _emit_window(out_i, out_f, slot, x0, y0, z0, w0, x1, y1, z1, w1, x2, y2, z2, w2, width, height, cull, orig,
                 wref):
    """Write one set-up triangle from its projected vertices (_project's values); False
    if it is dropped (degenerate, culled or off screen)."""
    area = (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0)
    if area == 0:
        return False
    front = area < 0  # counter-clockwise in NDC (y up) is clockwise in window rows (y down)
    if cull and not front:
        return False
    if front:  # make every stored triangle positive in window coordinates
        x1, y1, z1, w1, x2, y2, z2, w2 = x2, y2, z2, w2, x1, y1, z1, w1
    half = SUB // 2
    # Rows and columns whose pixel centres (k + 1/2) can fall inside the triangle.
    row_lo = max(0, (min(y0, y1, y2) - half + SUB - 1) // SUB)
    row_hi = min(height - 1, (max(y0, y1, y2) - half) // SUB)
    col_lo = max(0, (min(x0, x1, x2) - half + SUB - 1) // SUB)
    col_hi = min(width - 1, (max(x0, x1, x2) - half) // SUB)
    if row_lo > row_hi or col_lo > col_hi:
        return False
    out_i[slot, X0], out_i[slot, Y0] = x0, y0
    out_i[slot, X1], out_i[slot, Y1] = x1, y1
    out_i[slot, X2], out_i[slot, Y2] = x2, y2
    out_i[slot, ORIG] = orig if front else -1 - orig
    out_i[slot, WREF] = wref
    out_i[slot, ROW_LO], out_i[slot, ROW_HI] = row_lo, row_hi
    out_f[slot, Z0], out_f[slot, Z1], out_f[slot, Z2] = z0, z1, z2
    out_f[slot, IW0], out_f[slot, IW1], out_f[slot, IW2] = w0, w1, w2
    return True


@njit(cache=True, error_model="numpy", inline="always")
def window_vertex(p_clip, v, width, height, codes, win_i, win_f):
    """Vertex v's outcode into ``window``'s codes, and where that is 0 (inside every
    plane) its projection (_project) into its win_i (x, y fixed point) and win_f (depth,
    1/w): once per vertex, not once for each of the six or so triangles that share it.
    The vertex stage calls this for each vertex it makes (vertex_stage.py). (The three
    arrays apart, not a tuple: unpacked inside the vertex stage's parallel loop, a tuple
    of them had its stores go astray.)"""
    code = _outcode(p_clip[v, 0], p_clip[v, 1], p_clip[v, 2], p_clip[v, 3])
    codes[v] = code
    if code == 0:
        x, y, z, inv_w = _project(p_clip, v, width, height)
        win_i[v, 0], win_i[v, 1] = x, y
        win_f[v, 0], win_f[v, 1] = z, inv_w


def new_window(n: int) -> tuple:
    """Room for n vertices' window_vertex values: (codes int8, win_i (n, 2) int64, win_f (n, 2))."""
    return np.empty(n, np.int8), np.empty((n, 2), np.int64), np.empty((n, 2))


@njit(cache=True, error_model="numpy", nogil=True)
def _window_vertices(p_clip, width, height, codes, win_i, win_f):
    for v in range(p_clip.shape[0]):
        window_vertex(p_clip, np.int64(v), width, height, codes, win_i, win_f)


# Triangles a work item of _classify and _assemble (work_queue.run_shared): a small mesh
# done by the calling thread alone (no pool hand-off), a 16,000-triangle one shared.
TRIANGLE_CHUNK = 8192


@njit(cache=True, error_model="numpy", nogil=True)
def _classify(queue, tris, codes, kind):
    """Per triangle, from its vertices' outcodes, into ``kind``: 0 dropped (wholly outside
    a plane), 1 fast path, 2 needs clipping. Parallel (chunks from ``queue``): sequential,
    it cost 0.2 ms a frame more at 16,000 triangles."""
    n = tris.shape[0]
    chunk = take(queue)
    while chunk * TRIANGLE_CHUNK < n:
        for t in range(chunk * TRIANGLE_CHUNK, min(n, (chunk + 1) * TRIANGLE_CHUNK)):
            ca, cb, cc = codes[tris[t, 0]], codes[tris[t, 1]], codes[tris[t, 2]]
            if ca & cb & cc:
                kind[t] = 0
            elif ca | cb | cc:
                kind[t] = 2
            else:
                kind[t] = 1
        chunk = take(queue)


def _assemble_kernel(clipping: bool, name: str):
    """The set-up pass: ``clipping`` with the clipped triangles' path, else for frames
    with none (a constant of the closure, so numba prunes the path before typing: the
    guard band makes a frame without clipping the rule, and the default first frame does
    not compile _clip_polygon and the fan's set-up, about 1.5 CPU s, docs/jit.md)."""

    def kernel(queue, p_clip, tris, kind, slot_of, clip_of, window, width, height, cull, out):
        """Clip, project, cull and set up the triangles of the chunks taken from ``queue``."""
        out_i, out_f, weights = out.tri_i, out.tri_f, out.weights
        codes, win_i, win_f = window
        n = tris.shape[0]
        # Typed int64, not literals: a literal argument compiles a callee once more for its value.
        n_in, identity, first = np.int64(3), np.int64(-1), np.int64(0)
        chunk = take(queue)
        while chunk * TRIANGLE_CHUNK < n:
            for t in range(chunk * TRIANGLE_CHUNK, min(n, (chunk + 1) * TRIANGLE_CHUNK)):  # int64: one _emit
                if kind[t] == 0:
                    continue
                slot = slot_of[t]
                a, b, c = tris[t, 0], tris[t, 1], tris[t, 2]
                if kind[t] == 1:  # the fast path: the vertices as window_vertex projected them, nothing allocated
                    if not _emit_window(out_i, out_f, slot, win_i[a, 0], win_i[a, 1], win_f[a, 0], win_f[a, 1],
                                        win_i[b, 0], win_i[b, 1], win_f[b, 0], win_f[b, 1],
                                        win_i[c, 0], win_i[c, 1], win_f[c, 0], win_f[c, 1], width, height, cull, t,
                                        identity):
                        out_i[slot, ROW_LO], out_i[slot, ROW_HI] = 1, 0
                    elif out_i[slot, ORIG] >= 0:
                        out_i[slot, WREF] = -2  # front faces were stored with vertices 1 and 2 swapped
                    continue
                if not clipping:  # not reached: setup_triangles runs this kernel only where none clips
                    continue
                v = np.empty((16, 7))
                for k in range(3):
                    for j in range(4):
                        v[k, j] = p_clip[tris[t, k], j]
                    for j in range(3):
                        v[k, 4 + j] = 1.0 if j == k else 0.0
                planes = np.int64(codes[a]) | np.int64(codes[b]) | np.int64(codes[c])
                count = _clip_polygon(v, n_in, planes, np.empty((16, 7)))
                for k in range(_MAX_OUT):  # a fan over the clipped polygon
                    s = slot + k
                    out_i[s, ROW_LO], out_i[s, ROW_HI] = 1, 0
                    if k + 2 >= count:
                        continue
                    w = clip_of[t] * _MAX_OUT + k
                    if _emit(out_i, out_f, s, v, first, k + 1, k + 2, width, height, cull, t, w):
                        front = out_i[s, ORIG] >= 0
                        rows = (0, k + 2, k + 1) if front else (0, k + 1, k + 2)  # as stored
                        for r in range(3):
                            for j in range(3):
                                weights[w, r, j] = v[rows[r], 4 + j]
            chunk = take(queue)

    kernel.__name__ = kernel.__qualname__ = name  # its own name, in the disk cache and in compile events
    return njit(cache=True, error_model="numpy", nogil=True)(kernel)


_assemble = _assemble_kernel(True, "_assemble")
_assemble_unclipped = _assemble_kernel(False, "_assemble_unclipped")


@njit(cache=True, error_model="numpy", nogil=True)
def _slots(kind):
    """(first output slot of each triangle, index among the clipped ones, slots in all,
    clipped triangles): one slot a triangle on the fast path, _MAX_OUT a clipped one, none
    a dropped one. One pass: with nine numpy calls instead, setup_triangles took
    0.06-0.09 ms of the 800 x 600 / 64-segment frame, with this 0.04-0.05 (alternated
    processes, 2-core VM, 2026-12-20)."""
    n = kind.shape[0]
    slot_of, clip_of = np.empty(n, np.int64), np.empty(n, np.int64)
    total = clipped = 0
    for t in range(n):
        slot_of[t] = total
        clip_of[t] = clipped - 1 if kind[t] != 2 else clipped
        if kind[t] == 1:
            total += 1
        elif kind[t] == 2:
            total += _MAX_OUT
            clipped += 1
    return slot_of, clip_of, total, clipped


def setup_triangles(p_clip: np.ndarray, tris: np.ndarray, width: int, height: int, cull: bool, window=None):
    """Clip, project, cull and set up triangles.

    p_clip: (N, 4) float64 clip coordinates; tris: (T, 3) int64; window: the vertices'
    outcodes and projections (window_vertex) as the vertex stage leaves them, made here
    when not given. Returns Triangles."""
    if window is None:
        window = new_window(len(p_clip))
        call_fast(_window_vertices, p_clip, width, height, *window)
    chunks = -(-len(tris) // TRIANGLE_CHUNK)
    kind = np.empty(len(tris), np.int8)
    run_shared(_classify, chunks, tris, window[0], kind)
    slot_of, clip_of, total, clipped = call_fast(_slots, kind)
    out = Triangles(np.empty((total, TRI_I_COLS), np.int32), np.empty((total, TRI_F_COLS)),
                    np.empty((clipped * _MAX_OUT, 3, 3)))
    if total:
        run_shared(_assemble if clipped else _assemble_unclipped, chunks, p_clip, tris, kind, slot_of, clip_of,
                   window, width, height, cull, out)
    return out


@njit(cache=True, error_model="numpy", nogil=True)
def bin_triangles(tri_i, band_height, n_bands):
    """Counting sort of triangles into horizontal bands of ``band_height`` rows:
    (starts (n_bands + 1,), triangle indices). A triangle goes into every band it touches."""
    counts = np.zeros(n_bands + 1, np.int64)
    for t in range(tri_i.shape[0]):
        lo, hi = tri_i[t, ROW_LO], tri_i[t, ROW_HI]
        if lo > hi:
            continue
        for band in range(lo // band_height, hi // band_height + 1):
            counts[band + 1] += 1
    starts = np.cumsum(counts)
    fill = starts[:-1].copy()
    entries = np.empty(starts[-1], np.int64)
    for t in range(tri_i.shape[0]):
        lo, hi = tri_i[t, ROW_LO], tri_i[t, ROW_HI]
        if lo > hi:
            continue
        for band in range(lo // band_height, hi // band_height + 1):
            entries[fill[band]] = t
            fill[band] += 1
    return starts, entries
