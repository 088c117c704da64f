"""Float buffers of a frame: what every pixel's colour was made of.

The frame is drawn as the image is (draw.py: same raster, same visibility buffer), then
each covered pixel is read back through the shading pass's own gather (``gather_span``)
and the Frame's shader (shading/shader.py): its lit entry for the colour, its terms
entry for the terms, both in float32 as the pass lights; flat and Gouraud light their
vertices in float64 (Shader.lit_points, term_points), and so do their buffers. By interpolation:

- phong (per pixel): the terms at the pixel, from its interpolated, renormalised normal;
- flat: the terms of the polygon, lit at its centroid with its plane's normal (as drawn);
- gouraud: the terms of the triangle's three vertices, interpolated with the pixel's
  perspective-correct barycentrics (vectors renormalised); ``colour`` interpolates the
  vertex colours each tone-mapped (the lab: clamped) at its vertex, which is what
  Gouraud draws, so it is display-referred already.

``colour`` is otherwise linear, before the tone map and clamp; ``encode_colour`` turns it
into exactly the image's 8 bits with the pipeline's own tone map and resolve.

One sample per pixel, at the pixel centre: the buffers are read from the frame drawn at
ssaa 1 whatever ``render.ssaa`` says (renderer.py's instruments' pass; that pass's image
is exactly the encoded ``colour``). This module reads what draw.py drew; it never draws.
"""
from __future__ import annotations

from dataclasses import replace
from typing import NamedTuple

import numpy as np
from numba import njit

from ..shading.shader import N_TERM_ROWS, TERM_ROWS, call_rows
from ..jit.specialise import call_fast
from .attribute_planes import gather_span, gathered, original_of
from .draw import Drawn, lit_sides, surface_of
from .frame import FLAT, GOURAUD, Frame
from .framebuffer import Framebuffer, resolve
from .setup import ORIG
from .shade_pass import per_pixel_inputs, sample_weights
from .tonemap import tone_map_rows
from .vertex_stage import transform_directions, transform_points

__all__ = ["read_buffers", "vertex_values", "encode_colour", "encode_view", "has_terms", "BUFFER_KEYS", "TERM_KEYS",
           "FLAG_KEYS", "MAX_BUFFER_PIXELS", "DEPTH_OFF_BODY"]

# weights: the pixel's perspective-correct barycentric weights q over its triangle's three
# vertices (Gouraud interpolates the vertex values with them; the probe shows them).
BUFFER_KEYS = ("mask", "triangle", "polygon", "weights", "depth", "position", "normal", "L", "V", "H", "n_dot_l",
               "n_dot_v", "n_dot_h", "v_dot_h", "D", "F", "G", "S", "ambient", "diffuse", "specular", "colour")
MAX_BUFFER_PIXELS = 1 << 24  # about 100 float32 values a pixel: 6.4 GB at this size
# D, F and G exist only where the frame's shader has them (Cook-Torrance, a model file
# defining them). Elsewhere they are 0, a finite placeholder ("finite always": the NaN they
# once held reached .npz files and every reader), and the flag ``has_terms`` (a 0-d bool,
# FLAG_KEYS: not a per-pixel buffer) says whether they are values: 0 is a value D may take.
TERM_KEYS = ("D", "F", "G")
FLAG_KEYS = ("has_terms",)
# ``depth`` where there is no body: finite, like every buffer ("finite always": an inf
# there reached .npz files and whatever read them), and no depth on the body can equal it
# (the body lies beyond the near plane, at depth > 0). ``mask`` says where the body is.
DEPTH_OFF_BODY = 0.0


class ReadBack(NamedTuple):
    """Per covered pixel k, in row-major order (what _read_back fills)."""

    q: np.ndarray  # (4, k) original triangle index, then its perspective-correct q0, q1, q2
    n: np.ndarray  # (3, k) the gathered unit normal, world space
    p: np.ndarray  # (3, k) the gathered world point
    terms: np.ndarray  # (N_TERM_ROWS, k) shade_terms at them
    lit: np.ndarray  # (3, k) shade_samples at them: the colour before the tone map


