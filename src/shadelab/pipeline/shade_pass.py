"""Deferred shading over the visibility buffer: per sample, the attributes interpolated
where the sample sees the surface, then the colour.

Interpolation (RenderSettings.interpolation):
  FLAT       one colour per polygon (lit at its centroid with its plane's normal)
  GOURAUD    colours lit and tone-mapped (the lab: clamped) at the vertices, interpolated
  PER_PIXEL  normal and position interpolated, the normal renormalised, lit per sample
             ("phong" in the scene: Phong's interpolation, whatever the lighting model),
             from the frame's attribute planes (attribute_planes.py)

Both kernels take bundles: the visibility buffer (framebuffer.VisBuffer) and the target
(framebuffer.Target); ``shade_interpolated`` the set-up triangles (setup.Triangles) and
the surface (Surface) too, ``shade_per_pixel`` instead the attribute planes made from
those two (attribute_planes.AttributePlanes).
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ..shading.shader import call_rows
from ..jit.specialise import call_fast
from .attribute_planes import AttributePlanes, original_of, attribute_planes, gather_span, gathered
from .normal_field import tube_field
from .framebuffer import clamp01, fill_row, flat_rows, put_rgb, to_8bit
from .raster import screen_barycentrics
from .setup import IW0, IW1, IW2, WREF
from .tonemap import is_plain_clamp, tone_map_rows
from .vertex_stage import max_offset_squared
from .work_queue import run_shared, take

__all__ = ["Surface", "shade_interpolated", "shade_interpolated_rows", "shade_per_pixel", "shade_chunks",
           "shade_chunks_plain", "original_barycentrics", "sample_weights", "SingleFrame", "single_frame",
           "per_pixel_inputs"]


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


def single_frame(shader, p_world: np.ndarray) -> SingleFrame:
    """The float32 pass's frame for ``shader`` (shading/shader.py) and the render
    vertices p_world (N, 3): the origin at the shader's eye, the farthest vertex at 1."""
    origin = np.asarray(shader.eye, np.float64)
    # Squares within 4e120: a normal double (scene.LENGTH_MAX). One numba loop, not numpy's
    # offsets and einsum over every vertex (0.6 ms a frame at 31,000 vertices).
    reach = math.sqrt(call_fast(max_offset_squared, p_world, origin))
    scale = 1.0 / reach if reach > 0.0 else 1.0
    return SingleFrame(origin, scale, shader.single_params(origin, scale))


def per_pixel_inputs(frame, drawn, surface) -> tuple[SingleFrame, AttributePlanes]:
    """(the SingleFrame, the attribute planes in it) the float32 pass reads for ``frame``
    (a Frame) as ``drawn`` (draw.Drawn: its vertices and set-up triangles) and
    ``surface`` (the Surface made of them): one place, for the image (draw.py) and the
    float buffers' read-back alike, so that both round the same, and both see the same
    normal field (the torus hull's tube: normal_field.py)."""
    space = single_frame(frame.shader, surface.p_world)
    keys = frame.mesh.plane_keys(frame.settings.weighted_side_normals)
    width, height = frame.samples
    planes = attribute_planes(drawn.setup, surface, keys, drawn.p_clip, space, width, height)
    field = tube_field(frame, drawn.setup, space, planes)  # the torus's tube (normal_field.py)
    if field is not None:  # its arrays as plain members: the pass's parallel twin takes no nested tuple
        planes = planes._replace(tube=field.geometry, tube_sign=field.row_sign)
    return space, planes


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


@njit(cache=True, error_model="numpy", inline="always")
def sample_weights(t, x, y, tri_i, tri_f, weights):
    """_weights at the centre of sample (x, y), which set-up triangle t covers."""
    l1, l2 = screen_barycentrics(tri_i, t, x, y)
    return _weights(t, l1, l2, tri_i, tri_f, weights)


@njit(cache=True, error_model="numpy")
def original_barycentrics(setup, t, x, y):
    """Perspective-correct weights (q0, q1, q2) over set-up triangle t's original triangle
    at the centre of sample (x, y)."""
    return sample_weights(t, x, y, setup.tri_i, setup.tri_f, setup.weights)


