"""The per-pixel pass's normal field: where a mesh carries one (geometry/normal_field.py:
the torus hull's tube), the normal of each sample on its triangles is evaluated at the
sample's interpolated point instead of interpolated from the vertices.

The gather (attribute_planes.gather_span) finds runs of samples on one attribute-plane
row (one polygon's or triangle's side, on the tube or not as a whole) and evaluates each
run in one loop. On a tube row (``tube_sign``) it runs ``tube_run`` instead of its own
loop: the points as everywhere, no interpolated normal (its square root and division
would be thrown away), the polygon's normal as a fallback and the row's sign in the
scratch's sign row; other rows' slots get sign 0 (``tube_off``). Then, once the gather
is full, ``tube_normals`` evaluates the field at every gathered point in one loop over
all of them, keeping the result where the sign is not 0.

Why once a gather and not once a run: a torus hull's runs are short (at 1e-3 and
800 x 600 about 8 samples, a third of the samples in runs under 8), so a loop per run
ran mostly in its scalar remainder, where the field's two square roots and divisions
cost about 1 CPU-ms of an 8.3 CPU-ms frame (one thread, loaded 2-core VM); one loop over
the gather's up to 1,024 samples runs in full vectors, and costs about half that
(docs/bodies.md).

All four are numba overloads chosen by the type of AttributePlanes' ``tube`` members:
for ``None`` (every body without a field, and so the default scene's first frame)
``tube_sign`` is the constant 0 and the others are empty, so the gather compiles to what
it was without them; for arrays the tube's loops. A frame with a field thus runs a
specialisation of its own of the gather and the kernels that call it (the per-pixel pass,
the float buffers' read-back), compiled only when a torus hull is drawn per pixel. Since
the image, the float buffers (and through them the probe, the term views and the report's
pixels) all read this one gather, they all see the same normal.

The field travels as two plain arrays in AttributePlanes (``tube``: its geometry;
``tube_sign``: per row), not as a tuple of its own: numba's parallel loop (the pass's
parallel twin, work_queue.py) takes tuples of arrays but not a tuple inside one, and
with the field nested the torus's shading pass had no twin and always launched by the
pool.

In the SingleFrame (shade_pass.SingleFrame, where the gathered points are) the field is
the model's carried by world_from_model (a rotation times a uniform scale: a torus stays
a torus) and then by the frame's origin and scale; the axis is a direction, the same in
both frames."""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit, types
from numba.extending import overload

from ..jit.specialise import call_fast
from .setup import ORIG

__all__ = ["TubeField", "tube_field", "tube_sign", "tube_run", "tube_off", "tube_normals", "TUBE_CENTRE", "TUBE_AXIS", "TUBE_RADIUS",
           "TUBE_LEAST", "TUBE_COLS"]

# |q| (the point's distance from the axis) or |n| below this share of R: the field is not
# evaluated there (no tube sample comes near; a sample an ill-conditioned run clamped
# might) and the polygon's own normal stays.
_FIELD_MIN = 1e-9
# TubeField.geometry, float32, as the gather's loop reads it: centre (3), unit axis (3), R,
# and R * _FIELD_MIN.
TUBE_CENTRE, TUBE_AXIS, TUBE_RADIUS, TUBE_LEAST = 0, 3, 6, 7
TUBE_COLS = 8


class TubeField(NamedTuple):
    """A torus tube's normal field in a frame's SingleFrame (AttributePlanes holds its two
    arrays as its members ``tube`` and ``tube_sign``)."""

    geometry: np.ndarray  # (TUBE_COLS,) float32: centre, unit axis, R, the floor R * _FIELD_MIN
    row_sign: np.ndarray  # (R,) int8 per attribute-plane row: 1 a front face of the tube, -1 a back face, 0 not on it


