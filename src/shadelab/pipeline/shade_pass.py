"""Deferred shading over the visibility buffer: per pixel, the original triangle and its
perspective-correct barycentrics give the interpolated attributes, then the colour.

Interpolation modes:
  flat     one colour per polygon (lit at its centroid with its plane's normal)
  gouraud  colours lit and tone-mapped (the lab: clamped) at the vertices, interpolated
  phong    normal and position interpolated, the normal renormalised, lit per pixel
"""
from __future__ import annotations

import math

import numpy as np

from numba import njit, prange

from ..shading.models import MODEL, clamp01, shade, shade_row, shade_row_cook_torrance
from .framebuffer import store_rgb
from .setup import IW0, IW1, IW2, ORIG, WREF
from .tonemap import is_plain_clamp, tone_map

__all__ = ["shade_pixels", "shade_points", "world_positions", "FLAT", "GOURAUD", "PHONG"]

FLAT, GOURAUD, PHONG = 0, 1, 2


@njit(cache=True, error_model="numpy", parallel=True, nogil=True)
def shade_points(params, normals, points, flip, tone, out):
    """Tone-mapped colours of points (n, 3) with unit normals (n, 3), normals negated if flip."""
    sign = -1.0 if flip else 1.0
    op, gain = tone[0], tone[1]
    for k in prange(normals.shape[0]):
        r, g, b = shade(params, sign * normals[k, 0], sign * normals[k, 1], sign * normals[k, 2],
                        points[k, 0], points[k, 1], points[k, 2])
        out[k, 0], out[k, 1], out[k, 2] = tone_map(r, op, gain), tone_map(g, op, gain), tone_map(b, op, gain)


@njit(cache=True, error_model="numpy", inline="always")
def _original_barycentrics(t, l1, l2, tri_i, tri_f, weights):
    """Perspective-correct weights over the original triangle's vertices."""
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


@njit(cache=True, error_model="numpy", parallel=True, nogil=True)
def shade_pixels(vis_tri, vis_l1, vis_l2, tri_i, tri_f, weights, tris, tri_poly, mode,
                 pos_world, nrm_world, face_nrm_world, vertex_colour, polygon_colour, params, tone, background,
                 colour, image, direct, chunks):
    """Fill the frame: image (H, W, 3) uint8 when direct, else colour (H, W, 3) float32. vertex_colour / polygon_colour: (2, n, 3), front then
    back-face colours (back faces, seen only without culling, are lit from behind their
    surface: two-sided lighting), already tone-mapped; tone: see tonemap.tone_settings.

    Per pixel ("phong") shading runs row by row in two steps: the interpolated normals and
    positions of the row's covered pixels are gathered into arrays, then one lighting loop
    runs over them, which the compiler can vectorise."""
    height, width = vis_tri.shape
    cook_torrance = params[MODEL] == 3.0
    plain_clamp = is_plain_clamp(tone)
    bg = np.empty(3, np.uint8)
    for c in range(3):
        bg[c] = np.uint8(min(max(background[c], 0.0), 1.0) * 255.0 + 0.5)
    chunks = min(height, chunks)  # about four per thread
    for chunk in prange(chunks):
        # Scratch rows, one set per chunk: separate arrays (slices of one shared array
        # stopped the lighting loop from vectorising), allocated once, not once a row.
        columns = np.empty(width, np.int64)
        normals = np.empty((3, width))
        points = np.empty((3, width))
        lit = np.empty((3, width))
        for y in range(chunk, height, chunks):  # rows dealt round-robin over the frame
            _shade_row(y, vis_tri, vis_l1, vis_l2, tri_i, tri_f, weights, tris, tri_poly, mode, pos_world,
                       nrm_world, face_nrm_world, vertex_colour, polygon_colour, params, tone, plain_clamp,
                       background, bg, colour, image, direct, cook_torrance, columns, normals, points, lit)


