"""Deferred shading over the visibility buffer: per sample, the original triangle and its
perspective-correct barycentrics give the interpolated attributes, then the colour.

Interpolation (RenderSettings.interpolation):
  FLAT       one colour per polygon (lit at its centroid with its plane's normal)
  GOURAUD    colours lit and tone-mapped (the lab: clamped) at the vertices, interpolated
  PER_PIXEL  normal and position interpolated, the normal renormalised, lit per sample
             ("phong" in the scene: Phong's interpolation, whatever the lighting model)

Both kernels take bundles: the visibility buffer (framebuffer.VisBuffer), the set-up
triangles (setup.Triangles), the surface (Surface) and the target (framebuffer.Target).
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import literally, njit, prange

from ..shading.models import clamp01, shade_samples
from .framebuffer import put_rgb, to_8bit
from .setup import IW0, IW1, IW2, ORIG, WREF
from .tonemap import is_plain_clamp, tone_map_rows

__all__ = ["Surface", "shade_interpolated", "shade_per_pixel", "original_barycentrics"]


class Surface(NamedTuple):
    """The mesh as the shading pass reads it, world space."""

    triangles: np.ndarray  # (T, 3) int64 render-vertex indices
    triangle_polygon: np.ndarray  # (T,) int64
    p_world: np.ndarray  # (N, 3) render-vertex positions
    n_world: np.ndarray  # (N, 3) unit render-vertex normals
    face_n_world: np.ndarray  # (P, 3) unit polygon normals
    vertex_colour: np.ndarray  # (2, N, 3) Gouraud colours, front then back faces; (2, 1, 3) unused
    polygon_colour: np.ndarray  # (2, P, 3) flat colours, likewise


class RowScratch(NamedTuple):
    """One row's gathered samples: their columns, unit normals and world points (3, W)."""

    columns: np.ndarray
    normals: np.ndarray
    points: np.ndarray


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


@njit(cache=True, error_model="numpy", inline="always")
def _put_background(colour, image, direct, y, x, background, bg):
    if direct:
        image[y, x, 0] = bg[0]
        image[y, x, 1] = bg[1]
        image[y, x, 2] = bg[2]
    else:
        colour[y, x, 0] = background[0]
        colour[y, x, 1] = background[1]
        colour[y, x, 2] = background[2]


@njit(cache=True, error_model="numpy", parallel=True, nogil=True)
def shade_interpolated(vis, setup, surface, target, flat, background):
    """Flat (polygon colours) or Gouraud (vertex colours, interpolated) over the frame."""
    # Bundles unpacked before prange: numba loses stores through a tuple's field inside a
    # parallel loop; and the per-pixel helpers take arrays, so they inline.
    vis_tri, l1s, l2s = vis.tri, vis.l1, vis.l2
    tri_i, tri_f, weights = setup.tri_i, setup.tri_f, setup.weights
    polygon_colour, vertex_colour, tri_poly, tris = (surface.polygon_colour, surface.vertex_colour,
                                                     surface.triangle_polygon, surface.triangles)
    colour, image, direct = target.colour, target.image, target.direct
    height, width = vis_tri.shape
    bg = np.empty(3, np.uint8)
    for c in range(3):
        bg[c] = to_8bit(np.float32(background[c]))  # as put_rgb rounds
    for y in prange(height):
        for x in range(width):
            t = vis_tri[y, x]
            if t < 0:
                _put_background(colour, image, direct, y, x, background, bg)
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
def shade_per_pixel(vis, setup, surface, target, key, params, tone, background, chunks):
    """Per-sample lighting with the row kernel ``key`` names (shading.models.kernel_key,
    a compile-time literal: one specialisation per key, holding only its own terms).

    Row by row in two steps: the interpolated normals and positions of the row's covered
    samples are gathered into arrays, then the row kernel runs over them (vectorised), then
    the tone map (tonemap.py; skipped for the lab's plain clamp, which the store does)."""
    literally(key)
    height, width = vis.tri.shape
    colour, image, direct = target.colour, target.image, target.direct
    plain_clamp = is_plain_clamp(tone)
    bg = np.empty(3, np.uint8)
    for c in range(3):
        bg[c] = to_8bit(np.float32(background[c]))  # as put_rgb rounds
    chunks = min(height, chunks)  # about four per thread
    for chunk in prange(chunks):
        # Scratch rows, one set per chunk: separate arrays (slices of one shared array
        # stopped the lighting loop from vectorising), allocated once, not once a row.
        columns = np.empty(width, np.int64)
        normals = np.empty((3, width))
        points = np.empty((3, width))
        lit = np.empty((3, width))
        row = RowScratch(columns, normals, points)
        for y in range(chunk, height, chunks):  # rows dealt round-robin over the frame
            count = _gather_row(vis, setup, surface, target, background, bg, y, row)
            shade_samples(key, params, count, normals, points, lit)
            if not plain_clamp:  # in place; the store's clamp then changes nothing
                tone_map_rows(lit, count, tone)
            for i in range(count):
                put_rgb(colour, image, direct, y, columns[i], clamp01(lit[0, i]), clamp01(lit[1, i]),
                        clamp01(lit[2, i]))


@njit(cache=True, error_model="numpy", nogil=True)
def _gather_row(vis, setup, surface, target, background, bg, y, row):
    """Background where nothing is seen; elsewhere the interpolated unit normal (flipped on
    back faces) and world position into the scratch row. Returns how many were gathered."""
    columns, normals, points = row.columns, row.normals, row.points
    vis_tri, l1s, l2s = vis.tri, vis.l1, vis.l2
    tri_i, tri_f, weights = setup.tri_i, setup.tri_f, setup.weights
    nrm, pos, tris, tri_poly, face_n = (surface.n_world, surface.p_world, surface.triangles,
                                        surface.triangle_polygon, surface.face_n_world)
    colour, image, direct = target.colour, target.image, target.direct
    width = vis_tri.shape[1]
    count = 0
    for x in range(width):
        t = vis_tri[y, x]
        if t < 0:
            _put_background(colour, image, direct, y, x, background, bg)
            continue
        orig, side = _original(tri_i, t)
        q0, q1, q2 = _weights(t, l1s[y, x], l2s[y, x], tri_i, tri_f, weights)
        i0, i1, i2 = tris[orig, 0], tris[orig, 1], tris[orig, 2]
        nx = q0 * nrm[i0, 0] + q1 * nrm[i1, 0] + q2 * nrm[i2, 0]
        ny = q0 * nrm[i0, 1] + q1 * nrm[i1, 1] + q2 * nrm[i2, 1]
        nz = q0 * nrm[i0, 2] + q1 * nrm[i1, 2] + q2 * nrm[i2, 2]
        length = math.sqrt(nx * nx + ny * ny + nz * nz)
        if length > 1e-12:
            nx, ny, nz = nx / length, ny / length, nz / length
        else:  # opposite vertex normals cancel: fall back to the face's own normal
            p = tri_poly[orig]
            nx, ny, nz = face_n[p, 0], face_n[p, 1], face_n[p, 2]
        sign = -1.0 if side == 1 else 1.0
        normals[0, count], normals[1, count], normals[2, count] = sign * nx, sign * ny, sign * nz
        for c in range(3):
            points[c, count] = q0 * pos[i0, c] + q1 * pos[i1, c] + q2 * pos[i2, c]
        columns[count] = x
        count += 1
    return count
