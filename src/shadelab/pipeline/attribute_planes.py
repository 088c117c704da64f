"""Attribute planes: what the per-pixel pass interpolates, as functions of a sample's
window position, and the gather that evaluates them a row of samples at a time.

On a plane seen through a perspective projection, an attribute ``a`` that is affine over
the plane in space is the ratio of two functions affine in window coordinates, ``a / w``
and ``1 / w`` (homogeneous rasterisation: M. Olano and T. Greer, "Triangle scan
conversion using 2D homogeneous coordinates", Graphics Hardware 1997). So per polygon and
side seven planes (``a / w`` for the normal's and the world point's three components,
and ``1 / w``), solved once a frame from the clip coordinates of one of its triangles,
give every sample on the polygon its normal and point: whichever of the polygon's
triangles the raster saw there, however the near plane clipped them, and exactly where
the pixel centre's ray meets the polygon's plane (the raster's barycentrics are those of
vertices snapped to 1/256 pixel).

A run of samples on one polygon is then one loop over the run with no per-sample lookup,
which LLVM vectorises. The fan of thin triangles a cap is cut into, and the two triangles
of a side quad, are one run where the triangles were many.

Which polygons get one key (``PlaneKeys``): those whose vertex normals (the frame's,
weighted along the generatrices or not: Frame.vertex_normals) and points are one affine
function over the polygon: the caps, and the side quads under side interpolation
"generatrix" (geometry/tessellate.py weights their normals so). Elsewhere each triangle
is its own key: the side quads under "triangle", whose two triangles interpolate
differently by design (the crease that setting shows).

Where a key's planes are ill-conditioned (the polygon seen edge-on: its plane passes
through the eye), each of its set-up triangles gets planes of its own instead, fitted to
its snapped window vertices: the raster's own perspective-correct barycentric
interpolation, exactly.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from .setup import IW0, ORIG, ROW_HI, ROW_LO, SUB, WREF, X0, Y0

__all__ = ["PlaneKeys", "plane_keys", "AttributePlanes", "attribute_planes", "Gathered", "gathered",
           "gather_span", "GATHER", "PLANE_COLS"]

# Samples gathered, lit and stored at a time. The scratch's rows lie GATHER apart in one
# array: with the distance a constant, LLVM proves the run loop's six stores independent
# (six arrays of unknown relation needed more run-time alias checks than it makes, and it
# left the loop scalar).
GATHER = 1024
_N = (np.uint64(0), np.uint64(GATHER), np.uint64(2 * GATHER))
_P = (np.uint64(3 * GATHER), np.uint64(4 * GATHER), np.uint64(5 * GATHER))

# A plane row, float64: for each of the seven functions (normal x, y, z; point x, y, z;
# 1/w) the coefficients of U = cx (x - ox) + cy (y - oy) + c1 over window samples x, y;
# then the origin (ox, oy), the polygon's own unit normal (negated on a back face: used
# where the interpolated normal vanishes) and an anchor point on the polygon (used where
# a run's planes cannot be evaluated, which only an ill-conditioned solve could bring).
_IW = 6
OX, OY, FACE, ANCHOR = 21, 22, 23, 26
PLANE_COLS = 29
# A key's planes are solved only where its triangle's homogeneous window matrix, rows
# normalised, has |det| at least this (the sine of how far from edge-on the polygon is
# seen); float64 then keeps the planes to about 1e-7 of their size.
_MIN_SINE = 1e-9
# Affine over a polygon: every vertex within this (relative) of the affine function of the
# polygon's largest triangle, for normals and points alike; float32 resolves 6e-8.
_AFFINE_TOL = 1e-9

_ONE = np.float32(1.0)
_NORMAL_MIN = np.float32(1e-12)
_W_MIN = np.float32(1e-30)  # 1/w relative to the run's start: floored before the reciprocal
_NORMAL_MAX = np.float32(np.finfo(np.float32).max)
# A relative normal shorter than this is taken as vanished: below it its squares are
# subnormal in float32 and its length loses bits.
_LENGTH_MIN = np.float32(1e-18)
# The SingleFrame puts the body within distance 1 of the eye: no sample's coordinate
# reaches this, and a clamp to it keeps any value an ill-conditioned run made finite.
_POINT_MAX = np.float32(4.0)
_START_MAX = 1e30  # a run's starts and steps, so that start + step * GATHER stays finite


class PlaneKeys(NamedTuple):
    """The mesh's triangles grouped by the planes they share (for one choice of normals)."""

    key: np.ndarray  # (T,) int64: the key of each triangle
    representative: np.ndarray  # (K,) int64: per key, the triangle its planes are solved from