@njit(cache=True, error_model="numpy", nogil=True)
def _row_signs(tri_i, row, on_tube, row_sign):
    """row_sign[r] for every row a set-up triangle of ``tri_i`` lies on (``row``; -1 an
    empty slot): 1 or -1 (a front or back face) where its original triangle is on the
    tube, else 0; the other rows stay 0. One loop: numpy's masks and gathers for the
    same took 0.15 ms a frame, a loop a few microseconds."""
    for t in range(tri_i.shape[0]):
        r = row[t]
        if r < 0:
            continue
        orig = tri_i[t, ORIG]
        if orig >= 0:
            row_sign[r] = 1 if on_tube[orig] else 0
        else:
            row_sign[r] = -1 if on_tube[-1 - orig] else 0


def tube_field(frame, setup, space, planes) -> TubeField | None:
    """The TubeField of ``frame`` (a Frame) for its set-up triangles ``setup`` and their
    attribute planes ``planes`` (attribute_planes.AttributePlanes) in the SingleFrame
    ``space``, or None where the frame has no normal field (Frame.normal_field). A plane
    row holds one polygon's (or one triangle's) side: on the tube or not, as a whole."""
    field = frame.normal_field
    if field is None:
        return None
    m = frame.world_from_model
    centre_world = m[:3, :3] @ field.centre + m[:3, 3]
    axis_world = m[:3, :3] @ field.axis
    scale = float(np.linalg.norm(m[:3, 0]))  # the uniform scale (vertex_stage.py)
    radius = field.major_radius * scale * space.scale
    row_sign = np.zeros(len(planes.planes), np.int8)
    call_fast(_row_signs, setup.tri_i, planes.row, field.triangles, row_sign)
    geometry = np.empty(TUBE_COLS, np.float32)
    geometry[TUBE_CENTRE:TUBE_CENTRE + 3] = (centre_world - space.origin) * space.scale
    geometry[TUBE_AXIS:TUBE_AXIS + 3] = axis_world / np.linalg.norm(axis_world)
    geometry[TUBE_RADIUS], geometry[TUBE_LEAST] = radius, _FIELD_MIN * radius
    return TubeField(geometry, row_sign)


def tube_sign(row_sign, k):
    """Row k's sign in ``row_sign`` (AttributePlanes.tube_sign): 1 or -1 on the tube's
    front or back faces, 0 off it; the constant 0 where row_sign is None (no field). A
    numba overload: called from kernels only (the gather, once per run)."""
    raise NotImplementedError("tube_sign is called from numba kernels only")


@overload(tube_sign, jit_options={"error_model": "numpy", "forceinline": True})
def _tube_sign(row_sign, k):
    if isinstance(row_sign, types.NoneType):
        return lambda row_sign, k: 0
    return lambda row_sign, k: row_sign[k]


def tube_run(tube, sign, n, at, samples, start, step, face, layout):
    """The ``n`` samples of a run on a tube row (side ``sign``) into the gather's scratch
    ``samples`` from slot ``at`` on: per function f (normal x, y, z; point x, y, z; 1/w
    relative to the run's first sample) start[f] + step[f] * j, the point divided by 1/w
    and clamped as the gather's own loop does it (attribute_planes._run, _sample); the
    normal the polygon's ``face`` normal for now (tube_normals puts the field's in) and
    the slot's sign ``sign``. ``layout``: the gather's (normal offsets, point offsets,
    sign offset, 1/w floor, point clamp), attribute_planes._TUBE_LAYOUT (passed in, so that
    this module imports nothing of the gather that imports it). A numba overload: called
    from kernels only; empty where ``tube`` is None."""
    raise NotImplementedError("tube_run is called from numba kernels only")


def tube_off(tube, n, at, samples, layout):
    """Sign 0 into the ``n`` slots from ``at`` on (a run off the tube), where ``tube`` is a
    field; else nothing. A numba overload, as tube_run."""
    raise NotImplementedError("tube_off is called from numba kernels only")


def tube_normals(tube, count, samples, layout):
    """The field's unit normal, times the slot's sign, into each of the first ``count``
    slots of the scratch whose sign is not 0, where ``tube`` is a field; else nothing. A
    numba overload, as tube_run."""
    raise NotImplementedError("tube_normals is called from numba kernels only")


