"""The per-pixel pass's normal field: where a mesh carries one (geometry/normal_field.py:
the torus hull's tube), the normal of each sample on its triangles is evaluated at the
sample's interpolated point instead of interpolated from the vertices.

The gather (attribute_planes.gather_span) interpolates normals and points as for every
body, then calls ``field_normals`` on each run of samples it gathered (a run lies on one
attribute-plane row: one polygon's or triangle's side, on the tube or not as a whole).
``field_normals`` is a numba overload chosen by the field's type: for ``None`` (every body
without a field, and so the default scene's first frame) it is empty and compiles to
nothing; for a ``TubeField`` it overwrites the tube samples' normals. A frame with a field
thus runs a specialisation of its own of the gather and the kernels that call it (the
per-pixel pass, the float buffers' read-back), compiled only when a torus hull is drawn
per pixel. Since the image, the
float buffers (and through them the probe, the term views and the report's pixels) all
read this one gather, they all see the same normal.

In the SingleFrame (shade_pass.SingleFrame, where the gathered points are) the field is
the model's carried by world_from_model (a rotation times a uniform scale: a torus stays
a torus) and then by the frame's origin and scale; the axis is a direction, the same in
both frames."""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import types
from numba.extending import overload

from .setup import ORIG

__all__ = ["TubeField", "tube_field", "field_normals"]

# |q| (the point's distance from the axis) or |n| below this share of R: the field is not
# evaluated there (no tube sample comes near; a sample an ill-conditioned run clamped
# might) and the interpolated normal stays.
_FIELD_MIN = 1e-9


class TubeField(NamedTuple):
    """A torus tube's normal field in a frame's SingleFrame."""

    centre: np.ndarray  # (3,) float64
    axis: np.ndarray  # (3,) float64, unit
    radius: float  # R in the SingleFrame's units
    row_sign: np.ndarray  # (R,) int8 per attribute-plane row: 1 a front face of the tube, -1 a back face, 0 not on it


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
    row = planes.row
    used = row >= 0  # empty slots hold no triangle (setup.py)
    orig = setup.tri_i[used, ORIG].astype(np.int64)
    front = orig >= 0
    on_tube = field.triangles[np.where(front, orig, -1 - orig)]
    row_sign = np.zeros(len(planes.planes), np.int8)
    row_sign[row[used]] = np.where(on_tube, np.where(front, 1, -1), 0)
    return TubeField((centre_world - space.origin) * space.scale, axis_world / np.linalg.norm(axis_world),
                     field.major_radius * scale * space.scale, row_sign)


def field_normals(field, k, samples, at, n, normal_at, point_at):
    """Overwrite the normals of the ``n`` samples from slot ``at`` of the gather's scratch
    (``samples``: attribute_planes.Gathered.samples), all on plane row ``k``, with the
    field's normal at their points, if row k is on the field. ``normal_at``, ``point_at``:
    the scratch's layout, the offsets of the normal's and the point's three components
    (attribute_planes._N, _P; passed in, so that this module imports nothing of the gather
    that imports it). A numba overload: called from kernels only (the gather, once per run
    of samples)."""
    raise NotImplementedError("field_normals is called from numba kernels only")


# forceinline: inlined into the gather's run loop, so that LLVM vectorises the loop below
# as it does the gather's own (attribute_planes._sample).
@overload(field_normals, jit_options={"error_model": "numpy", "forceinline": True})
def _field_normals(field, k, samples, at, n, normal_at, point_at):
    if isinstance(field, types.NoneType):
        def no_field(field, k, samples, at, n, normal_at, point_at):
            return None

        return no_field

    def tube(field, k, samples, at, n, normal_at, point_at):
        sign = field.row_sign[k]
        if sign == 0:
            return
        c0, c1, c2 = np.float32(field.centre[0]), np.float32(field.centre[1]), np.float32(field.centre[2])
        a0, a1, a2 = np.float32(field.axis[0]), np.float32(field.axis[1]), np.float32(field.axis[2])
        radius = np.float32(field.radius)
        least = np.float32(_FIELD_MIN * field.radius)
        flip = np.float32(sign)
        s = samples
        # float32 and branch-free, as the gather: g = p - c, q = g - (g . a) a,
        # n = g - R q / |q| (geometry/normal_field.py); where |q| or |n| is below ``least``
        # (no tube sample comes near) the interpolated normal stays.
        for j in range(n):
            i = at + np.uint64(j)  # unsigned slot: as the gather's (no wrap check)
            g0, g1, g2 = s[point_at[0] + i] - c0, s[point_at[1] + i] - c1, s[point_at[2] + i] - c2
            h = g0 * a0 + g1 * a1 + g2 * a2
            q0, q1, q2 = g0 - h * a0, g1 - h * a1, g2 - h * a2
            lq = math.sqrt(q0 * q0 + q1 * q1 + q2 * q2)
            w = radius / max(lq, least)
            n0, n1, n2 = g0 - w * q0, g1 - w * q1, g2 - w * q2
            ln = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
            ok = (lq > least) & (ln > least)
            inv = flip / max(ln, least)
            s[normal_at[0] + i] = n0 * inv if ok else s[normal_at[0] + i]
            s[normal_at[1] + i] = n1 * inv if ok else s[normal_at[1] + i]
            s[normal_at[2] + i] = n2 * inv if ok else s[normal_at[2] + i]

    return tube
