"""The library of known mistakes, each rendered as a variant of the reference.

A mistake the scene can say is a scene change (interpolation, sRGB, normalisation, the
model, the tessellation) drawn by the renderer as it is. A mistake in the shading
arithmetic is a post-process of the reference's float buffers (Renderer.render_buffers):
the colour recomputed from the buffers' N, L, V and dot products with the mistake made,
the specular factor by the renderer's own scalar kernel (analysis/factor.py) where the
mistake only changes a vector, then encoded by the pipeline's own ``encode_colour``. The
back faces draw the mesh with its winding reversed through the public Renderer; the
other side of the cut is a scene change of the body's planes. Nothing here edits a kernel of the pipeline.

Post-processes work on the per-pixel buffers, so they need a reference lit per pixel or
per polygon (their buffers hold that pixel's or that polygon's N, L, V); under Gouraud
they do not apply. Every variant is an 8-bit image of the reference's size.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Callable

import numpy as np

from ..pipeline.buffers import encode_colour
from ..pipeline.tonemap import tone_map_rows
from .winding import reversed_winding

__all__ = ["Mistake", "MISTAKES", "Context", "variants", "mistake_named"]

_S_MAX = 1e30


@dataclass
class Context:
    """What a variant is made from: the reference scene (at the submission's size), its
    renderer, the reference's Frame and float buffers."""

    scene: object
    renderer: object
    frame: object
    buffers: dict

    @property
    def interpolation(self) -> str:
        return self.scene["render.shading"]

    @property
    def model(self) -> str:
        return self.scene["material.model"]


@dataclass(frozen=True)
class Mistake:
    name: str
    title: str  # what the student did, in words
    applies: Callable[[Context], bool]
    make: Callable[[Context], np.ndarray]


# ---- shared pieces ---------------------------------------------------------------------
def _rendered(ctx: Context, changes: dict) -> np.ndarray:
    return ctx.renderer.render(ctx.scene.updated(changes)).copy()


def _not_gouraud(ctx: Context) -> bool:
    return ctx.interpolation != "gouraud"


def _products(ctx: Context):
    """(kd Id, ks Is) of the frame's material and light, RGB."""
    m, light = ctx.frame.material, ctx.frame.light
    return (np.asarray(m.diffuse, float) * light.diffuse, np.asarray(m.specular, float) * light.specular)


def _encode(ctx: Context, diffuse: np.ndarray, s: np.ndarray, specular_scale: float = 1.0) -> np.ndarray:
    """The 8-bit image of colour = ambient + kd Id diffuse + ks Is S on the body (the
    reference's buffers' ambient; diffuse and S per covered pixel, row-major), encoded as
    the pipeline encodes its colour buffer."""
    b = ctx.buffers
    mask = b["mask"]
    kd_id, ks_is = _products(ctx)
    s = np.clip(np.nan_to_num(s * specular_scale, nan=0.0, posinf=_S_MAX, neginf=-_S_MAX), -_S_MAX, _S_MAX)
    colour = np.array(b["colour"], np.float32)
    lit = b["ambient"][mask].astype(np.float64) + diffuse[:, None] * kd_id + s[:, None] * ks_is
    colour[mask] = np.clip(lit, -3e38, 3e38)
    return encode_colour(colour, mask, ctx.frame.settings)


def _on_body(ctx: Context, key: str) -> np.ndarray:
    return ctx.buffers[key][ctx.buffers["mask"]].astype(np.float64)


def _renderer_s(ctx: Context, n: np.ndarray, l: np.ndarray, v: np.ndarray) -> np.ndarray:
    """S of the frame's material for unit n, l, v (k, 3): the renderer's scalar kernel,
    through analysis/factor.py (which takes l and v in a frame where n = +z)."""
    from ..analysis.factor import material_params, s_many

    helper = np.where(np.abs(n[:, :1]) < 0.9, np.array([[1.0, 0.0, 0.0]]), np.array([[0.0, 1.0, 0.0]]))
    t = helper - np.einsum("ij,ij->i", helper, n)[:, None] * n
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    b = np.cross(n, t)

    def local(d):
        return np.stack([np.einsum("ij,ij->i", d, t), np.einsum("ij,ij->i", d, b), np.einsum("ij,ij->i", d, n)], 1)

    return s_many(material_params(ctx.frame.material), local(l), local(v))


def _shininess(ctx: Context) -> float:
    """The model's exponent: Phong's a, or Blinn-Phong's own b (material.blinn_shininess)."""
    return ctx.frame.material.exponent


# ---- the post-processes ------------------------------------------------------------------
def _h_unnormalised(ctx: Context) -> np.ndarray:
    nl, nv = _on_body(ctx, "n_dot_l"), _on_body(ctx, "n_dot_v")
    base = np.maximum(0.0, nl + nv)  # n.(l + v): h = l + v, never divided by its length
    with np.errstate(over="ignore"):
        s = np.where(nl > 0.0, np.minimum(base ** _shininess(ctx), _S_MAX), 0.0)
    return _encode(ctx, np.maximum(0.0, nl), s)


def _no_clamp_n_dot_l(ctx: Context) -> np.ndarray:
    nl = _on_body(ctx, "n_dot_l")
    return _encode(ctx, nl, _on_body(ctx, "S"))  # kd Id (n.l), negative on the unlit side


def _specular_unguarded(ctx: Context) -> np.ndarray:
    """The specular term without its max(0, .) guard on the lit side: S where n.l <= 0 too."""
    nl, nv = _on_body(ctx, "n_dot_l"), _on_body(ctx, "n_dot_v")
    if ctx.model == "phong":
        lv = np.einsum("ij,ij->i", _on_body(ctx, "L"), _on_body(ctx, "V"))
        base = 2.0 * nl * nv - lv  # r.v, r = 2 (n.l) n - l
    else:
        base = _on_body(ctx, "n_dot_h")
    s = np.minimum(np.maximum(0.0, np.minimum(base, 1.0)) ** _shininess(ctx), _S_MAX)
    return _encode(ctx, np.maximum(0.0, nl), s)


def _reflection_reversed(ctx: Context) -> np.ndarray:
    """Phong with r = reflect(l, n) = l - 2 (n.l) n, GLSL's reflect given l instead of -l: -r."""
    nl, nv = _on_body(ctx, "n_dot_l"), _on_body(ctx, "n_dot_v")
    lv = np.einsum("ij,ij->i", _on_body(ctx, "L"), _on_body(ctx, "V"))
    base = lv - 2.0 * nl * nv  # (-r).v
    s = np.where(nl > 0.0, np.maximum(0.0, np.minimum(base, 1.0)) ** _shininess(ctx), 0.0)
    return _encode(ctx, np.maximum(0.0, nl), s)


def _light_reversed(ctx: Context) -> np.ndarray:
    n, l, v = (_on_body(ctx, k) for k in ("normal", "L", "V"))
    return _encode(ctx, np.maximum(0.0, -_on_body(ctx, "n_dot_l")), _renderer_s(ctx, n, -l, v))


def _flipped_normals(ctx: Context) -> np.ndarray:
    n, l, v = (_on_body(ctx, k) for k in ("normal", "L", "V"))
    return _encode(ctx, np.maximum(0.0, -_on_body(ctx, "n_dot_l")), _renderer_s(ctx, -n, l, v))


def _ct_without_pi(ctx: Context) -> np.ndarray:
    return _encode(ctx, np.maximum(0.0, _on_body(ctx, "n_dot_l")), _on_body(ctx, "S"), math.pi)


def _srgb_encode(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1.0 / 2.4) - 0.055)


