"""The four lighting models behind one numba function, and their parameter block.

The pipeline knows only ``shade(params, n, p)``: a packed float64 parameter block
(built here by ``pack_params`` from the light, the material and the eye) and a
world-space point with its unit normal. It returns the colour before clamping:

    colour = ka Ia + kd Id max(0, n.l) + ks Is S        (per channel)

with S by model (zero wherever n.l <= 0):
    lambert        S = 0
    phong          S = max(0, r.v)^shininess                   (Phong 1975)
    blinn_phong    S = max(0, n.h)^shininess                   (Blinn 1977)
    cook_torrance  S = F G D / ((n.v)(n.l)), 0 where n.v <= 0  (Cook & Torrance 1982)
                   "physical": S = pi F G D / (4 n.v), D normalised
                   (the microfacet BRDF times pi n.l: the same convention as kd (n.l)).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .terms import (d_beckmann, d_beckmann_text, d_ggx, f_schlick, f_simple, g1_smith_beckmann, g1_smith_ggx,
                    g_v_cavity)

__all__ = ["pack_params", "shade", "shade_row", "shade_row_cook_torrance", "MODELS", "N_PARAMS", "S_MAX"]

MODELS = ("lambert", "phong", "blinn_phong", "cook_torrance")
_DISTRIBUTIONS = ("beckmann", "ggx")
_GEOMETRIES = ("v_cavity", "smith")
_FRESNELS = ("schlick", "schlick_vh", "simple")
_NORMALIZATIONS = ("text", "physical")

# Parameter block layout (float64): eye, ortho flag, view direction, light, intensities,
# reflectances, scalars, then the model's choices as small integers.
EYE, ORTHO, VIEW_DIR, LIGHT = 0, 3, 4, 7
IA, ID, IS, KA, KD, KS = 10, 13, 16, 19, 22, 25
SHININESS, ROUGHNESS, F0 = 28, 29, 30
MODEL, DISTRIBUTION, GEOMETRY, FRESNEL, NORMALIZATION = 31, 32, 33, 34, 35
N_PARAMS = 36

# S is capped here so that ks * Is * S is never 0 * inf (NaN): at grazing angles the
# text formula's 1 / ((n.v)(n.l)) grows without bound. Any S this large saturates.
S_MAX = 1e30
_TINY = 1e-300
# Fast-math for the pixel loops, but without "no NaNs" and "no infinities": the guards
# above compare against them, and the compiler must not assume them away.
ROW_FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}


def pack_params(material: dict, light: dict, eye_world, view_dir_world=None) -> np.ndarray:
    """The parameter block. ``material``: the resolved material (Scene.material());
    ``light``: position, ambient, diffuse, specular; ``view_dir_world``: for an
    orthographic camera, the unit direction towards the viewer (V is then constant)."""
    p = np.zeros(N_PARAMS)
    p[EYE:EYE + 3] = eye_world
    if view_dir_world is not None:
        p[ORTHO] = 1.0
        p[VIEW_DIR:VIEW_DIR + 3] = view_dir_world
    p[LIGHT:LIGHT + 3] = light["position"]
    p[IA:IA + 3], p[ID:ID + 3], p[IS:IS + 3] = light["ambient"], light["diffuse"], light["specular"]
    p[KA:KA + 3], p[KD:KD + 3], p[KS:KS + 3] = material["ambient"], material["diffuse"], material["specular"]
    p[SHININESS], p[ROUGHNESS], p[F0] = material["shininess"], material["roughness"], material["f0"]
    p[MODEL] = MODELS.index(material["model"])
    p[DISTRIBUTION] = _DISTRIBUTIONS.index(material["distribution"])
    p[GEOMETRY] = _GEOMETRIES.index(material["geometry"])
    p[FRESNEL] = _FRESNELS.index(material["fresnel"])
    p[NORMALIZATION] = _NORMALIZATIONS.index(material["normalization"])
    return p


@njit(cache=True, error_model="numpy", inline="always")
def _normalize(x, y, z):
    length = math.sqrt(x * x + y * y + z * z)
    inv = 1.0 / max(length, _TINY)  # one division, three products
    return x * inv, y * inv, z * inv, length >= _TINY


@njit(cache=True, error_model="numpy", inline="always")
def cook_torrance(nl, nv, nh, vh, m, f0, distribution, geometry, fresnel, physical):
    """S for the Cook-Torrance model; finite for every input (n.l > 0 assumed).
    distribution: 0 Beckmann, 1 GGX; geometry: 0 V-cavity, 1 Smith; fresnel: 0 Schlick
    with n.v, 1 with v.h, 2 the simple 1 / (1 + n.v); physical: the normalised form."""
    if distribution == 1.0:
        d = d_ggx(nh, m)
    elif physical:
        d = d_beckmann(nh, m)
    else:
        d = d_beckmann_text(nh, m)
    if geometry == 1.0:
        if distribution == 1.0:
            g = g1_smith_ggx(nl, m) * g1_smith_ggx(nv, m)
        else:
            g = g1_smith_beckmann(nl, m) * g1_smith_beckmann(nv, m)
    else:
        g = g_v_cavity(nh, nv, nl, vh)
    if fresnel == 0.0:
        f = f_schlick(nv, f0)
    elif fresnel == 1.0:
        f = f_schlick(vh, f0)
    else:
        f = f_simple(nv)
    # Floors keep the division finite where the result is discarded (n.v <= 0) or capped.
    if physical:
        s = math.pi * f * g * d / (4.0 * max(nv, _TINY))
    else:
        s = f * g * d / max(nv * nl, _TINY)
    return min(s, S_MAX) if nv > 0.0 else 0.0


@njit(cache=True, error_model="numpy", inline="always")
def _directions(params, nx, ny, nz, px, py, pz):
    """Unit l and v at p (the guards: light on the point -> l = n; orthographic -> v fixed)."""
    lx, ly, lz, ok = _normalize(params[LIGHT] - px, params[LIGHT + 1] - py, params[LIGHT + 2] - pz)
    if not ok:  # the light sits on the point: treat it as straight overhead
        lx, ly, lz = nx, ny, nz
    if params[ORTHO] == 1.0:
        vx, vy, vz = params[VIEW_DIR], params[VIEW_DIR + 1], params[VIEW_DIR + 2]
    else:
        vx, vy, vz, ok = _normalize(params[EYE] - px, params[EYE + 1] - py, params[EYE + 2] - pz)
        if not ok:
            vx, vy, vz = nx, ny, nz
    return lx, ly, lz, vx, vy, vz


@njit(cache=True, error_model="numpy", inline="always")
def _half(nx, ny, nz, lx, ly, lz, vx, vy, vz):
    """n.h and v.h; l = -v has no half vector, and the normal is the only direction left."""
    hx, hy, hz, ok = _normalize(lx + vx, ly + vy, lz + vz)
    if not ok:
        hx, hy, hz = nx, ny, nz
    return nx * hx + ny * hy + nz * hz, max(0.0, vx * hx + vy * hy + vz * hz)


@njit(cache=True, error_model="numpy", inline="always")
def specular_factor(params, nx, ny, nz, lx, ly, lz, vx, vy, vz):
    """S of the chosen model for unit n, l, v (0 where n.l <= 0)."""
    model = params[MODEL]
    nl = nx * lx + ny * ly + nz * lz
    if model == 0.0 or nl <= 0.0:
        return 0.0
    if model == 1.0:
        rv = 2.0 * nl * (nx * vx + ny * vy + nz * vz) - (lx * vx + ly * vy + lz * vz)  # r = 2(n.l)n - l
        return max(0.0, rv) ** params[SHININESS]
    nh, vh = _half(nx, ny, nz, lx, ly, lz, vx, vy, vz)
    if model == 2.0:
        return max(0.0, nh) ** params[SHININESS]
    nv = nx * vx + ny * vy + nz * vz
    return cook_torrance(nl, nv, nh, vh, params[ROUGHNESS], params[F0], params[DISTRIBUTION], params[GEOMETRY],
                         params[FRESNEL], params[NORMALIZATION] == 1.0)


@njit(cache=True, error_model="numpy", inline="always")
def _combine(params, c, diffuse, s):
    """Channel c of ka Ia + kd Id max(0, n.l) + ks Is S."""
    return (params[KA + c] * params[IA + c] + params[KD + c] * params[ID + c] * diffuse
            + params[KS + c] * params[IS + c] * s)


@njit(cache=True, error_model="numpy")
def shade(params, nx, ny, nz, px, py, pz):
    """RGB before clamping at world point p with unit normal n. Always finite."""
    lx, ly, lz, vx, vy, vz = _directions(params, nx, ny, nz, px, py, pz)
    diffuse = max(0.0, nx * lx + ny * ly + nz * lz)
    s = specular_factor(params, nx, ny, nz, lx, ly, lz, vx, vy, vz)
    return _combine(params, 0, diffuse, s), _combine(params, 1, diffuse, s), _combine(params, 2, diffuse, s)


@njit(cache=True, error_model="numpy", inline="always", fastmath=ROW_FASTMATH)
def _cook_torrance_loop(params, count, n, p, out, dist, geom):
    m, f0, fres = params[ROUGHNESS], params[F0], params[FRESNEL]
    physical = params[NORMALIZATION] == 1.0
    for i in range(count):
        nx, ny, nz = n[0, i], n[1, i], n[2, i]
        lx, ly, lz, vx, vy, vz = _directions(params, nx, ny, nz, p[0, i], p[1, i], p[2, i])
        nl = nx * lx + ny * ly + nz * lz
        nh, vh = _half(nx, ny, nz, lx, ly, lz, vx, vy, vz)
        s = cook_torrance(nl, nx * vx + ny * vy + nz * vz, nh, vh, m, f0, dist, geom, fres, physical)
        s = s if nl > 0.0 else 0.0
        diffuse = max(0.0, nl)
        for c in range(3):
            out[c, i] = _combine(params, c, diffuse, s)


@njit(cache=True, error_model="numpy", nogil=True, fastmath=ROW_FASTMATH)
def shade_row_cook_torrance(params, count, n, p, out):
    """Cook-Torrance over ``count`` pixels of a row: n, p (3, count) unit normals and world
    points, out (3, count) colours before clamping. The same terms as ``shade``, inlined
    into loops without calls, which LLVM vectorises. One loop per choice of D and G, so
    that each computes only its own terms (with the choices as run-time branches, every
    lane would compute all of them)."""
    dist, geom = params[DISTRIBUTION], params[GEOMETRY]
    if dist == 0.0 and geom == 0.0:
        _cook_torrance_loop(params, count, n, p, out, 0.0, 0.0)
    elif dist == 0.0:
        _cook_torrance_loop(params, count, n, p, out, 0.0, 1.0)
    elif geom == 0.0:
        _cook_torrance_loop(params, count, n, p, out, 1.0, 0.0)
    else:
        _cook_torrance_loop(params, count, n, p, out, 1.0, 1.0)


@njit(cache=True, error_model="numpy", nogil=True)
def shade_row(params, count, n, p, out):
    """Any model over a row, one pixel at a time (Lambert, Phong, Blinn-Phong)."""
    for i in range(count):
        out[0, i], out[1, i], out[2, i] = shade(params, n[0, i], n[1, i], n[2, i], p[0, i], p[1, i], p[2, i])


@njit(cache=True, error_model="numpy", inline="always")
def clamp01(x):
    """Clamp to [0, 1]; NaN (which the models never make) would map to 0."""
    if x > 1.0:
        return 1.0
    if x >= 0.0:
        return x
    return 0.0
