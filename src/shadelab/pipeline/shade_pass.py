"""Deferred shading over the visibility buffer: per sample, the original triangle and its
perspective-correct barycentrics give the interpolated attributes, then the colour.

Interpolation (RenderSettings.interpolation):
  FLAT       one colour per polygon (lit at its centroid with its plane's normal)
  GOURAUD    colours lit and tone-mapped (the lab: clamped) at the vertices, interpolated
  PER_PIXEL  normal and position interpolated, the normal renormalised, lit per sample
             ("phong" in the scene: Phong's interpolation, whatever the lighting model)

Both kernels take bundles: the visibility buffer (framebuffer.VisBuffer) and the target
(framebuffer.Target); ``shade_interpolated`` the set-up triangles (setup.Triangles) and
the surface (Surface) too, ``shade_per_pixel`` instead their corner table
(``corner_table``, made from those two).
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit, prange

from ..shading.models import EYE, LIGHT, clamp01, shade_samples
from ..shading.entry_points import call_rows
from ..shading.single import single
from ..shading.specialise import call_fast
from .framebuffer import fill_row, flat_rows, put_rgb
from .setup import IW0, IW1, IW2, ORIG, ROW_HI, ROW_LO, WREF
from .tonemap import is_plain_clamp, tone_map_rows

__all__ = ["Surface", "shade_interpolated", "shade_per_pixel", "original_barycentrics", "corner_table",
           "shade_samples_single", "SingleFrame", "single_frame", "per_pixel_inputs"]

# The per-pixel pass lights in float32 (shading/single.py): the row kernel's float32 twin,
# which it calls through its entry point (shading/entry_points.py).
shade_samples_single = single(shade_samples)
_ONE = np.float32(1.0)
_NORMAL_MIN = np.float32(1e-12)


class Surface(NamedTuple):
    """The mesh as the shading pass reads it, world space."""

    triangles: np.ndarray  # (T, 3) int64 render-vertex indices
    triangle_polygon: np.ndarray  # (T,) int64
    p_world: np.ndarray  # (N, 3) render-vertex positions
    n_world: np.ndarray  # (N, 3) unit render-vertex normals
    face_n_world: np.ndarray  # (P, 3) unit polygon normals
    vertex_colour: np.ndarray  # (2, N, 3) Gouraud colours, front then back faces; (2, 1, 3) unused
    polygon_colour: np.ndarray  # (2, P, 3) flat colours, likewise


class SingleFrame(NamedTuple):
    """Where the float32 pass works: world points p as (p - origin) * scale. Scene lengths
    reach 1e60 and 1e-60 (scene.LENGTH_MAX, _MIN, times the scale), which float32 holds
    neither of, nor their squares; in this frame the eye is at 0 and the farthest vertex at
    distance 1. l and v are unit vectors, the same in either frame: the lighting does not
    change, only its rounding."""

    origin: np.ndarray  # (3,) float64, the eye
    scale: float
    params: np.ndarray  # the parameter block in this frame, float32


# A light this far (in the frame's units: times the body's reach) is taken as this far:
# its direction from any vertex then changes by under 1e-12 rad, far below float32's
# 6e-8, and its squared distance (1e24) stays finite in float32.
LIGHT_FAR = 1e12


def single_frame(params: np.ndarray, p_world: np.ndarray) -> SingleFrame:
    """The float32 pass's frame for the parameter block ``params`` (shading.models) and
    the render vertices p_world (N, 3)."""
    origin = np.array(params[EYE:EYE + 3], np.float64)
    offsets = p_world - origin  # squares within 4e120: a normal double (scene.LENGTH_MAX)
    reach = math.sqrt(float(np.einsum("ij,ij->i", offsets, offsets).max())) if len(p_world) else 0.0
    scale = 1.0 / reach if reach > 0.0 else 1.0
    light = (params[LIGHT:LIGHT + 3] - origin) * scale
    distance = float(np.linalg.norm(light))
    if distance > LIGHT_FAR:
        light *= LIGHT_FAR / distance
    single_params = params.astype(np.float32)
    single_params[EYE:EYE + 3] = 0.0
    single_params[LIGHT:LIGHT + 3] = light
    return SingleFrame(origin, scale, single_params)


def per_pixel_inputs(params: np.ndarray, setup, surface) -> tuple[SingleFrame, np.ndarray]:
    """(the SingleFrame, the corner table in it) the float32 pass reads: one place, for the
    image (Renderer) and the float buffers' read-back alike, so that both round the same."""
    space = single_frame(params, surface.p_world)
    return space, call_fast(corner_table, setup, surface, space)