def plane_keys(mesh, normals: np.ndarray) -> PlaneKeys:
    """The PlaneKeys of ``mesh`` (a geometry.mesh.Mesh) with vertex ``normals`` (N, 3):
    one key per polygon over which the normals and points are affine (checked against
    the polygon's largest triangle), one key per triangle elsewhere."""
    tris, poly = mesh.triangles, mesh.triangle_polygon
    n_tris, n_polys = len(tris), len(mesh.polygon_offsets) - 1
    if n_tris == 0:
        return PlaneKeys(np.zeros(0, np.int64), np.zeros(0, np.int64))
    x = mesh.positions[tris]  # (T, 3 corners, 3)
    area = np.linalg.norm(np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0]), axis=1)
    order = np.lexsort((-area, poly))
    firsts = np.ones(n_tris, bool)
    firsts[1:] = poly[order[1:]] != poly[order[:-1]]
    largest = np.zeros(n_polys, np.int64)
    largest[poly[order[firsts]]] = order[firsts]
    rep = largest[poly]  # (T,)
    # Each triangle's vertices in barycentrics of its polygon's largest triangle (least
    # squares in that triangle's plane), then the affine functions' values there.
    r = x[rep]
    e1, e2 = r[:, 1] - r[:, 0], r[:, 2] - r[:, 0]
    g11, g12, g22 = (np.einsum("ij,ij->i", a, b) for a, b in ((e1, e1), (e1, e2), (e2, e2)))
    det = g11 * g22 - g12 * g12
    d = x - r[:, None, 0]
    b1 = np.einsum("ij,ikj->ik", e1, d)
    b2 = np.einsum("ij,ikj->ik", e2, d)
    safe = np.where(det > 0, det, 1.0)[:, None]
    l1, l2 = (g22[:, None] * b1 - g12[:, None] * b2) / safe, (g11[:, None] * b2 - g12[:, None] * b1) / safe
    w = np.stack([1.0 - l1 - l2, l1, l2], axis=-1)  # (T, 3 corners, 3 weights)
    size = np.sqrt(np.maximum(g11, g22))
    off_points = np.abs(np.einsum("tkj,tjc->tkc", w, r) - x).max(axis=(1, 2)) > _AFFINE_TOL * np.maximum(size, 1e-300)
    nv, nr = normals[tris], normals[tris[rep]]
    scale = np.abs(nr).max(axis=(1, 2))
    off_normals = np.abs(np.einsum("tkj,tjc->tkc", w, nr) - nv).max(axis=(1, 2)) > _AFFINE_TOL * np.maximum(scale, 1e-300)
    bad = ~(det > 0) | off_points | off_normals
    affine = np.ones(n_polys, bool)
    affine[poly[bad]] = False
    own = ~affine[poly]  # triangles that are keys of their own
    polygon_key = np.cumsum(affine) - 1
    key = np.where(own, 0, polygon_key[poly])
    n_poly_keys = int(affine.sum())
    key[own] = n_poly_keys + np.arange(int(own.sum()))
    representative = np.concatenate([largest[affine], np.flatnonzero(own)]).astype(np.int64)
    return PlaneKeys(key.astype(np.int64), representative)


class AttributePlanes(NamedTuple):
    """One frame's planes: the row of each set-up triangle, and the rows."""

    row: np.ndarray  # (M,) int32 per set-up triangle (empty slots: -1)
    planes: np.ndarray  # (R, PLANE_COLS) float64


@njit(cache=True, error_model="numpy", inline="always")
def original_of(tri_i, t):
    """(original triangle, side: 1 for a back face) of set-up triangle t."""
    orig = tri_i[t, ORIG]
    if orig < 0:
        return -1 - orig, 1
    return orig, 0