def _srgb_extra(ctx: Context) -> np.ndarray:
    """One sRGB encoding more than the scene asks, on the body (twice, or once where the
    lab writes linear values); the background as the reference has it."""
    b, settings = ctx.buffers, ctx.frame.settings
    mask = b["mask"]
    rows = np.ascontiguousarray(b["colour"][mask].T, dtype=np.float64)
    if ctx.interpolation != "gouraud":  # Gouraud's colour is tone-mapped at the vertices already
        tone_map_rows(rows, rows.shape[1], settings.tone)
    colour = np.array(b["colour"], np.float32)
    colour[mask] = _srgb_encode(rows.T)
    plain = replace(settings, tonemap="clamp", exposure=0.0)  # the identity on [0, 1]
    return encode_colour(colour, mask, plain)


def other_side_changes(scene) -> dict | None:
    """The scene changes that keep the other side of the cut: for the lab's truncated cone
    the cone on the apex's side of body.plane (body.planes keep A x + B y + C z + D <= 0,
    so the plane is oriented to hold the apex); for a body with further cuts, the first of
    body.planes turned round. None where there is no cut to turn."""
    planes = [list(p) for p in (scene["body.planes"] or ())]
    if scene["body.kind"] == "truncated_elliptic_cone":
        a, b, c, d = scene["body.plane"]
        side = 1.0 if c * scene["body.height"] + d > 0 else -1.0
        return {"body.kind": "cone", "body.planes": [[-side * a, -side * b, -side * c, -side * d]] + planes}
    if planes:
        return {"body.planes": [[-x for x in planes[0]]] + planes[1:]}
    return None


def _other_side(ctx: Context) -> np.ndarray:
    return _rendered(ctx, other_side_changes(ctx.scene))


def _back_faces(ctx: Context) -> np.ndarray:
    from ..pipeline.vertex_stage import MeshData

    data = ctx.frame.mesh
    flipped = MeshData.of(reversed_winding(data.mesh), data.centre)
    return ctx.renderer.render_frame(replace(ctx.frame, mesh=flipped)).image.copy()