class RowScratch(NamedTuple):
    """One row's gathered samples: their columns, unit normals and world points (3, W,
    float32); and, on the way, their set-up triangles and screen-space barycentrics l1, l2
    (2, W, float32, as the visibility buffer holds them)."""

    columns: np.ndarray
    normals: np.ndarray
    points: np.ndarray
    triangles: np.ndarray
    lambdas: np.ndarray


@njit(cache=True)
def row_scratch(width):
    """Scratch for one row of ``width`` samples."""
    return RowScratch(np.empty(width, np.int64), np.empty((3, width), np.float32),
                      np.empty((3, width), np.float32), np.empty(width, np.int64), np.empty((2, width), np.float32))


# The corner table: per set-up triangle, what a sample's gather reads, so that it reads one
# row of one array. For each of its three vertices k, at CORNER_STRIDE * k: the normal
# (negated on a back face) and the world point, resolved through the clipping weights onto
# the original triangle, then 1/w; at FACE_N, the polygon's unit normal (negated likewise),
# used where the interpolated normal vanishes. The gather alone, on 800x600 frames, one
# thread, minimum of 9 blocks (in-process A/B): looking up the original triangle's indices,
# weights and vertices per sample took a third more time (64 segments: 31 against 23 ns a
# sample, and 51 against 35 on a busier host; 4096: 62 against 40) than the table, whose
# fill took 14-25 us for 252 triangles and 0.7 ms for 16,380.
CORNER_N, CORNER_P, CORNER_IW, CORNER_STRIDE = 0, 3, 6, 7
FACE_N = 3 * CORNER_STRIDE
CORNER_COLS = FACE_N + 3


# The per-pixel helpers take arrays, not bundles, and are inlined: a call per pixel with
# bundles passed by value halved the pass's speed, and numba's inlining of functions that
# take a tuple gave wrong colours.
@njit(cache=True, error_model="numpy", inline="always")
def _weights(t, l1, l2, tri_i, tri_f, weights):
    """Perspective-correct weights (q0, q1, q2) over set-up triangle t's original triangle."""
    q0 = (1.0 - l1 - l2) * tri_f[t, IW0]
    q1 = l1 * tri_f[t, IW1]
    q2 = l2 * tri_f[t, IW2]
    inv = 1.0 / (q0 + q1 + q2)
    q0, q1, q2 = q0 * inv, q1 * inv, q2 * inv
    w = tri_i[t, WREF]
    if w == -1:
        return q0, q1, q2
    if w == -2:
        return q0, q2, q1
    return (q0 * weights[w, 0, 0] + q1 * weights[w, 1, 0] + q2 * weights[w, 2, 0],
            q0 * weights[w, 0, 1] + q1 * weights[w, 1, 1] + q2 * weights[w, 2, 1],
            q0 * weights[w, 0, 2] + q1 * weights[w, 1, 2] + q2 * weights[w, 2, 2])


@njit(cache=True, error_model="numpy")
def original_barycentrics(t, l1, l2, setup):
    """Perspective-correct weights (q0, q1, q2) over set-up triangle t's original triangle."""
    return _weights(t, l1, l2, setup.tri_i, setup.tri_f, setup.weights)


@njit(cache=True, error_model="numpy", inline="always")
def _original(tri_i, t):
    """(original triangle, side: 1 for a back face) of set-up triangle t."""
    orig = tri_i[t, ORIG]
    if orig < 0:
        return -1 - orig, 1
    return orig, 0