@njit(cache=True, error_model="numpy")
def setup_vertex(t, k, setup, surface, out):
    """Set-up triangle t's vertex k: its normal (negated on a back face) and world point,
    resolved through the clipping weights onto the original triangle, into out[0:6]."""
    tri_i, weights, tris = setup.tri_i, setup.weights, surface.triangles
    nrm, pos = surface.n_world, surface.p_world
    orig, side = original_of(tri_i, t)
    sign = -1.0 if side == 1 else 1.0
    w = tri_i[t, WREF]
    if w < 0:  # unclipped: set-up vertex k is the original's vertex j (-2: 1 and 2 swapped)
        v = tris[orig, 3 - k if w == -2 and k > 0 else k]
        for c in range(3):
            out[c] = sign * nrm[v, c]
            out[3 + c] = pos[v, c]
        return
    a0, a1, a2 = weights[w, k, 0], weights[w, k, 1], weights[w, k, 2]
    i0, i1, i2 = tris[orig, 0], tris[orig, 1], tris[orig, 2]
    for c in range(3):
        out[c] = sign * (a0 * nrm[i0, c] + a1 * nrm[i1, c] + a2 * nrm[i2, c])
        out[3 + c] = a0 * pos[i0, c] + a1 * pos[i1, c] + a2 * pos[i2, c]


@njit(cache=True, error_model="numpy")
def _solve_key(rep, sign, surface, p_clip, frame, width, height, planes, r):
    """The planes of key triangle ``rep`` (side sign) into planes[r], solved in
    homogeneous window coordinates; False where they are ill-conditioned."""
    tris, nrm, pos = surface.triangles, surface.n_world, surface.p_world
    origin, scale = frame.origin, frame.scale
    m = np.empty((3, 3))
    row_scale = np.empty(3)
    for j in range(3):
        v = tris[rep, j]
        xc, yc, wc = p_clip[v, 0], p_clip[v, 1], p_clip[v, 3]
        # window x * w and y * w (transforms.window_from_ndc, times w), and w
        m[j, 0], m[j, 1], m[j, 2] = (xc + wc) * 0.5 * width, (wc - yc) * 0.5 * height, wc
        length = math.sqrt(m[j, 0] ** 2 + m[j, 1] ** 2 + m[j, 2] ** 2)
        if not (length > 0.0 and length < math.inf):
            return False
        row_scale[j] = 1.0 / length
        for c in range(3):
            m[j, c] *= row_scale[j]
    c00 = m[1, 1] * m[2, 2] - m[1, 2] * m[2, 1]
    c01 = m[1, 2] * m[2, 0] - m[1, 0] * m[2, 2]
    c02 = m[1, 0] * m[2, 1] - m[1, 1] * m[2, 0]
    det = m[0, 0] * c00 + m[0, 1] * c01 + m[0, 2] * c02
    if not abs(det) >= _MIN_SINE:
        return False
    inv = np.empty((3, 3))  # the inverse: the adjugate over the determinant
    inv[0, 0], inv[1, 0], inv[2, 0] = c00 / det, c01 / det, c02 / det
    inv[0, 1] = (m[0, 2] * m[2, 1] - m[0, 1] * m[2, 2]) / det
    inv[1, 1] = (m[0, 0] * m[2, 2] - m[0, 2] * m[2, 0]) / det
    inv[2, 1] = (m[0, 1] * m[2, 0] - m[0, 0] * m[2, 1]) / det
    inv[0, 2] = (m[0, 1] * m[1, 2] - m[0, 2] * m[1, 1]) / det
    inv[1, 2] = (m[0, 2] * m[1, 0] - m[0, 0] * m[1, 2]) / det
    inv[2, 2] = (m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]) / det
    values = np.empty(3)
    for f in range(7):
        for j in range(3):  # vertex j's value of function f, scaled as its row was
            v = tris[rep, j]
            if f < 3:
                value = sign * nrm[v, f]
            elif f < 6:
                value = (pos[v, f - 3] - origin[f - 3]) * scale
            else:
                value = 1.0
            values[j] = value * row_scale[j]
        for c in range(3):  # (cx, cy, c1) = inv @ values
            planes[r, 3 * f + c] = inv[c, 0] * values[0] + inv[c, 1] * values[1] + inv[c, 2] * values[2]
    planes[r, OX], planes[r, OY] = 0.0, 0.0
    v0 = tris[rep, 0]
    for c in range(3):
        planes[r, ANCHOR + c] = (pos[v0, c] - origin[c]) * scale
    return True