def shade_interpolated(vis, setup, surface, target, flat, background) -> None:
    """Flat (polygon colours) or Gouraud (vertex colours, interpolated) over the frame,
    the background (framebuffer.Background) where nothing is seen: rows taken one at a
    time by the threads (work_queue.run_shared: the pool, or numba's threads once the
    parallel twin is compiled)."""
    run_shared(shade_interpolated_rows, vis.tri.shape[0], vis, setup, surface, target, flat, background)


@njit(cache=True, error_model="numpy", nogil=True)
def shade_interpolated_rows(queue, vis, setup, surface, target, flat, background):
    """shade_interpolated's work in one thread: rows taken from ``queue`` until none is left."""
    # The per-pixel helpers take arrays, so they inline.
    vis_tri = vis.tri
    tri_i, tri_f, weights = setup.tri_i, setup.tri_f, setup.weights
    polygon_colour, vertex_colour, tri_poly, tris = (surface.polygon_colour, surface.vertex_colour,
                                                     surface.triangle_polygon, surface.triangles)
    colour, image, direct = target.colour, target.image, target.direct
    spans, row_8bit, row_float = vis.spans, background.row_8bit, background.row_float
    flat_8bit, flat_float = flat_rows(target)
    height, width = vis_tri.shape
    y = take(queue)
    while y < height:
        fill_row(flat_8bit, flat_float, direct, row_8bit, row_float, y)  # then the samples drawn over it
        for x in range(spans[y, 0], spans[y, 1] + 1):
            t = vis_tri[y, x]
            if t < 0:
                continue
            orig, side = original_of(tri_i, t)
            if flat:
                pc = polygon_colour[side, tri_poly[orig]]
                put_rgb(colour, image, direct, y, x, pc[0], pc[1], pc[2])
                continue
            q0, q1, q2 = sample_weights(t, x, y, tri_i, tri_f, weights)
            vc = vertex_colour[side]
            i0, i1, i2 = tris[orig, 0], tris[orig, 1], tris[orig, 2]
            put_rgb(colour, image, direct, y, x, q0 * vc[i0, 0] + q1 * vc[i1, 0] + q2 * vc[i2, 0],
                    q0 * vc[i0, 1] + q1 * vc[i1, 1] + q2 * vc[i2, 1],
                    q0 * vc[i0, 2] + q1 * vc[i1, 2] + q2 * vc[i2, 2])
        y = take(queue)


def shade_per_pixel(vis, planes, target, entry, params, tone, background, chunks) -> None:
    """Per-sample lighting with the float32 row kernel at ``entry`` (the frame's
    Shader.lit_entry, shading/shader.py: a C entry point, so this pass is compiled once
    for every shader).

    In ``chunks`` chunks of adjacent rows, which the threads take from a queue
    (work_queue.run_shared: a serial kernel, ``shade_chunks``, in every thread, not
    numba's parallel loop, which cost 2.5 of the pass's 8 CPU s of compile); row by row,
    up to attribute_planes.GATHER samples at a time: the interpolated normals and
    positions of the covered samples are gathered into arrays from the attribute planes
    ``planes``, then the row kernel runs over them (vectorised), then the tone map
    (tonemap.py; skipped for the lab's plain clamp, which the store does). Gather and
    lighting are float32 (the row kernel is ``shade_samples``' twin), in the planes'
    SingleFrame, whose float32 parameter block ``params`` is; the tone map and the store
    round as the float buffers' encode does. The background is a framebuffer.Background.

    The lab's plain clamp into an 8-bit target (every 1 x 1 frame without a tone map:
    the first frame's) runs ``shade_chunks_plain``, the same kernel without the tone map
    and the float store, so that a first frame does not compile them."""
    # (is_plain_clamp's Python function: the kernel's own test, without compiling it for Python)
    kernel = shade_chunks_plain if target.direct and is_plain_clamp.py_func(tone) else shade_chunks
    run_shared(kernel, min(vis.tri.shape[0], chunks), vis, planes, target, entry, params, tone, background,
               chunks)