@njit(cache=True, error_model="numpy", parallel=True, nogil=True)
def shade_interpolated(vis, setup, surface, target, flat, background):
    """Flat (polygon colours) or Gouraud (vertex colours, interpolated) over the frame,
    the background (framebuffer.Background) where nothing is seen."""
    # Bundles unpacked before prange: numba loses stores through a tuple's field inside a
    # parallel loop; and the per-pixel helpers take arrays, so they inline.
    vis_tri, l1s, l2s = vis.tri, vis.l1, vis.l2
    tri_i, tri_f, weights = setup.tri_i, setup.tri_f, setup.weights
    polygon_colour, vertex_colour, tri_poly, tris = (surface.polygon_colour, surface.vertex_colour,
                                                     surface.triangle_polygon, surface.triangles)
    colour, image, direct = target.colour, target.image, target.direct
    spans, row_8bit, row_float = vis.spans, background.row_8bit, background.row_float
    flat_8bit, flat_float = flat_rows(target)
    height, width = vis_tri.shape
    for y in prange(height):
        fill_row(flat_8bit, flat_float, direct, row_8bit, row_float, y)  # then the samples drawn over it
        for x in range(spans[y, 0], spans[y, 1] + 1):
            t = vis_tri[y, x]
            if t < 0:
                continue
            orig, side = _original(tri_i, t)
            if flat:
                pc = polygon_colour[side, tri_poly[orig]]
                put_rgb(colour, image, direct, y, x, pc[0], pc[1], pc[2])
                continue
            q0, q1, q2 = _weights(t, l1s[y, x], l2s[y, x], tri_i, tri_f, weights)
            vc = vertex_colour[side]
            i0, i1, i2 = tris[orig, 0], tris[orig, 1], tris[orig, 2]
            put_rgb(colour, image, direct, y, x, q0 * vc[i0, 0] + q1 * vc[i1, 0] + q2 * vc[i2, 0],
                    q0 * vc[i0, 1] + q1 * vc[i1, 1] + q2 * vc[i2, 1],
                    q0 * vc[i0, 2] + q1 * vc[i1, 2] + q2 * vc[i2, 2])


@njit(cache=True, error_model="numpy", parallel=True, nogil=True)
def shade_per_pixel(vis, corners, target, entry, params, tone, background, chunks):
    """Per-sample lighting with the float32 row kernel at ``entry`` (the address
    shading.entry_points.lit_entry gives for the frame's kernel key: the row kernel is
    specialised on its key, and this pass is compiled once for all keys).

    Row by row in two steps: the interpolated normals and positions of the row's covered
    samples are gathered into arrays, then the row kernel runs over them (vectorised), then
    the tone map (tonemap.py; skipped for the lab's plain clamp, which the store does).
    Gather and lighting are float32 (the row kernel is ``shade_samples``' twin), in the
    corners' SingleFrame, whose float32 parameter block ``params`` is; the tone map and
    the store round as the float buffers' encode does. The background is a
    framebuffer.Background."""
    height, width = vis.tri.shape
    colour, image, direct = target.colour, target.image, target.direct
    spans, row_8bit, row_float = vis.spans, background.row_8bit, background.row_float
    flat_8bit, flat_float = flat_rows(target)
    plain_clamp = is_plain_clamp(tone)
    chunks = min(height, chunks)  # about four per thread
    for chunk in prange(chunks):
        # Scratch rows, one set per chunk: separate arrays (slices of one shared array
        # stopped the lighting loop from vectorising), allocated once, not once a row.
        row = row_scratch(width)
        columns, normals, points = row.columns, row.normals, row.points
        lit = np.empty((3, width), np.float32)
        for y in range(chunk, height, chunks):  # rows dealt round-robin over the frame
            # The whole row to the background in one vector copy, then the covered samples
            # over it: per sample, the background cost the gather's listing loop a store
            # and a branch across the whole row (at 1920 x 1080 and 512 segments, 10%
            # covered, the pass took 7.5 ms that way and 6.7 ms this, in-process A/B).
            fill_row(flat_8bit, flat_float, direct, row_8bit, row_float, y)
            if spans[y, 0] <= spans[y, 1]:
                count = _gather_row(vis, corners, y, row)
                call_rows(entry, params, count, normals, points, lit)
                if not plain_clamp:  # in place; the store's clamp then changes nothing
                    tone_map_rows(lit, count, tone)
                for i in range(count):
                    put_rgb(colour, image, direct, y, columns[i], clamp01(lit[0, i]), clamp01(lit[1, i]),
                            clamp01(lit[2, i]))