@njit(cache=True, error_model="numpy")
def _fit_setup_triangle(t, setup, surface, frame, planes, r, corner):
    """Planes of set-up triangle t alone into planes[r]: the affine functions through its
    snapped window vertices of a/w and 1/w (1/w relative to its largest, as float32
    needs), which is what its barycentric interpolation computes."""
    tri_i, tri_f = setup.tri_i, setup.tri_f
    origin, scale = frame.origin, frame.scale
    iw_max = max(tri_f[t, IW0], tri_f[t, IW0 + 1], tri_f[t, IW0 + 2])
    ox, oy = tri_i[t, X0] / SUB, tri_i[t, Y0] / SUB
    dx1, dy1 = tri_i[t, X0 + 2] / SUB - ox, tri_i[t, Y0 + 2] / SUB - oy
    dx2, dy2 = tri_i[t, X0 + 4] / SUB - ox, tri_i[t, Y0 + 4] / SUB - oy
    det = dx1 * dy2 - dx2 * dy1  # twice the area: never 0 for a set-up triangle
    u = np.empty((3, 7))
    for k in range(3):
        setup_vertex(t, k, setup, surface, corner)
        iw = tri_f[t, IW0 + k] / iw_max
        for c in range(3):
            u[k, c] = corner[c] * iw
            u[k, 3 + c] = (corner[3 + c] - origin[c]) * scale * iw
        u[k, _IW] = iw
        if k == 0:
            for c in range(3):
                planes[r, ANCHOR + c] = (corner[3 + c] - origin[c]) * scale
    for f in range(7):
        d1, d2 = u[1, f] - u[0, f], u[2, f] - u[0, f]
        planes[r, 3 * f] = (d1 * dy2 - d2 * dy1) / det
        planes[r, 3 * f + 1] = (dx1 * d2 - dx2 * d1) / det
        planes[r, 3 * f + 2] = u[0, f]
    planes[r, OX], planes[r, OY] = ox, oy


@njit(cache=True, error_model="numpy", nogil=True)
def attribute_planes(setup, surface, keys, p_clip, frame, width, height):
    """The AttributePlanes of the set-up triangles (of a width x height sample grid),
    their points in the SingleFrame ``frame``; ``keys`` the mesh's PlaneKeys."""
    tri_i = setup.tri_i
    n = tri_i.shape[0]
    row_of = np.full(2 * keys.representative.shape[0], -1, np.int64)  # per key and side; -2: ill-conditioned
    row = np.empty(n, np.int32)
    planes = np.empty((n, PLANE_COLS))  # at most one row per set-up triangle
    corner = np.empty(6)
    count = 0
    for t in range(n):
        if tri_i[t, ROW_LO] > tri_i[t, ROW_HI]:
            row[t] = -1
            continue
        orig, side = original_of(tri_i, t)
        key = keys.key[orig]
        slot = 2 * key + side
        sign = -1.0 if side == 1 else 1.0
        r = row_of[slot]
        if r == -1:
            if _solve_key(keys.representative[key], sign, surface, p_clip, frame, width, height, planes, count):
                r = count
            row_of[slot] = r if r >= 0 else -2
        if r < 0:  # the key's planes are ill-conditioned: this triangle's own
            _fit_setup_triangle(t, setup, surface, frame, planes, count, corner)
            r = count
        if r == count:
            polygon = surface.triangle_polygon[orig]
            for c in range(3):
                planes[r, FACE + c] = sign * surface.face_n_world[polygon, c]
            count += 1
        row[t] = r
    return AttributePlanes(row, planes[:count])


class Gathered(NamedTuple):
    """Up to GATHER gathered samples: their columns, and their unit normals and points
    (3, GATHER float32 each: views of ``samples``, whose rows lie GATHER apart)."""

    columns: np.ndarray
    samples: np.ndarray
    normals: np.ndarray
    points: np.ndarray


@njit(cache=True, error_model="numpy", nogil=True)
def gathered():
    """Scratch for gather_span."""
    samples = np.empty(6 * GATHER, np.float32)
    return Gathered(np.empty(GATHER, np.int64), samples, samples[:3 * GATHER].reshape((3, GATHER)),
                    samples[3 * GATHER:].reshape((3, GATHER)))


@njit(cache=True, error_model="numpy", inline="always")
def _start(value):
    """A float64 start or step as float32, within +-_START_MAX (NaN, which no finite
    frame makes, to the lower bound)."""
    if value > _START_MAX:
        return np.float32(_START_MAX)
    if value >= -_START_MAX:
        return np.float32(value)
    return np.float32(-_START_MAX)