@njit(cache=True, error_model="numpy", nogil=True)
def _shade_row(y, vis_tri, vis_l1, vis_l2, tri_i, tri_f, weights, tris, tri_poly, mode, pos_world, nrm_world,
               face_nrm_world, vertex_colour, polygon_colour, params, tone, plain_clamp, background, bg, colour,
               image, direct, cook_torrance, columns, normals, points, lit):
    width = vis_tri.shape[1]
    count = 0
    for x in range(width):
        t = vis_tri[y, x]
        if t < 0:
            if direct:
                image[y, x, 0], image[y, x, 1], image[y, x, 2] = bg[0], bg[1], bg[2]
            else:
                colour[y, x, 0], colour[y, x, 1], colour[y, x, 2] = background[0], background[1], background[2]
            continue
        orig = tri_i[t, ORIG]
        side = 0
        if orig < 0:
            orig, side = -1 - orig, 1
        if mode == FLAT:
            p = tri_poly[orig]
            store_rgb(colour, image, direct, y, x, polygon_colour[side, p, 0], polygon_colour[side, p, 1],
                      polygon_colour[side, p, 2])
            continue
        b0, b1, b2 = _original_barycentrics(t, vis_l1[y, x], vis_l2[y, x], tri_i, tri_f, weights)
        i0, i1, i2 = tris[orig, 0], tris[orig, 1], tris[orig, 2]
        if mode == GOURAUD:
            vc = vertex_colour[side]
            store_rgb(colour, image, direct, y, x,
                      b0 * vc[i0, 0] + b1 * vc[i1, 0] + b2 * vc[i2, 0],
                      b0 * vc[i0, 1] + b1 * vc[i1, 1] + b2 * vc[i2, 1],
                      b0 * vc[i0, 2] + b1 * vc[i1, 2] + b2 * vc[i2, 2])
            continue
        nx = b0 * nrm_world[i0, 0] + b1 * nrm_world[i1, 0] + b2 * nrm_world[i2, 0]
        ny = b0 * nrm_world[i0, 1] + b1 * nrm_world[i1, 1] + b2 * nrm_world[i2, 1]
        nz = b0 * nrm_world[i0, 2] + b1 * nrm_world[i1, 2] + b2 * nrm_world[i2, 2]
        length = math.sqrt(nx * nx + ny * ny + nz * nz)
        if length > 1e-12:
            nx, ny, nz = nx / length, ny / length, nz / length
        else:  # opposite vertex normals cancel: fall back to the face's own normal
            p = tri_poly[orig]
            nx, ny, nz = face_nrm_world[p, 0], face_nrm_world[p, 1], face_nrm_world[p, 2]
        sign = -1.0 if side == 1 else 1.0
        normals[0, count], normals[1, count], normals[2, count] = sign * nx, sign * ny, sign * nz
        for c in range(3):
            points[c, count] = b0 * pos_world[i0, c] + b1 * pos_world[i1, c] + b2 * pos_world[i2, c]
        columns[count] = x
        count += 1
    if count == 0:
        return
    if cook_torrance:
        shade_row_cook_torrance(params, count, normals, points, lit)
    else:
        shade_row(params, count, normals, points, lit)
    if not plain_clamp:  # tone-map in place; the store below clamps, which then changes nothing
        _tone_map_row(lit, count, tone)
    for i in range(count):
        store_rgb(colour, image, direct, y, columns[i], clamp01(lit[0, i]), clamp01(lit[1, i]),
                  clamp01(lit[2, i]))


@njit(cache=True, error_model="numpy", nogil=True)
def _tone_map_row(lit, count, tone):
    """Kept out of _shade_row: a second store loop there cost the default path 15%."""
    op, gain = tone[0], tone[1]
    for c in range(3):
        for i in range(count):
            lit[c, i] = tone_map(lit[c, i], op, gain)


@njit(cache=True, error_model="numpy", parallel=True, nogil=True)
def world_positions(vis_tri, vis_l1, vis_l2, tri_i, tri_f, weights, tris, pos_world, out):
    """(H, W, 3) interpolated world position of the surface seen at each pixel (NaN where
    there is none): what the picker and the tests read back."""
    height, width = vis_tri.shape
    for y in prange(height):
        for x in range(width):
            t = vis_tri[y, x]
            if t < 0:
                out[y, x, 0] = out[y, x, 1] = out[y, x, 2] = np.nan
                continue
            orig = tri_i[t, ORIG]
            if orig < 0:
                orig = -1 - orig
            b0, b1, b2 = _original_barycentrics(t, vis_l1[y, x], vis_l2[y, x], tri_i, tri_f, weights)
            i0, i1, i2 = tris[orig, 0], tris[orig, 1], tris[orig, 2]
            for c in range(3):
                out[y, x, c] = b0 * pos_world[i0, c] + b1 * pos_world[i1, c] + b2 * pos_world[i2, c]