@njit(cache=True, error_model="numpy", nogil=True)
def corner_table(setup, surface, frame):
    """The (M, CORNER_COLS) float32 corner table of the set-up triangles (empty slots 0),
    its points in the SingleFrame ``frame``.

    One thread: as a parallel loop it compiled in 3.1 s, which the first-ever render
    (25 s here) paid in full, to save about half of its 0.37 ms at 16,380 slots (minimum
    of 7 blocks; 0.52 ms before unclipped triangles were copied rather than weighted)."""
    tri_i, tri_f, weights = setup.tri_i, setup.tri_f, setup.weights
    nrm, pos, tris, tri_poly, face_n = (surface.n_world, surface.p_world, surface.triangles,
                                        surface.triangle_polygon, surface.face_n_world)
    origin, scale = frame.origin, frame.scale
    table = np.empty((tri_i.shape[0], CORNER_COLS), np.float32)  # not zeroed: 1.5 MB at 16,380 slots
    for t in range(tri_i.shape[0]):
        if tri_i[t, ROW_LO] > tri_i[t, ROW_HI]:
            table[t] = 0.0
            continue
        orig, side = _original(tri_i, t)
        sign = -1.0 if side == 1 else 1.0
        w = tri_i[t, WREF]
        # 1/w relative to the triangle's largest: the weights need only their ratios, and
        # 1/w itself reaches 1e-60 (scene.LENGTH_MAX), 0 in float32; the ratios are at
        # least near / far >= 1e-4 (camera._NEAR_FLOOR).
        iw_max = max(tri_f[t, IW0], tri_f[t, IW1], tri_f[t, IW2])
        for k in range(3):
            at = CORNER_STRIDE * k
            table[t, at + CORNER_IW] = tri_f[t, IW0 + k] / iw_max
            if w < 0:  # unclipped: set-up vertex k is the original's vertex j (-2: 1 and 2 swapped)
                v = tris[orig, 3 - k if w == -2 and k > 0 else k]
                for c in range(3):
                    table[t, at + CORNER_N + c] = sign * nrm[v, c]
                    table[t, at + CORNER_P + c] = (pos[v, c] - origin[c]) * scale
                continue
            # clipped: set-up vertex k is row k of the clipping weights over the original's vertices
            a0, a1, a2 = weights[w, k, 0], weights[w, k, 1], weights[w, k, 2]
            i0, i1, i2 = tris[orig, 0], tris[orig, 1], tris[orig, 2]
            for c in range(3):
                table[t, at + CORNER_N + c] = sign * (a0 * nrm[i0, c] + a1 * nrm[i1, c] + a2 * nrm[i2, c])
                table[t, at + CORNER_P + c] = (a0 * pos[i0, c] + a1 * pos[i1, c] + a2 * pos[i2, c] - origin[c]) * scale
        p = tri_poly[orig]
        for c in range(3):
            table[t, FACE_N + c] = sign * face_n[p, c]
    return table


@njit(cache=True, error_model="numpy", nogil=True)
def _gather_row(vis, corners, y, row):
    """The covered samples of row y into the scratch row: their columns, and their
    interpolated unit normals (flipped on back faces) and world points. Returns how many.

    In two loops: the covered samples of the row's span (VisBuffer.spans) are listed
    first, so that the second, which interpolates, runs without a branch on coverage and
    reads only the corner table."""
    columns, normals, points, tris, lambdas = row.columns, row.normals, row.points, row.triangles, row.lambdas
    vis_tri, l1s, l2s = vis.tri, vis.l1, vis.l2
    count = 0
    for x in range(vis.spans[y, 0], vis.spans[y, 1] + 1):
        t = vis_tri[y, x]
        if t >= 0:
            columns[count], tris[count] = x, t
            lambdas[0, count], lambdas[1, count] = l1s[y, x], l2s[y, x]
            count += 1
    for i in range(count):
        c = corners[tris[i]]
        l1, l2 = lambdas[0, i], lambdas[1, i]
        # Perspective-correct weights over the set-up triangle's vertices (as _weights).
        q0 = (_ONE - l1 - l2) * c[CORNER_IW]
        q1 = l1 * c[CORNER_STRIDE + CORNER_IW]
        q2 = l2 * c[2 * CORNER_STRIDE + CORNER_IW]
        inv = _ONE / (q0 + q1 + q2)
        q0, q1, q2 = q0 * inv, q1 * inv, q2 * inv
        nx = q0 * c[0] + q1 * c[CORNER_STRIDE] + q2 * c[2 * CORNER_STRIDE]
        ny = q0 * c[1] + q1 * c[CORNER_STRIDE + 1] + q2 * c[2 * CORNER_STRIDE + 1]
        nz = q0 * c[2] + q1 * c[CORNER_STRIDE + 2] + q2 * c[2 * CORNER_STRIDE + 2]
        fx, fy, fz = c[FACE_N], c[FACE_N + 1], c[FACE_N + 2]  # read unconditionally: no branch
        length = math.sqrt(nx * nx + ny * ny + nz * nz)
        ok = length > _NORMAL_MIN  # else opposite vertex normals cancel: the face's own normal
        scale = _ONE / (length if ok else _ONE)
        normals[0, i] = nx * scale if ok else fx
        normals[1, i] = ny * scale if ok else fy
        normals[2, i] = nz * scale if ok else fz
        for k in range(3):
            points[k, i] = (q0 * c[CORNER_P + k] + q1 * c[CORNER_STRIDE + CORNER_P + k]
                            + q2 * c[2 * CORNER_STRIDE + CORNER_P + k])
    return count