@njit(cache=True, error_model="numpy", nogil=True)
def _read_back(vis, setup, planes, entries, frame, out):
    """Every covered pixel into ``out`` (a ReadBack), row by row as shade_per_pixel runs:
    the same gather from the same attribute planes, the same float32 row kernel (so the
    same rounding), in the same SingleFrame ``frame``; the points are put back into world
    space. ``entries``: the (lit, terms) entry points of the frame's key
    (shading/entry_points.py)."""
    lit_at, terms_at = entries
    params, origin, inv_scale = frame.params, frame.origin, 1.0 / frame.scale
    out_q, out_n, out_p, out_terms, out_lit = out.q, out.n, out.p, out.terms, out.lit
    height = vis.tri.shape[0]
    scratch = gathered()
    columns, normals, points = scratch.columns, scratch.normals, scratch.points
    lit = np.empty(normals.shape, np.float32)
    terms = np.empty((N_TERM_ROWS, normals.shape[1]), np.float32)
    k = 0
    for y in range(height):
        x, last = vis.spans[y, 0], vis.spans[y, 1]
        while x <= last:
            count, x = gather_span(vis, planes, y, x, last, scratch)
            call_rows(lit_at, params, count, normals, points, lit)
            call_rows(terms_at, params, count, normals, points, terms)
            for i in range(count):
                column = columns[i]
                t = vis.tri[y, column]
                orig, _ = original_of(setup.tri_i, t)
                q0, q1, q2 = sample_weights(t, column, y, setup.tri_i, setup.tri_f, setup.weights)
                out_q[0, k], out_q[1, k], out_q[2, k], out_q[3, k] = orig + 0.0, q0, q1, q2
                for c in range(3):
                    out_n[c, k], out_lit[c, k] = normals[c, i], lit[c, i]
                    out_p[c, k] = origin[c] + points[c, i] * inv_scale
                for r in range(N_TERM_ROWS):
                    out_terms[r, k] = terms[r, i]
                k += 1


def _scalar_and_vectors(terms: np.ndarray) -> dict[str, np.ndarray]:
    """TERM_ROWS of (N_TERM_ROWS, k) terms as (k,) and (k, 3) arrays."""
    return {name: (terms[a] if w == 1 else terms[a:a + w].T) for name, (a, w) in TERM_ROWS.items()}


def _unit(v: np.ndarray) -> np.ndarray:
    length = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.maximum(length, 1e-300)


def _flat_terms(frame: Frame, polygon: np.ndarray, side: np.ndarray):
    """Per pixel: the terms and linear colour of its polygon's side, lit as draw.lit_sides
    lights it (its centroid, its plane's normal; negated on back faces), before the tone map."""
    shader, data = frame.shader, frame.mesh
    face_n = transform_directions(frame.world_from_model, data.polygon_normals)
    centroids = transform_points(frame.world_from_model, data.polygon_centroids)
    picked = [(shader.term_points(face_n * sign, centroids), shader.lit_points(face_n, centroids, flip=sign < 0),
               face_n * sign) for sign in (1.0, -1.0)]
    front = side == 0
    terms = np.where(front, picked[0][0][:, polygon], picked[1][0][:, polygon])
    colour = np.where(front, picked[0][1][:, polygon], picked[1][1][:, polygon])
    normal = np.where(front[:, None], picked[0][2][polygon], picked[1][2][polygon])
    return _scalar_and_vectors(terms), colour.T, normal


def _gouraud_terms(frame: Frame, triangle: np.ndarray, side: np.ndarray, q: np.ndarray, drawn: Drawn):
    """Per pixel: its triangle's vertex terms interpolated with its barycentrics q (3, k);
    the colour from the vertex colours as draw.lit_sides makes them (tone-mapped at the
    vertices), interpolated as shade_interpolated interpolates them."""
    shader = frame.shader
    corners = frame.mesh.mesh.triangles[triangle]  # (k, 3)
    vertex_colour = lit_sides(frame, drawn.n_world, drawn.p_world)
    out_terms = np.zeros((N_TERM_ROWS, len(triangle)))
    out_colour = np.zeros((len(triangle), 3))
    for s, sign in ((0, 1.0), (1, -1.0)):
        at = side == s
        if not at.any():
            continue
        vt = shader.term_points(drawn.n_world * sign, drawn.p_world)
        vc = vertex_colour[s]
        i0, i1, i2 = corners[at, 0], corners[at, 1], corners[at, 2]
        q0, q1, q2 = q[0, at], q[1, at], q[2, at]
        out_terms[:, at] = q0 * vt[:, i0] + q1 * vt[:, i1] + q2 * vt[:, i2]
        out_colour[at] = q0[:, None] * vc[i0] + q1[:, None] * vc[i1] + q2[:, None] * vc[i2]
    terms = _scalar_and_vectors(out_terms)
    for name in ("L", "V", "H"):
        terms[name] = _unit(terms[name])
    return terms, out_colour


def vertex_values(frame: Frame, drawn: Drawn, corners: np.ndarray, side: int) -> tuple[dict, np.ndarray]:
    """At render vertices ``corners`` (k,) seen from the front (side 0) or lit from
    behind (side 1: normals negated): their terms (TERM_ROWS' names, (k,) or (k, 3)) and
    their tone-mapped colours (k, 3), as Gouraud lights them (what _gouraud_terms
    interpolates; the probe shows them)."""
    n, p = drawn.n_world[corners], drawn.p_world[corners]
    terms = _scalar_and_vectors(frame.shader.term_points(-n if side else n, p))
    if not frame.shader.has_terms:
        terms.update({key: np.zeros_like(terms[key]) for key in TERM_KEYS})  # as in read_buffers
    return terms, lit_sides(frame, n, p)[side]