@njit(cache=True, error_model="numpy", inline="always")
def _run(n, at, s, start, step, face):
    """n samples from slot ``at`` on: per function f, start[f] + step[f] * j, 1/w
    relative to the run's first sample; the normal renormalised, the point divided."""
    s_nx, s_ny, s_nz, s_px, s_py, s_pz, s_w = start
    d_nx, d_ny, d_nz, d_px, d_py, d_pz, d_w = step
    fx, fy, fz = face
    for j in range(n):
        i = at + np.uint64(j)  # unsigned: numba's negative-index wrap would hide the stride from LLVM
        jf = np.float32(j)
        uw = max(s_w + d_w * jf, _W_MIN)
        inv = _ONE / uw
        nx, ny, nz = s_nx + d_nx * jf, s_ny + d_ny * jf, s_nz + d_nz * jf
        length = math.sqrt(nx * nx + ny * ny + nz * nz)
        # The normal is n / w relative: its length against the floor in the same units.
        ok = (length > max(_NORMAL_MIN * uw, _LENGTH_MIN)) & (length <= _NORMAL_MAX)  # no branch: it vectorises
        scale = _ONE / (length if ok else _ONE)
        s[_N[0] + i] = nx * scale if ok else fx
        s[_N[1] + i] = ny * scale if ok else fy
        s[_N[2] + i] = nz * scale if ok else fz
        s[_P[0] + i] = min(max((s_px + d_px * jf) * inv, -_POINT_MAX), _POINT_MAX)
        s[_P[1] + i] = min(max((s_py + d_py * jf) * inv, -_POINT_MAX), _POINT_MAX)
        s[_P[2] + i] = min(max((s_pz + d_pz * jf) * inv, -_POINT_MAX), _POINT_MAX)


@njit(cache=True, error_model="numpy", nogil=True)
def gather_span(vis, planes, y, x, last, scratch):
    """The covered samples of row y from column x to ``last`` (inclusive) into
    ``scratch`` (a Gathered), up to GATHER of them: their columns, unit normals (flipped
    on back faces) and points in the planes' SingleFrame. Returns (how many, the column
    to go on from).

    Runs of samples on one plane row are found first, then each is evaluated in one loop:
    its starts and steps in float64 at its first sample, the loop in float32."""
    vis_tri, plane_of, rows = vis.tri, planes.row, planes.planes
    columns, s = scratch.columns, scratch.samples
    count = 0
    yc = y + 0.5
    while x <= last and count < GATHER:
        t = vis_tri[y, x]
        k = plane_of[t] if t >= 0 else -1
        end = x + 1
        limit = min(last + 1, x + GATHER - count)
        while end < limit:
            t2 = vis_tri[y, end]
            if (plane_of[t2] if t2 >= 0 else -1) != k:
                break
            end += 1
        if k >= 0:
            n = end - x
            dx, dy = x + 0.5 - rows[k, OX], yc - rows[k, OY]
            w0 = rows[k, 3 * _IW] * dx + rows[k, 3 * _IW + 1] * dy + rows[k, 3 * _IW + 2]
            face = (np.float32(rows[k, FACE]), np.float32(rows[k, FACE + 1]), np.float32(rows[k, FACE + 2]))
            if w0 > 0.0 and w0 < math.inf:
                rel = 1.0 / w0  # every function relative to 1/w at the run's start: float32 holds them
                start = (_start((rows[k, 0] * dx + rows[k, 1] * dy + rows[k, 2]) * rel),
                         _start((rows[k, 3] * dx + rows[k, 4] * dy + rows[k, 5]) * rel),
                         _start((rows[k, 6] * dx + rows[k, 7] * dy + rows[k, 8]) * rel),
                         _start((rows[k, 9] * dx + rows[k, 10] * dy + rows[k, 11]) * rel),
                         _start((rows[k, 12] * dx + rows[k, 13] * dy + rows[k, 14]) * rel),
                         _start((rows[k, 15] * dx + rows[k, 16] * dy + rows[k, 17]) * rel), _ONE)
                step = (_start(rows[k, 0] * rel), _start(rows[k, 3] * rel), _start(rows[k, 6] * rel),
                        _start(rows[k, 9] * rel), _start(rows[k, 12] * rel), _start(rows[k, 15] * rel),
                        _start(rows[k, 3 * _IW] * rel))
                _run(n, np.uint64(count), s, start, step, face)
            else:  # planes that cannot be evaluated here: the face's normal at its anchor
                for j in range(n):
                    i = count + j
                    for c in range(3):
                        s[c * GATHER + i] = face[c]
                        s[(3 + c) * GATHER + i] = np.float32(rows[k, ANCHOR + c])
            for j in range(n):
                columns[count + j] = x + j
            count += n
        x = end
    return count, x
