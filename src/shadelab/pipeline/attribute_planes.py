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
which LLVM vectorises. The triangles a cap is cut into, and the two triangles of a side
quad, are one run where they were many.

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

from ..jit.specialise import call_fast
from .normal_field import tube_normals, tube_off, tube_run, tube_sign
from .setup import IW0, ORIG, ROW_HI, ROW_LO, SUB, WREF, X0, X1, X2, Y0, Y1, Y2
from .work_queue import run_shared, take

__all__ = ["PlaneKeys", "plane_keys", "AttributePlanes", "attribute_planes", "original_of", "Gathered", "gathered",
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
_ZERO = np.float32(0.0)
_NORMAL_MIN = np.float32(1e-12)
_W_MIN = np.float32(1e-30)  # 1/w relative to the run's start: floored before the reciprocal
_NORMAL_MAX = np.float32(np.finfo(np.float32).max)
# A relative normal shorter than this is taken as vanished: below it its squares are
# subnormal in float32 and its length loses bits.
_LENGTH_MIN = np.float32(1e-18)
# The SingleFrame puts the body within distance 1 of the eye: no sample's coordinate
# reaches this, and a clamp to it keeps any value an ill-conditioned run made finite.
_POINT_MAX = np.float32(4.0)
# What the tube's loops (normal_field.py) need of the gather's: the scratch's layout (its
# seventh row holds each slot's tube sign, written only where a frame has a field), and
# _run's floor of 1/w and clamp of the point.
_TUBE_LAYOUT = (_N, _P, np.uint64(6 * GATHER), _W_MIN, _POINT_MAX)
_START_MAX = 1e30  # a run's starts and steps, so that start + step * GATHER stays finite
# Rows from which attribute_planes solves them in parallel: below, starting the threads
# costs more than the solves (about 0.15 us a row).
PARALLEL_ROWS = 2048
ROW_CHUNK = 512  # rows a work item of the shared solve (work_queue.run_shared)


class PlaneKeys(NamedTuple):
    """The mesh's triangles grouped by the planes they share (for one choice of normals)."""

    key: np.ndarray  # (T,) int64: the key of each triangle
    representative: np.ndarray  # (K,) int64: per key, the triangle its planes are solved from


def plane_keys(mesh, normals: np.ndarray, field_triangles: np.ndarray | None = None) -> PlaneKeys:
    """The PlaneKeys of ``mesh`` (a geometry.mesh.Mesh) with vertex ``normals`` (N, 3):
    one key per polygon over which the normals and points are affine (checked against
    the polygon's largest triangle), one key per triangle elsewhere. ``field_triangles``
    ((T,) bool, or None): triangles on a normal field (normal_field.py: the torus hull's
    tube), whose interpolated normals the gather never reads: only their points need be
    affine. So each planar quad of the tube is one key, not two: half the rows to solve,
    and runs of samples twice as long."""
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
    if field_triangles is not None:
        off_normals &= ~field_triangles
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
    """One frame's planes: the row of each set-up triangle, and the rows; and the normal
    field the gather evaluates instead of the interpolated normal (normal_field.py: None
    for every body but the torus hull), as a TubeField's two arrays, members of their own:
    the per-pixel pass's parallel twin (work_queue.py) takes arrays in a tuple, not a
    tuple in a tuple."""

    row: np.ndarray  # (M,) int32 per set-up triangle (empty slots: -1)
    planes: np.ndarray  # (R, PLANE_COLS) float64
    tube: object = None  # None or normal_field.TubeField.geometry: (TUBE_COLS,) float32
    tube_sign: object = None  # None or normal_field.TubeField.row_sign: (R,) int8


@njit(cache=True, error_model="numpy", inline="always")
def original_of(tri_i, t):
    """(original triangle, side: 1 for a back face) of set-up triangle t."""
    orig = tri_i[t, ORIG]
    if orig < 0:
        return -1 - orig, 1
    return orig, 0


@njit(cache=True, error_model="numpy", inline="always")
def _store_planes(planes, r, f, cx, cy, c1):
    planes[r, 3 * f], planes[r, 3 * f + 1], planes[r, 3 * f + 2] = cx, cy, c1


# The two solvers are written in scalars (no small arrays): numba's compile of this file is
# part of the first-ever render's wait.
@njit(cache=True, error_model="numpy")
def _solve_key(rep, sign, surface, p_clip, frame, width, height, planes, r):
    """The planes of key triangle ``rep`` (side sign) into planes[r], solved in
    homogeneous window coordinates; False where they are ill-conditioned."""
    tris, nrm, pos = surface.triangles, surface.n_world, surface.p_world
    origin, scale = frame.origin, frame.scale
    v0, v1, v2 = tris[rep, 0], tris[rep, 1], tris[rep, 2]
    # Rows: window x * w and y * w (transforms.window_from_ndc, times w), and w; each
    # normalised (its equation scaled with it), so that the determinant is a sine.
    a0, a1, a2 = (p_clip[v0, 0] + p_clip[v0, 3]) * 0.5 * width, (p_clip[v0, 3] - p_clip[v0, 1]) * 0.5 * height, p_clip[v0, 3]
    b0, b1, b2 = (p_clip[v1, 0] + p_clip[v1, 3]) * 0.5 * width, (p_clip[v1, 3] - p_clip[v1, 1]) * 0.5 * height, p_clip[v1, 3]
    c0, c1, c2 = (p_clip[v2, 0] + p_clip[v2, 3]) * 0.5 * width, (p_clip[v2, 3] - p_clip[v2, 1]) * 0.5 * height, p_clip[v2, 3]
    sa = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
    sb = math.sqrt(b0 * b0 + b1 * b1 + b2 * b2)
    sc = math.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
    if not (sa > 0.0 and sb > 0.0 and sc > 0.0 and sa < math.inf and sb < math.inf and sc < math.inf):
        return False
    sa, sb, sc = 1.0 / sa, 1.0 / sb, 1.0 / sc
    a0, a1, a2, b0, b1, b2, c0, c1, c2 = a0 * sa, a1 * sa, a2 * sa, b0 * sb, b1 * sb, b2 * sb, c0 * sc, c1 * sc, c2 * sc
    # The inverse's columns (the adjugate over the determinant): coefficients = inv @ values.
    k00, k10, k20 = b1 * c2 - b2 * c1, b2 * c0 - b0 * c2, b0 * c1 - b1 * c0
    det = a0 * k00 + a1 * k10 + a2 * k20
    if not abs(det) >= _MIN_SINE:
        return False
    k01, k11, k21 = a2 * c1 - a1 * c2, a0 * c2 - a2 * c0, a1 * c0 - a0 * c1
    k02, k12, k22 = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
    inv_det = 1.0 / det
    for f in range(7):  # vertex values of function f, each scaled as its row was
        if f < 3:
            u0, u1, u2 = sign * nrm[v0, f] * sa, sign * nrm[v1, f] * sb, sign * nrm[v2, f] * sc
        elif f < 6:
            o = origin[f - 3]
            u0, u1, u2 = (pos[v0, f - 3] - o) * scale * sa, (pos[v1, f - 3] - o) * scale * sb, (pos[v2, f - 3] - o) * scale * sc
        else:
            u0, u1, u2 = sa, sb, sc
        _store_planes(planes, r, f, (k00 * u0 + k01 * u1 + k02 * u2) * inv_det,
                      (k10 * u0 + k11 * u1 + k12 * u2) * inv_det, (k20 * u0 + k21 * u1 + k22 * u2) * inv_det)
    planes[r, OX], planes[r, OY] = 0.0, 0.0
    for c in range(3):
        planes[r, ANCHOR + c] = (pos[v0, c] - origin[c]) * scale
    return True


@njit(cache=True, error_model="numpy")
def _fit_setup_triangle(t, setup, surface, frame, planes, r):
    """Planes of set-up triangle t alone into planes[r]: the affine functions through its
    snapped window vertices of a/w and 1/w (1/w relative to its largest, as float32
    needs), which is what its perspective-correct barycentric interpolation computes.
    A vertex is resolved through the clipping weights onto the original triangle."""
    tri_i, tri_f, weights, tris = setup.tri_i, setup.tri_f, setup.weights, surface.triangles
    orig, side = original_of(tri_i, t)
    sign = -1.0 if side == 1 else 1.0
    w = tri_i[t, WREF]
    iw_max = max(tri_f[t, IW0], tri_f[t, IW0 + 1], tri_f[t, IW0 + 2])
    ox, oy = tri_i[t, X0] / SUB, tri_i[t, Y0] / SUB
    dx1, dy1 = tri_i[t, X1] / SUB - ox, tri_i[t, Y1] / SUB - oy
    dx2, dy2 = tri_i[t, X2] / SUB - ox, tri_i[t, Y2] / SUB - oy
    inv_det = 1.0 / (dx1 * dy2 - dx2 * dy1)  # twice the area: never 0 for a set-up triangle
    i0, i1, i2 = tris[orig, 0], tris[orig, 1], tris[orig, 2]
    for f in range(7):
        u0 = u1 = u2 = 0.0
        for k in range(3):  # set-up vertex k's value of function f, times its relative 1/w
            if w < 0:  # unclipped: the original's vertex j (-2: 1 and 2 swapped)
                j = 3 - k if w == -2 and k > 0 else k
                g0, g1, g2 = (1.0 if j == 0 else 0.0), (1.0 if j == 1 else 0.0), (1.0 if j == 2 else 0.0)
            else:  # clipped: row k of the clipping weights over the original's vertices
                g0, g1, g2 = weights[w, k, 0], weights[w, k, 1], weights[w, k, 2]
            if f < 3:
                value = sign * (g0 * surface.n_world[i0, f] + g1 * surface.n_world[i1, f] + g2 * surface.n_world[i2, f])
            elif f < 6:
                p = surface.p_world
                value = (g0 * p[i0, f - 3] + g1 * p[i1, f - 3] + g2 * p[i2, f - 3] - frame.origin[f - 3]) * frame.scale
                if k == 0:
                    planes[r, ANCHOR + f - 3] = value
            else:
                value = 1.0
            value *= tri_f[t, IW0 + k] / iw_max
            if k == 0:
                u0 = value
            elif k == 1:
                u1 = value
            else:
                u2 = value
        d1, d2 = u1 - u0, u2 - u0
        _store_planes(planes, r, f, (d1 * dy2 - d2 * dy1) * inv_det, (dx1 * d2 - dx2 * d1) * inv_det, u0)
    planes[r, OX], planes[r, OY] = ox, oy


@njit(cache=True, error_model="numpy", nogil=True)
def _assign_rows(tri_i, keys, row, first):
    """Pass 1 of attribute_planes: each set-up triangle's row, one per key and side in the
    order of their first triangles (``first[r]``, the triangle row r is solved from);
    -1 for empty slots. Returns how many rows."""
    row_of = np.full(2 * keys.representative.shape[0], -1, np.int64)  # per key and side
    count = 0
    for t in range(tri_i.shape[0]):
        if tri_i[t, ROW_LO] > tri_i[t, ROW_HI]:
            row[t] = -1
            continue
        orig, side = original_of(tri_i, t)
        slot = 2 * keys.key[orig] + side
        r = row_of[slot]
        if r == -1:
            r = count
            row_of[slot] = r
            first[r] = t
            count += 1
        row[t] = r
    return count


@njit(cache=True, error_model="numpy", nogil=True)
def _solve_row(r, setup, surface, keys, p_clip, frame, width, height, first, planes, solved):
    """Row r's planes from its key's triangle (``solved[r]`` False where those are
    ill-conditioned: _own_rows then fits them), and the polygon's face normal."""
    t = first[r]
    orig, side = original_of(setup.tri_i, t)
    sign = -1.0 if side == 1 else 1.0
    solved[r] = _solve_key(keys.representative[keys.key[orig]], sign, surface, p_clip, frame, width, height,
                           planes, r)
    polygon = surface.triangle_polygon[orig]
    for c in range(3):
        planes[r, FACE + c] = sign * surface.face_n_world[polygon, c]


@njit(cache=True, error_model="numpy", nogil=True)
def _solve_rows(queue, setup, surface, keys, p_clip, frame, width, height, first, count, chunk_rows, planes,
                solved):
    """Pass 2 of attribute_planes: _solve_row for each row, in chunks of ``chunk_rows``
    rows taken from ``queue`` (work_queue.run_shared)."""
    chunk = take(queue)
    while chunk * chunk_rows < count:
        for r in range(chunk * chunk_rows, min(count, (chunk + 1) * chunk_rows)):
            _solve_row(r, setup, surface, keys, p_clip, frame, width, height, first, planes, solved)
        chunk = take(queue)


# The fallback fit is a pass of its own, not a branch of _solve_row: a frame that never
# needs it (the default scene's first frame) does not compile it (1.5 of the attribute
# planes' 4 CPU s of compile, docs/jit.md).
@njit(cache=True, error_model="numpy", nogil=True)
def _own_rows(setup, surface, frame, row, first, count, planes, solved):
    """Pass 3 of attribute_planes, where some key's planes are ill-conditioned (a polygon
    seen edge-on: rare): such a row is fitted to its first set-up triangle alone, and the
    key's other set-up triangles each get a row of their own, fitted to them alone (the
    face normal as in _solve_row). Returns how many rows in all."""
    tri_i = setup.tri_i
    for r in range(count):
        if not solved[r]:  # _solve_key wrote nothing into the row
            _fit_setup_triangle(first[r], setup, surface, frame, planes, r)
    for t in range(tri_i.shape[0]):
        r = row[t]
        if r < 0 or solved[r] or first[r] == t:
            continue
        _fit_setup_triangle(t, setup, surface, frame, planes, count)
        orig, side = original_of(tri_i, t)
        sign = -1.0 if side == 1 else 1.0
        polygon = surface.triangle_polygon[orig]
        for c in range(3):
            planes[count, FACE + c] = sign * surface.face_n_world[polygon, c]
        row[t] = count
        count += 1
    return count


def attribute_planes(setup, surface, keys, p_clip, frame, width, height) -> AttributePlanes:
    """The AttributePlanes of the set-up triangles (of a width x height sample grid),
    their points in the SingleFrame ``frame``; ``keys`` the mesh's PlaneKeys.

    In three passes, so that the solves run in parallel: a curved body has a key per
    triangle (tens of thousands), and solving them one after another took 4 ms of a
    62,000-triangle frame on one core. Each row is solved from the same triangle and
    inputs as in one sequential pass, so the planes do not depend on the threads."""
    n = setup.tri_i.shape[0]
    row, first = np.empty(n, np.int32), np.empty(n, np.int64)
    planes = np.empty((n, PLANE_COLS))  # at most one row per set-up triangle
    solved = np.empty(n, np.bool_)
    count = call_fast(_assign_rows, setup.tri_i, keys, row, first)
    if count:
        chunk_rows = ROW_CHUNK if count >= PARALLEL_ROWS else count  # one item: the caller alone
        run_shared(_solve_rows, -(-count // chunk_rows), setup, surface, keys, p_clip, frame, width, height, first,
                   count, chunk_rows, planes, solved)
        if not solved[:count].all():
            count = call_fast(_own_rows, setup, surface, frame, row, first, count, planes, solved)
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
    samples = np.empty(7 * GATHER, np.float32)  # normals, points, the tube's signs (_TUBE_LAYOUT)
    return Gathered(np.empty(GATHER, np.int64), samples, samples[:3 * GATHER].reshape((3, GATHER)),
                    samples[3 * GATHER:6 * GATHER].reshape((3, GATHER)))


# LLVM's inlining (forceinline), not numba's: gather_span calls it 13 times, and numba's
# inline="always" typed and lowered a copy for each.
@njit(cache=True, error_model="numpy", forceinline=True)
def _start(value):
    """A float64 start or step as float32, within +-_START_MAX (NaN, which no finite
    frame makes, to the lower bound)."""
    if value > _START_MAX:
        return np.float32(_START_MAX)
    if value >= -_START_MAX:
        return np.float32(value)
    return np.float32(-_START_MAX)


# forceinline (LLVM's): numba's own inlining does not reach a call inside a function it
# inlines (_run), and a call left in the loop keeps it scalar.
@njit(cache=True, error_model="numpy", forceinline=True)
def _sample(i, s, nx, ny, nz, px, py, pz, uw, fx, fy, fz):
    """Slot i of the scratch from the functions' values at a sample: the normal (n/w,
    relative) renormalised, or the face's normal where it vanishes; the point divided by
    the relative 1/w uw, clamped."""
    inv = _ONE / uw
    length = math.sqrt(nx * nx + ny * ny + nz * nz)
    # The normal is n / w relative: its length against the floor in the same units.
    ok = (length > max(_NORMAL_MIN * uw, _LENGTH_MIN)) & (length <= _NORMAL_MAX)  # no branch: it vectorises
    scale = _ONE / (length if ok else _ONE)
    s[_N[0] + i] = nx * scale if ok else fx
    s[_N[1] + i] = ny * scale if ok else fy
    s[_N[2] + i] = nz * scale if ok else fz
    s[_P[0] + i] = min(max(px * inv, -_POINT_MAX), _POINT_MAX)
    s[_P[1] + i] = min(max(py * inv, -_POINT_MAX), _POINT_MAX)
    s[_P[2] + i] = min(max(pz * inv, -_POINT_MAX), _POINT_MAX)


@njit(cache=True, error_model="numpy", inline="always")
def _run(n, at, s, start, step, face):
    """n samples from slot ``at`` on: per function f, start[f] + step[f] * j, 1/w
    relative to the run's first sample."""
    s_nx, s_ny, s_nz, s_px, s_py, s_pz, s_w = start
    d_nx, d_ny, d_nz, d_px, d_py, d_pz, d_w = step
    fx, fy, fz = face
    for j in range(n):
        jf = np.float32(j)
        # unsigned slot: numba's negative-index wrap would hide the stride from LLVM
        _sample(at + np.uint64(j), s, s_nx + d_nx * jf, s_ny + d_ny * jf, s_nz + d_nz * jf, s_px + d_px * jf,
                s_py + d_py * jf, s_pz + d_pz * jf, max(s_w + d_w * jf, _W_MIN), fx, fy, fz)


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
            sign = tube_sign(planes.tube_sign, k)  # the constant 0 unless a field is there (normal_field.py)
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
                if n == 1 and sign == 0:  # most runs between slivers: the loop's set-up and the steps skipped
                    _sample(np.uint64(count), s, start[0], start[1], start[2], start[3], start[4], start[5], _ONE,
                            face[0], face[1], face[2])
                    tube_off(planes.tube, n, np.uint64(count), s, _TUBE_LAYOUT)
                else:
                    step = (_start(rows[k, 0] * rel), _start(rows[k, 3] * rel), _start(rows[k, 6] * rel),
                            _start(rows[k, 9] * rel), _start(rows[k, 12] * rel), _start(rows[k, 15] * rel),
                            _start(rows[k, 3 * _IW] * rel))
                    if sign == 0:
                        _run(n, np.uint64(count), s, start, step, face)
                        tube_off(planes.tube, n, np.uint64(count), s, _TUBE_LAYOUT)
                    else:  # the tube: the points, its normals later (normal_field.py)
                        tube_run(planes.tube, sign, n, np.uint64(count), s, start, step, face, _TUBE_LAYOUT)
            elif sign == 0:  # planes that cannot be evaluated here: the face's normal at its anchor
                for j in range(n):
                    i = count + j
                    for c in range(3):
                        s[c * GATHER + i] = face[c]
                        s[(3 + c) * GATHER + i] = np.float32(rows[k, ANCHOR + c])
                tube_off(planes.tube, n, np.uint64(count), s, _TUBE_LAYOUT)
            else:  # the same on the tube: the field's normal at the anchor (tube_normals)
                anchor = (_ONE, _ONE, _ONE, np.float32(rows[k, ANCHOR]), np.float32(rows[k, ANCHOR + 1]),
                          np.float32(rows[k, ANCHOR + 2]), _ONE)
                still = (_ZERO, _ZERO, _ZERO, _ZERO, _ZERO, _ZERO, _ZERO)
                tube_run(planes.tube, sign, n, np.uint64(count), s, anchor, still, face, _TUBE_LAYOUT)
            for j in range(n):
                columns[count + j] = x + j
            count += n
        x = end
    # The tube's normals at the gathered points, in one loop over all of them (runs on it
    # are short: normal_field.py); nothing unless a field is there.
    tube_normals(planes.tube, count, s, _TUBE_LAYOUT)
    return count, x