def _too_coarse(ctx: Context) -> np.ndarray:
    n = ctx.frame.mesh.mesh.segments
    return _rendered(ctx, {"tessellation.segments": max(3, n // 4)})


def _other_model(ctx: Context) -> np.ndarray:
    # The same exponent: the one the scene's model reads, given to the other model's key.
    other, key = ("blinn_phong", "material.blinn_shininess") if ctx.model == "phong" else ("phong", "material.shininess")
    return _rendered(ctx, {"material.model": other, key: _shininess(ctx)})


def _other_normalisation(ctx: Context) -> np.ndarray:
    other = "text" if ctx.frame.material.normalization == "physical" else "physical"
    return _rendered(ctx, {"material.normalization": other})


def _d_has_pi(ctx: Context) -> bool:
    m = ctx.frame.material
    return ctx.model == "cook_torrance" and (m.distribution == "ggx" or m.normalization == "physical") \
        and _not_gouraud(ctx)


MISTAKES: tuple[Mistake, ...] = (
    Mistake("h_not_normalised", "Blinn-Phong's H not normalised: (N·(L+V))^n",
            lambda c: c.model == "blinn_phong" and _not_gouraud(c), _h_unnormalised),
    Mistake("n_dot_l_unclamped", "max(0, ·) missing on N·L: the diffuse term goes negative on the unlit side",
            lambda c: c.model != "lambert" and _not_gouraud(c), _no_clamp_n_dot_l),
    Mistake("specular_unclamped", "max(0, ·) missing on the specular term: the highlight is not cut off where N·L ≤ 0",
            lambda c: c.model in ("phong", "blinn_phong") and _not_gouraud(c), _specular_unguarded),
    Mistake("phong_blinn_swapped", "Phong's R·V used for Blinn-Phong's N·H with the same exponent (or the reverse)",
            lambda c: c.model in ("phong", "blinn_phong"), _other_model),
    Mistake("phong_exponent_for_blinn", "Phong's exponent used for Blinn-Phong: n where Blinn-Phong needs about 4n "
            "for the same highlight (the highlight too wide)",
            lambda c: c.model == "blinn_phong",
            lambda c: _rendered(c, {"material.blinn_shininess": _shininess(c) / 4.0})),
    Mistake("reflection_reversed", "Phong's reflection vector reversed: reflect(L, N) instead of reflect(−L, N)",
            lambda c: c.model == "phong" and _not_gouraud(c), _reflection_reversed),
    Mistake("vertex_lighting", "lit at the vertices (Gouraud) instead of per pixel",
            lambda c: c.interpolation != "gouraud", lambda c: _rendered(c, {"render.shading": "gouraud"})),
    Mistake("flat_shading", "flat (one colour per polygon) instead of smooth shading",
            lambda c: c.interpolation != "flat", lambda c: _rendered(c, {"render.shading": "flat"})),
    Mistake("srgb_missing", "sRGB encoding missing: linear values written to the image",
            lambda c: bool(c.scene["render.srgb"]), lambda c: _rendered(c, {"render.srgb": False})),
    Mistake("srgb_twice", "sRGB encoding applied twice (once too often)", lambda c: True, _srgb_extra),
    Mistake("light_reversed", "the light vector reversed: L = P − light instead of light − P",
            lambda c: _not_gouraud(c), _light_reversed),
    Mistake("ct_without_pi", "Cook-Torrance's D without its 1/π (the specular π times too strong)",
            _d_has_pi, _ct_without_pi),
    Mistake("ct_other_normalisation", "Cook-Torrance with the other normalisation (text ↔ physical)",
            lambda c: c.model == "cook_torrance", _other_normalisation),
    Mistake("normals_flipped", "normals pointing inwards (flipped)", lambda c: _not_gouraud(c), _flipped_normals),
    Mistake("back_faces_drawn", "back faces drawn instead of front faces (the winding rule reversed)",
            lambda c: bool(c.scene["render.cull"]), _back_faces),
    Mistake("other_side_kept", "the other side of the cut kept (for the lab's cone: the piece holding the apex)",
            lambda c: other_side_changes(c.scene) is not None, _other_side),
    Mistake("tessellation_too_coarse", "a tessellation too coarse for the tolerance asked (a quarter of the segments)",
            lambda c: c.frame.mesh.mesh.segments >= 8 and c.scene["body.kind"] != "mesh", _too_coarse),
)


def mistake_named(name: str) -> Mistake:
    for m in MISTAKES:
        if m.name == name:
            return m
    raise KeyError(name)


def variants(ctx: Context) -> dict[str, np.ndarray]:
    """name -> 8-bit image of every mistake that applies to the reference ``ctx``."""
    out = {}
    for m in MISTAKES:
        if m.applies(ctx):
            out[m.name] = m.make(ctx)
    return out