def _shade_chunks_kernel(general: bool, name: str):
    """shade_per_pixel's kernel: ``general`` with the tone map and both targets, else
    for the lab's plain clamp into an 8-bit target only (``general`` is a constant of
    the closure, so numba prunes the branches on it before typing: the plain kernel
    holds neither the tone map nor the float store)."""

    def kernel(queue, vis, planes, target, entry, params, tone, background, chunks):
        """shade_per_pixel's work in one thread: chunks taken from ``queue`` until none is left."""
        height, width = vis.tri.shape
        colour, image, direct = target.colour, target.image, target.direct
        spans, row_8bit, row_float = vis.spans, background.row_8bit, background.row_float
        flat_8bit, flat_float = flat_rows(target)
        plain_clamp = is_plain_clamp(tone) if general else True
        chunks = min(height, chunks)
        chunk = take(queue)
        if chunk >= chunks:
            return
        # Scratch, one set per thread, allocated once, not once a row.
        scratch = gathered()
        columns, normals, points = scratch.columns, scratch.normals, scratch.points
        lit = np.empty(normals.shape, np.float32)
        codes = np.empty(normals.shape, np.uint8)
        while chunk < chunks:
            # A chunk is a block of adjacent rows, which the queue deals dynamically: on a
            # curved body's small triangles each attribute-plane row serves two or three
            # sample rows, which then find it in the cache (rows spread over the frame,
            # one chunk's 32 rows apart, read each plane row from memory each time).
            for y in range(chunk * height // chunks, (chunk + 1) * height // chunks):
                # The whole row to the background in one vector copy, then the covered
                # samples over it: per sample, the background cost the gather's listing
                # loop a store and a branch across the whole row (at 1920 x 1080 and 512
                # segments, 10% covered, the pass took 7.5 ms that way and 6.7 ms this).
                # (framebuffer.fill_row's copy and the 8-bit store written out here, not
                # called: see the note below the kernel.)
                if direct:
                    for i in range(flat_8bit.shape[1]):
                        flat_8bit[y, i] = row_8bit[i]
                else:
                    for i in range(flat_float.shape[1]):
                        flat_float[y, i] = row_float[i]
                x, last = spans[y, 0], spans[y, 1]
                while x <= last:
                    count, x = gather_span(vis, planes, y, x, last, scratch)
                    call_rows(entry, params, count, normals, points, lit)
                    # The plain kernel: plain clamp into an 8-bit target, the store's clamp
                    # is the tone map.
                    if general and not plain_clamp:  # in place; the store's clamp then changes nothing
                        tone_map_rows(lit, count, tone)
                    if general and not direct:
                        for i in range(count):
                            put_rgb(colour, image, False, y, columns[i], clamp01(lit[0, i]), clamp01(lit[1, i]),
                                    clamp01(lit[2, i]))
                        continue
                    # put_rgb's direct store of the count lit samples, each rounded as put_rgb
                    # rounds it: quantised channel by channel into ``codes`` first, in loops
                    # LLVM vectorises, then interleaved into the row. (With put_rgb per sample,
                    # three conversions between three scattered stores, the pass took 2.0-2.3
                    # ms at 800 x 600 / 64 segments, this way 1.5-1.9: the round medians of 3
                    # alternated processes on the benchmark's frames, 2-core VM, 2026-12-20.)
                    for c in range(3):
                        for i in range(count):
                            codes[c, i] = to_8bit(np.float32(clamp01(lit[c, i])))
                    for i in range(count):
                        at = np.uint64(3) * np.uint64(columns[i])  # unsigned, as the gather's slots (no wrap check)
                        flat_8bit[y, at] = codes[0, i]
                        flat_8bit[y, at + np.uint64(1)] = codes[1, i]
                        flat_8bit[y, at + np.uint64(2)] = codes[2, i]
            chunk = take(queue)

    # Why the row's copy and the 8-bit store are written out in the loop rather than called
    # (fill_row, put_rgb's store, inline="always"): numba's inlined copy of a function
    # increfs and decrefs each array argument at every call, and in this serial take-loop
    # kernel numba's pruning missed them (in the numba-parallel loop this pass was up to
    # 89963dd it had removed them); so both threads
    # updated the frame's and the background's shared reference counts atomically on
    # every row and every gather: 3,660 increfs and as many decrefs a frame at 800 x 600 /
    # 512 segments (callgrind, one thread), the frame 5-7% slower than 89963dd's with two
    # threads (docs/performance.md). LLVM's inlining (forceinline) kept them too.

    kernel.__name__ = kernel.__qualname__ = name  # its own name, in the disk cache and in claims
    return njit(cache=True, error_model="numpy", nogil=True)(kernel)


shade_chunks = _shade_chunks_kernel(True, "shade_chunks")
shade_chunks_plain = _shade_chunks_kernel(False, "shade_chunks_plain")