def has_terms(buffers) -> bool:
    """Whether D, F and G of ``buffers`` (read_buffers' dict, or an .npz of it) are the
    model's terms; False: the model has none, and they hold 0. An .npz written before the
    flag existed has no ``has_terms`` and held NaN on the whole frame instead."""
    if "has_terms" in buffers:
        return bool(buffers["has_terms"])
    d = np.asarray(buffers["D"])
    return not (d.size and np.isnan(d).all())


def read_buffers(frame: Frame, drawn: Drawn, fb: Framebuffer) -> dict[str, np.ndarray]:
    """The float buffers (BUFFER_KEYS, the README's table) of ``frame``, which draw.draw
    has just drawn (as ``drawn``) into ``fb`` at one sample per pixel (renderer.py's
    instruments' pass): read back, never drawn again; and the flag ``has_terms`` (FLAG_KEYS)."""
    data, settings = frame.mesh, frame.settings
    vis = fb.vis
    mask = vis.tri >= 0
    count = int(mask.sum())
    read = ReadBack(np.empty((4, count)), np.empty((3, count)), np.empty((3, count)),
                    np.empty((N_TERM_ROWS, count)), np.empty((3, count)))
    q, n_px, p_px, terms, lit = read
    single_space, planes = per_pixel_inputs(frame, drawn, surface_of(frame, drawn))
    entries = (frame.shader.lit_entry, frame.shader.terms_entry)
    call_fast(_read_back, vis, drawn.setup, planes, entries, single_space, read)
    triangle = q[0].astype(np.int64)
    side = (drawn.setup.tri_i[vis.tri[mask], ORIG] < 0).astype(np.int64)
    polygon = data.mesh.triangle_polygon[triangle]
    if settings.interpolation == FLAT:
        values, colour, normal = _flat_terms(frame, polygon, side)
    elif settings.interpolation == GOURAUD:
        values, colour = _gouraud_terms(frame, triangle, side, q[1:], drawn)
        # Gouraud's image weights its vertices with the raster's barycentrics q: its point
        # and normal are those same weights' (the gather's are where the pixel's ray meets
        # the plane; they differ by the vertices' snapping to 1/256 pixel).
        corners = data.mesh.triangles[triangle]
        p_px = np.einsum("ij,ijc->ci", q[1:].T, drawn.p_world[corners])
        n_px = np.einsum("ij,ijc->ci", q[1:].T, drawn.n_world[corners]) * np.where(side == 1, -1.0, 1.0)
        normal = _unit(n_px.T)
    else:
        values, colour, normal = _scalar_and_vectors(terms), lit.T, n_px.T
    p_view = transform_points(frame.view_from_world, p_px.T)
    on_body = {"position": p_px.T, "normal": normal, "depth": -p_view[:, 2], "colour": colour,
               "weights": q[1:].T} | values
    out = {"mask": mask, "triangle": _full(mask, triangle, -1, np.int32), "polygon": _full(mask, polygon, -1, np.int32)}
    # The shader decides, not the material's model name: a model file may define D, F, G.
    terms_exist = bool(frame.shader.has_terms)
    for key in BUFFER_KEYS[3:]:
        value = on_body[key]
        if key in TERM_KEYS and not terms_exist:
            value = np.zeros_like(value)  # the term kernels' NaN for "none" stops here
        fill = DEPTH_OFF_BODY if key == "depth" else 0.0
        out[key] = _full(mask, value, fill, np.float32)
    out["colour"][~mask] = settings.background
    out["has_terms"] = np.array(terms_exist)
    return out


def _full(mask: np.ndarray, values: np.ndarray, fill, dtype) -> np.ndarray:
    """An (H, W[, 3]) array holding ``values`` at the mask's pixels (row-major order) and ``fill`` elsewhere."""
    shape = mask.shape + values.shape[1:]
    out = np.full(shape, fill, dtype)
    out[mask] = values
    return out


def encode_colour(colour: np.ndarray, mask: np.ndarray, settings) -> np.ndarray:
    """(H, W, 3) float32 ``colour`` buffer -> the 8-bit pixels the pipeline writes for it
    (shaded mode, ssaa 1): on the body (``mask``) the tone map (tonemap.tone_map_rows, the
    pipeline's own; not for Gouraud, whose colour is tone-mapped at the vertices already;
    never the background, a display colour), then the resolve pass itself with one
    sample per pixel (clamp, optional sRGB, quantise)."""
    c = np.array(colour, np.float32)
    if settings.interpolation != GOURAUD:
        rows = np.ascontiguousarray(c[mask].T, dtype=np.float64)
        tone_map_rows(rows, rows.shape[1], settings.tone)
        c[mask] = rows.T
    return resolve(c, 1, settings.srgb)


def encode_view(view: np.ndarray) -> np.ndarray:
    """A term view's display colours (H, W, 3) in [0, 1] -> 8 bits: no tone map, no sRGB
    (colour-map values are display values already)."""
    return resolve(np.ascontiguousarray(view, np.float32), 1, False)
