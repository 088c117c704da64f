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

__all__ = ["pack_params", "shade", "MODELS", "N_PARAMS", "S_MAX"]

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


@njit(cache=True)
def _normalize(x, y, z):
    length = math.sqrt(x * x + y * y + z * z)
    if length < _TINY:
        return 0.0, 0.0, 0.0, False
    return x / length, y / length, z / length, True


@njit(cache=True)
def cook_torrance(params, nl, nv, nh, vh):
    """S for the Cook-Torrance model; finite for every input (n.l > 0 assumed)."""
    if nv <= 0.0:
        return 0.0
    m = params[ROUGHNESS]
    physical = params[NORMALIZATION] == 1.0
    if params[DISTRIBUTION] == 1.0:
        d = d_ggx(nh, m)
    elif physical:
        d = d_beckmann(nh, m)
    else:
        d = d_beckmann_text(nh, m)
    if params[GEOMETRY] == 1.0:
        if params[DISTRIBUTION] == 1.0:
            g = g1_smith_ggx(nl, m) * g1_smith_ggx(nv, m)
        else:
            g = g1_smith_beckmann(nl, m) * g1_smith_beckmann(nv, m)
    else:
        g = g_v_cavity(nh, nv, nl, vh)
    if params[FRESNEL] == 0.0:
        f = f_schlick(nv, params[F0])
    elif params[FRESNEL] == 1.0:
        f = f_schlick(vh, params[F0])
    else:
        f = f_simple(nv)
    if physical:
        s = math.pi * f * g * d / (4.0 * nv)
    else:
        s = f * g * d / (nv * nl)
    return min(s, S_MAX)


@njit(cache=True)
def specular_factor(params, nx, ny, nz, lx, ly, lz, vx, vy, vz):
    """S of the chosen model for unit n, l, v (n.l > 0)."""
    model = params[MODEL]
    if model == 0.0:
        return 0.0
    nl = nx * lx + ny * ly + nz * lz
    if model == 1.0:
        rv = 2.0 * nl * (nx * vx + ny * vy + nz * vz) - (lx * vx + ly * vy + lz * vz)  # r = 2(n.l)n - l
        return max(0.0, rv) ** params[SHININESS]
    hx, hy, hz, ok = _normalize(lx + vx, ly + vy, lz + vz)
    if not ok:  # l = -v: no half vector; the normal is the only direction left
        hx, hy, hz = nx, ny, nz
    nh = nx * hx + ny * hy + nz * hz
    if model == 2.0:
        return max(0.0, nh) ** params[SHININESS]
    nv = nx * vx + ny * vy + nz * vz
    vh = max(0.0, vx * hx + vy * hy + vz * hz)
    return cook_torrance(params, nl, nv, nh, vh)


@njit(cache=True)
def shade(params, nx, ny, nz, px, py, pz):
    """RGB before clamping at world point p with unit normal n. Always finite."""
    lx, ly, lz, ok = _normalize(params[LIGHT] - px, params[LIGHT + 1] - py, params[LIGHT + 2] - pz)
    if not ok:  # the light sits on the point: treat it as straight overhead
        lx, ly, lz = nx, ny, nz
    if params[ORTHO] == 1.0:
        vx, vy, vz = params[VIEW_DIR], params[VIEW_DIR + 1], params[VIEW_DIR + 2]
    else:
        vx, vy, vz, ok = _normalize(params[EYE] - px, params[EYE + 1] - py, params[EYE + 2] - pz)
        if not ok:
            vx, vy, vz = nx, ny, nz
    nl = nx * lx + ny * ly + nz * lz
    diffuse = max(0.0, nl)
    s = specular_factor(params, nx, ny, nz, lx, ly, lz, vx, vy, vz) if nl > 0.0 else 0.0
    r = params[KA] * params[IA] + params[KD] * params[ID] * diffuse + params[KS] * params[IS] * s
    g = params[KA + 1] * params[IA + 1] + params[KD + 1] * params[ID + 1] * diffuse + params[KS + 1] * params[IS + 1] * s
    b = params[KA + 2] * params[IA + 2] + params[KD + 2] * params[ID + 2] * diffuse + params[KS + 2] * params[IS + 2] * s
    return r, g, b


@njit(cache=True)
def clamp01(x):
    """Clamp to [0, 1]; NaN (which the models never make) would map to 0."""
    if x > 1.0:
        return 1.0
    if x >= 0.0:
        return x
    return 0.0
