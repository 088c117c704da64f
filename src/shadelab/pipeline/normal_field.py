"""The per-pixel pass's normal field: where a mesh carries one (geometry/normal_field.py:
the torus hull's tube), the normal of each sample on its triangles is evaluated at the
sample's interpolated point instead of interpolated from the vertices.

The gather (attribute_planes.gather_span) interpolates normals and points as for every
body, then calls ``field_normals`` on what it gathered. ``field_normals`` is a numba
overload chosen by the field's type: for ``None`` (every body without a field, and so the
default scene's first frame) it is empty and compiles to nothing; for a ``TubeField`` it
overwrites the tube samples' normals. The frame's gather is thus a separate
specialisation, compiled only when a torus hull is drawn per pixel. Since the image, the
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

from .setup import ORIG, ROW_HI, ROW_LO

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
    sign: np.ndarray  # (M,) int8 per set-up triangle: 1 front face on the tube, -1 back face, 0 elsewhere


def tube_field(frame, setup, space) -> TubeField | None:
    """The TubeField of ``frame`` (a Frame) for its set-up triangles ``setup`` in the
    SingleFrame ``space``, or None where the frame has no normal field (Frame.normal_field)."""
    field = frame.normal_field
    if field is None:
        return None
    m = frame.world_from_model
    centre_world = m[:3, :3] @ field.centre + m[:3, 3]
    axis_world = m[:3, :3] @ field.axis
    scale = float(np.linalg.norm(m[:3, 0]))  # the uniform scale (vertex_stage.py)
    tri_i = setup.tri_i
    used = tri_i[:, ROW_LO] <= tri_i[:, ROW_HI]  # empty slots hold no triangle (setup.py)
    orig = np.where(used, tri_i[:, ORIG], 0).astype(np.int64)
    front = orig >= 0
    on_tube = used & field.triangles[np.where(front, orig, -1 - orig)]
    sign = np.where(on_tube, np.where(front, 1, -1), 0).astype(np.int8)
    return TubeField((centre_world - space.origin) * space.scale, axis_world / np.linalg.norm(axis_world),
                     field.major_radius * scale * space.scale, sign)


def field_normals(field, vis_tri, y, scratch, count):
    """Overwrite the normals of the ``count`` samples of row y gathered into ``scratch``
    (attribute_planes.Gathered) that lie on the field's triangles (vis_tri: the
    visibility buffer's set-up triangle per sample) with the field's normal at their
    points. A numba overload: called from kernels only."""
    raise NotImplementedError("field_normals is called from numba kernels only")


@overload(field_normals, jit_options={"error_model": "numpy"})
def _field_normals(field, vis_tri, y, scratch, count):
    if isinstance(field, types.NoneType):
        def no_field(field, vis_tri, y, scratch, count):
            return None

        return no_field

    def tube(field, vis_tri, y, scratch, count):
        columns, normals, points = scratch.columns, scratch.normals, scratch.points
        cx, cy, cz = field.centre[0], field.centre[1], field.centre[2]
        ax, ay, az = field.axis[0], field.axis[1], field.axis[2]
        radius, sign = field.radius, field.sign
        least = _FIELD_MIN * radius
        for i in range(count):
            s = sign[vis_tri[y, columns[i]]]
            if s == 0:
                continue
            # In float64: g = p - c, q = g - (g . a) a, n = g - R q / |q| (normal_field.py's proof).
            gx, gy, gz = points[0, i] - cx, points[1, i] - cy, points[2, i] - cz
            h = gx * ax + gy * ay + gz * az
            qx, qy, qz = gx - h * ax, gy - h * ay, gz - h * az
            lq = math.sqrt(qx * qx + qy * qy + qz * qz)
            if not lq > least:
                continue
            k = radius / lq
            nx, ny, nz = gx - k * qx, gy - k * qy, gz - k * qz
            ln = math.sqrt(nx * nx + ny * ny + nz * nz)
            if not (ln > least and ln < math.inf):
                continue
            ln = s / ln
            normals[0, i], normals[1, i], normals[2, i] = nx * ln, ny * ln, nz * ln

    return tube