# forceinline (LLVM's), for all three: inlined into the gather, so that LLVM vectorises
# their loops as it does the gather's own (attribute_planes._run).
@overload(tube_run, jit_options={"error_model": "numpy", "forceinline": True})
def _tube_run(tube, sign, n, at, samples, start, step, face, layout):
    if isinstance(tube, types.NoneType):
        def no_field(tube, sign, n, at, samples, start, step, face, layout):
            return None

        return no_field

    def run(tube, sign, n, at, samples, start, step, face, layout):
        normal_at, point_at, sign_at, w_min, point_max = layout
        one, flip = np.float32(1.0), np.float32(sign)
        fx, fy, fz = face
        _, _, _, s_px, s_py, s_pz, s_w = start
        _, _, _, d_px, d_py, d_pz, d_w = step
        s = samples
        for j in range(n):
            jf = np.float32(j)
            i = at + np.uint64(j)  # unsigned slot: as the gather's (no wrap check)
            inv_w = one / max(s_w + d_w * jf, w_min)
            s[point_at[0] + i] = min(max((s_px + d_px * jf) * inv_w, -point_max), point_max)
            s[point_at[1] + i] = min(max((s_py + d_py * jf) * inv_w, -point_max), point_max)
            s[point_at[2] + i] = min(max((s_pz + d_pz * jf) * inv_w, -point_max), point_max)
            s[normal_at[0] + i], s[normal_at[1] + i], s[normal_at[2] + i] = fx, fy, fz
            s[sign_at + i] = flip

    return run


@overload(tube_off, jit_options={"error_model": "numpy", "forceinline": True})
def _tube_off(tube, n, at, samples, layout):
    if isinstance(tube, types.NoneType):
        return lambda tube, n, at, samples, layout: None

    def off(tube, n, at, samples, layout):
        sign_at = layout[2]
        for j in range(n):
            samples[sign_at + at + np.uint64(j)] = np.float32(0.0)

    return off


@overload(tube_normals, jit_options={"error_model": "numpy", "forceinline": True})
def _tube_normals(tube, count, samples, layout):
    if isinstance(tube, types.NoneType):
        return lambda tube, count, samples, layout: None

    def normals(tube, count, samples, layout):
        normal_at, point_at, sign_at, _, _ = layout
        c0, c1, c2 = tube[TUBE_CENTRE], tube[TUBE_CENTRE + 1], tube[TUBE_CENTRE + 2]
        a0, a1, a2 = tube[TUBE_AXIS], tube[TUBE_AXIS + 1], tube[TUBE_AXIS + 2]
        radius, least = tube[TUBE_RADIUS], tube[TUBE_LEAST]
        zero = np.float32(0.0)
        s = samples
        # float32 and branch-free, as the gather: g = p - c, h = g . a, q = g - h a; the
        # normal g - R q / |q| (geometry/normal_field.py) is q (|q| - R) / |q| + h a, whose
        # length is sqrt((|q| - R)^2 + h^2) (q is perpendicular to a): so two square roots
        # and one division a sample. Where |q| or that length is below ``least`` (no tube
        # sample comes near; one an ill-conditioned run clamped might) the polygon's
        # normal tube_run put there stays.
        for j in range(count):
            i = np.uint64(j)  # unsigned slot: as the gather's (no wrap check)
            flip = s[sign_at + i]
            g0, g1, g2 = s[point_at[0] + i] - c0, s[point_at[1] + i] - c1, s[point_at[2] + i] - c2
            h = g0 * a0 + g1 * a1 + g2 * a2
            q0, q1, q2 = g0 - h * a0, g1 - h * a1, g2 - h * a2
            lq = math.sqrt(q0 * q0 + q1 * q1 + q2 * q2)
            e = lq - radius
            ln = math.sqrt(e * e + h * h)
            ok = (lq > least) & (ln > least) & (flip != zero)
            inv = flip / (max(lq, least) * max(ln, least))
            wq, wa = e * inv, h * lq * inv
            s[normal_at[0] + i] = q0 * wq + a0 * wa if ok else s[normal_at[0] + i]
            s[normal_at[1] + i] = q1 * wq + a1 * wa if ok else s[normal_at[1] + i]
            s[normal_at[2] + i] = q2 * wq + a2 * wa if ok else s[normal_at[2] + i]

    return normals
