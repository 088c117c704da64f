"""The four lighting models: the parameter block, the scalar path and the row kernels.

    colour = ka Ia + kd Id max(0, n.l) + ks Is S        (per channel, before clamping)

with S by model (zero wherever n.l <= 0):
    lambert        S = 0
    phong          S = max(0, r.v)^shininess                   (Phong 1975)
    blinn_phong    S = max(0, n.h)^blinn_shininess             (Blinn 1977)
    cook_torrance  S = F G D / ((n.v)(n.l)), 0 where n.v <= 0  (Cook & Torrance 1982)
                   "physical": S = pi F G D / (4 n.v), D normalised
                   (the microfacet BRDF times pi n.l: the same convention as kd (n.l)).

Two paths share every term (terms.py), every formula below and, for Cook-Torrance, the
one composition of its terms (``_terms_with``):
- the scalar path, ``shade`` and ``specular_factor``, reads the model's choices from the
  parameter block at run time (for plots, flat and Gouraud vertices, tests): its
  Cook-Torrance is the composition of terms that choose by the block's indices
  (``CHOSEN_KEY``);
- the row kernel ``shade_samples(key, ...)`` is specialised explicitly per choice: the
  kernel key (``kernel_key``, e.g. "cook_torrance/ggx/smith/schlick_vh/physical") is a
  compile-time literal (numba.literally), and ``specular_terms``' overload picks the
  chosen terms while typing, so a kernel holds only its own terms (every other one is
  never even compiled) and its loop has no branch on the choice: LLVM vectorises it.
  The row kernel takes S from the same (D, F, G, S) function as the term kernel
  (term_kernel.py), one compiled function per key and precision for both: a function of
  its own for S alone was one more compile per key (docs/jit.md).
"""
from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from numba import literally, njit, types
from numba.core.errors import TypingError
from numba.extending import overload
from numba.np.unsafe.ndarray import to_fixed_tuple

from .material import DISTRIBUTIONS, FRESNELS, GEOMETRIES, MODELS, NORMALIZATIONS, Material
from ..jit.twins import is_single, single
from ..jit.wrappers import keep_python_wrapper
from .terms import (d_beckmann, d_beckmann_text, d_ggx, f_schlick, f_simple, g1_smith_beckmann, g1_smith_ggx,
                    g_v_cavity, pow01)

__all__ = ["pack_params", "kernel_key", "KERNEL_KEYS", "shade", "specular_factor", "shade_samples",
           "specular_terms", "summands", "half_vector", "directions", "KA", "KD", "KS", "IA", "ID", "IS",
           "MODELS", "N_PARAMS", "S_MAX", "ROW_FASTMATH"]


# Parameter block layout (float64): eye, ortho flag, view direction, light, intensities,
# reflectances, scalars, then the model's choices as indices into the tuples above (the
# scalar path reads them; the row kernels are chosen by key instead).
EYE, ORTHO, VIEW_DIR, LIGHT = 0, 3, 4, 7
IA, ID, IS, KA, KD, KS = 10, 13, 16, 19, 22, 25
SHININESS, ROUGHNESS, F0 = 28, 29, 30
MODEL, DISTRIBUTION, GEOMETRY, FRESNEL, NORMALIZATION = 31, 32, 33, 34, 35
BLINN_SHININESS = 36  # Blinn-Phong's own exponent b (SHININESS is Phong's a)
N_PARAMS = 37

# S is capped here so that ks * Is * S is never 0 * inf (NaN): at grazing angles the
# text formula's 1 / ((n.v)(n.l)) grows without bound. Any S this large saturates.
S_MAX = 1e30
_TINY = 1e-300
_HH_MIN = 1e-200  # |l + v|^2 below this: l = -v, no half vector
# Their values in the float32 twins (jit/twins.py): float32's least normal number.
FLOAT32 = {"_TINY": float(np.finfo(np.float32).tiny), "_HH_MIN": float(np.finfo(np.float32).tiny)}
# Fast-math for the pixel loops, but without "no NaNs" and "no infinities": the guards
# above compare against them, and the compiler must not assume them away.
ROW_FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}
# The overloads' options. forceinline: LLVM's inliner left the Cook-Torrance S out of the
# row loop once its exp was fast_math's polynomial, and the call kept the loop scalar.
_OVERLOAD_OPTIONS = {"error_model": "numpy", "fastmath": ROW_FASTMATH, "forceinline": True}


def _field(light, name):
    return light[name] if isinstance(light, Mapping) else getattr(light, name)


def pack_params(material: Material, light, eye_world, view_dir_world=None) -> np.ndarray:
    """The parameter block. ``material``: the Material; ``light``: position, ambient,
    diffuse, specular (a mapping or the Frame's Light); ``view_dir_world``: for an
    orthographic camera, the unit direction towards the viewer (V is then constant)."""
    p = np.zeros(N_PARAMS)
    p[EYE:EYE + 3] = eye_world
    if view_dir_world is not None:
        p[ORTHO] = 1.0
        p[VIEW_DIR:VIEW_DIR + 3] = view_dir_world
    p[LIGHT:LIGHT + 3] = _field(light, "position")
    p[IA:IA + 3], p[ID:ID + 3], p[IS:IS + 3] = (_field(light, k) for k in ("ambient", "diffuse", "specular"))
    p[KA:KA + 3], p[KD:KD + 3], p[KS:KS + 3] = material.ambient, material.diffuse, material.specular
    p[SHININESS], p[ROUGHNESS], p[F0] = material.shininess, material.roughness, material.f0
    p[BLINN_SHININESS] = material.blinn_shininess
    p[MODEL] = MODELS.index(material.model)
    p[DISTRIBUTION] = DISTRIBUTIONS.index(material.distribution)
    p[GEOMETRY] = GEOMETRIES.index(material.geometry)
    p[FRESNEL] = FRESNELS.index(material.fresnel)
    p[NORMALIZATION] = NORMALIZATIONS.index(material.normalization)
    return p


def kernel_key(material: Material) -> str:
    """The row kernel's key: the model, and for Cook-Torrance its D, G, F and normalisation."""
    if material.model != "cook_torrance":
        return material.model
    return "/".join(("cook_torrance", material.distribution, material.geometry, material.fresnel,
                     material.normalization))


KERNEL_KEYS = MODELS[:3] + tuple(f"cook_torrance/{d}/{g}/{f}/{n}" for d in DISTRIBUTIONS for g in GEOMETRIES
                                 for f in FRESNELS for n in NORMALIZATIONS)


# ---- the formulas, one definition each, for both paths ----------------------------------
@njit(cache=True, error_model="numpy")
def _normalize(x, y, z):
    length = math.sqrt(x * x + y * y + z * z)
    inv = 1.0 / max(length, _TINY)  # one division, three products
    return x * inv, y * inv, z * inv, length >= _TINY


@njit(cache=True, error_model="numpy")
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


@njit(cache=True, error_model="numpy")
def half_vector(nx, ny, nz, lx, ly, lz, vx, vy, vz):
    """Unit h = normalize(l + v); l = -v has no half vector, and the normal is the only
    direction left."""
    hx, hy, hz, ok = _normalize(lx + vx, ly + vy, lz + vz)
    if not ok:
        hx, hy, hz = nx, ny, nz
    return hx, hy, hz


@njit(cache=True, error_model="numpy")
def _half(nx, ny, nz, lx, ly, lz, vx, vy, vz):
    """n.h and v.h (v.h >= 0 by construction; the max only absorbs rounding)."""
    hx, hy, hz = half_vector(nx, ny, nz, lx, ly, lz, vx, vy, vz)
    return nx * hx + ny * hy + nz * hz, max(0.0, vx * hx + vy * hy + vz * hz)


@njit(cache=True, error_model="numpy")
def _phong(params, nx, ny, nz, lx, ly, lz, vx, vy, vz):
    nl = nx * lx + ny * ly + nz * lz
    rv = 2.0 * nl * (nx * vx + ny * vy + nz * vz) - (lx * vx + ly * vy + lz * vz)  # r = 2(n.l)n - l
    s = pow01(min(max(0.0, rv), 1.0), params[SHININESS])
    return s if nl > 0.0 else 0.0


@njit(cache=True, error_model="numpy")
def _blinn_phong(params, nx, ny, nz, lx, ly, lz, vx, vy, vz):
    """max(0, n.h) ** b (b: the block's BLINN_SHININESS, the lab's own Blinn-Phong
    exponent), h = normalize(l + v), taken as ((n.(l + v))^2 / |l + v|^2) ** (b / 2): the
    same number without normalising h (a square root and a division fewer per sample).
    Where l + v vanishes (|l + v|^2 <= _HH_MIN) h is the normal, as in half_vector."""
    nl = nx * lx + ny * ly + nz * lz
    hx, hy, hz = lx + vx, ly + vy, lz + vz
    hh = hx * hx + hy * hy + hz * hz
    nh_hh = nx * hx + ny * hy + nz * hz  # |l + v| n.h
    ok = hh > _HH_MIN
    c2 = min(nh_hh * nh_hh / (hh if ok else 1.0), 1.0) if ok else 1.0  # (n.h)^2
    base = c2 if nh_hh > 0.0 or not ok else 0.0
    s = pow01(base, 0.5 * params[BLINN_SHININESS])
    return s if nl > 0.0 else 0.0


# Uniform signatures for the Cook-Torrance terms, so that one composition (``_terms_with``)
# puts together any D, G and F: D(params, c, m), G(params, nh, nv, nl, vh, m),
# F(params, nv, vh, f0), S(params, f, g, d, nv, nl). Each is one cited function of terms.py
# (or S's formula); the block ``params`` is read only by the scalar path's terms, which
# choose by the block's indices at run time (the ``_chosen`` ones below), and ignored by a keyed
# one. Inlined in numba's IR: as separate functions, the adapters cost a fifth more compile
# time than the composition with the cited functions called directly.
@njit(cache=True, error_model="numpy", inline="always")
def _d_beckmann_text(params, c, m):
    return d_beckmann_text(c, m)


@njit(cache=True, error_model="numpy", inline="always")
def _d_beckmann(params, c, m):
    return d_beckmann(c, m)


@njit(cache=True, error_model="numpy", inline="always")
def _d_ggx(params, c, m):
    return d_ggx(c, m)


@njit(cache=True, error_model="numpy", inline="always")
def _g_v_cavity(params, nh, nv, nl, vh, m):
    return g_v_cavity(nh, nv, nl, vh)


@njit(cache=True, error_model="numpy", inline="always")
def _g_smith_beckmann(params, nh, nv, nl, vh, m):
    return g1_smith_beckmann(nl, m) * g1_smith_beckmann(nv, m)


@njit(cache=True, error_model="numpy", inline="always")
def _g_smith_ggx(params, nh, nv, nl, vh, m):
    return g1_smith_ggx(nl, m) * g1_smith_ggx(nv, m)


@njit(cache=True, error_model="numpy", inline="always")
def _f_schlick_nv(params, nv, vh, f0):
    return f_schlick(nv, f0)


@njit(cache=True, error_model="numpy", inline="always")
def _f_schlick_vh(params, nv, vh, f0):
    return f_schlick(vh, f0)


@njit(cache=True, error_model="numpy", inline="always")
def _f_simple(params, nv, vh, f0):
    return f_simple(nv)


# Floors keep the divisions finite where the result is discarded (n.v <= 0) or capped.
@njit(cache=True, error_model="numpy", inline="always")
def _s_text(params, f, g, d, nv, nl):
    return min(f * g * d / max(nv * nl, _TINY), S_MAX) if nv > 0.0 else 0.0


@njit(cache=True, error_model="numpy", inline="always")
def _s_physical(params, f, g, d, nv, nl):
    return min(math.pi * f * g * d / (4.0 * max(nv, _TINY)), S_MAX) if nv > 0.0 else 0.0


_D = {("beckmann", "text"): _d_beckmann_text, ("beckmann", "physical"): _d_beckmann,
      ("ggx", "text"): _d_ggx, ("ggx", "physical"): _d_ggx}
_G = {("v_cavity", "beckmann"): _g_v_cavity, ("v_cavity", "ggx"): _g_v_cavity,
      ("smith", "beckmann"): _g_smith_beckmann, ("smith", "ggx"): _g_smith_ggx}
_F = {"schlick": _f_schlick_nv, "schlick_vh": _f_schlick_vh, "simple": _f_simple}
_S = {"text": _s_text, "physical": _s_physical}

# The scalar path's terms: the same table entries, chosen by the block's indices
# (pack_params: DISTRIBUTIONS.index(...) and so on) at run time instead of by key.
_GGX, _PHYSICAL = float(DISTRIBUTIONS.index("ggx")), float(NORMALIZATIONS.index("physical"))
_V_CAVITY = float(GEOMETRIES.index("v_cavity"))
_SCHLICK, _SCHLICK_VH = float(FRESNELS.index("schlick")), float(FRESNELS.index("schlick_vh"))


@njit(cache=True, error_model="numpy", inline="always")
def _d_chosen(params, c, m):
    if params[DISTRIBUTION] == _GGX:
        return _d_ggx(params, c, m)
    return _d_beckmann(params, c, m) if params[NORMALIZATION] == _PHYSICAL else _d_beckmann_text(params, c, m)


@njit(cache=True, error_model="numpy", inline="always")
def _g_chosen(params, nh, nv, nl, vh, m):
    if params[GEOMETRY] == _V_CAVITY:
        return _g_v_cavity(params, nh, nv, nl, vh, m)
    if params[DISTRIBUTION] == _GGX:
        return _g_smith_ggx(params, nh, nv, nl, vh, m)
    return _g_smith_beckmann(params, nh, nv, nl, vh, m)


@njit(cache=True, error_model="numpy", inline="always")
def _f_chosen(params, nv, vh, f0):
    fresnel = params[FRESNEL]
    if fresnel == _SCHLICK:
        return _f_schlick_nv(params, nv, vh, f0)
    return _f_schlick_vh(params, nv, vh, f0) if fresnel == _SCHLICK_VH else _f_simple(params, nv, vh, f0)


@njit(cache=True, error_model="numpy", inline="always")
def _s_chosen(params, f, g, d, nv, nl):
    if params[NORMALIZATION] == _PHYSICAL:
        return _s_physical(params, f, g, d, nv, nl)
    return _s_text(params, f, g, d, nv, nl)


# The key of the scalar path's composition (not a row kernel's: not in KERNEL_KEYS).
CHOSEN_KEY = "cook_torrance/chosen"


@njit(cache=True, error_model="numpy", inline="always")
def _cook_torrance_inputs(params, nx, ny, nz, lx, ly, lz, vx, vy, vz):
    """What every Cook-Torrance term reads: m, F0, n.l, n.v, n.h, v.h (unit n, l, v)."""
    nl = nx * lx + ny * ly + nz * lz
    nv = nx * vx + ny * vy + nz * vz
    nh, vh = _half(nx, ny, nz, lx, ly, lz, vx, vy, vz)
    return params[ROUGHNESS], params[F0], nl, nv, nh, vh


def _terms_with(d_term, g_term, f_term, s_term):
    """(D, F, G, S) of Cook-Torrance put together from the given terms (unit n, l, v; S is
    0 where n.l <= 0): the one composition, which the image's S (``shade_samples``), the term
    kernel (the probe, the float buffers) and the scalar path (``CHOSEN_KEY``) all use."""
    def t(key, params, nx, ny, nz, lx, ly, lz, vx, vy, vz):
        m, f0, nl, nv, nh, vh = _cook_torrance_inputs(params, nx, ny, nz, lx, ly, lz, vx, vy, vz)
        d, f, g = d_term(params, nh, m), f_term(params, nv, vh, f0), g_term(params, nh, nv, nl, vh, m)
        value = s_term(params, f, g, d, nv, nl)
        return d, f, g, (value if nl > 0.0 else 0.0)
    return t


def _no_microfacets(s_term):
    """(D, F, G, S) of a model without microfacet terms: D, F and G NaN, S its own."""
    def t(key, params, nx, ny, nz, lx, ly, lz, vx, vy, vz):
        return math.nan, math.nan, math.nan, s_term(params, nx, ny, nz, lx, ly, lz, vx, vy, vz)
    return t


def _lambert_terms(key, params, nx, ny, nz, lx, ly, lz, vx, vy, vz):
    return math.nan, math.nan, math.nan, 0.0


def _terms_of(key: str):
    """The (D, F, G, S) function a kernel key names: D, F and G are NaN where the model
    has none (every model but Cook-Torrance). Plain Python, compiled where it is called
    (``specular_terms``), calling the model's S (``_phong``, ``_blinn_phong``) directly."""
    if key == "lambert":
        return _lambert_terms
    if key in ("phong", "blinn_phong"):
        return _no_microfacets(_phong if key == "phong" else _blinn_phong)
    if key == CHOSEN_KEY:
        return _terms_with(_d_chosen, _g_chosen, _f_chosen, _s_chosen)
    _, d, g, f, n = key.split("/")
    return _terms_with(_D[d, n], _G[g, d], _F[f], _S[n])


def _literal_key(name: str, key) -> str:
    """The kernel key a numba overload was typed with; a key that is not a literal, or not
    one of KERNEL_KEYS (or CHOSEN_KEY), is a typing error naming ``name``."""
    if not isinstance(key, types.StringLiteral) or key.literal_value not in KERNEL_KEYS + (CHOSEN_KEY,):
        raise TypingError(f"{name}: the key must be a literal, one of {KERNEL_KEYS}, not {key}")
    return key.literal_value


def _precision_of(nx, impl):
    """``impl``, or its float32 twin (jit/twins.py) where the normal is float32."""
    return single(impl) if is_single(nx) else impl


def specular_terms(key, params, nx, ny, nz, lx, ly, lz, vx, vy, vz):
    """(D, F, G, S) of the model ``key`` names, a compile-time literal (numba code only)."""
    raise NotImplementedError("specular_terms is numba-only: see shading.term_kernel")


@overload(specular_terms, prefer_literal=True, jit_options=_OVERLOAD_OPTIONS)
def _specular_terms_overload(key, params, nx, ny, nz, lx, ly, lz, vx, vy, vz):
    return _precision_of(nx, _terms_of(_literal_key("specular_terms", key)))


# ---- the scalar path: choices read from the parameter block at run time -----------------
@njit(cache=True, error_model="numpy")
def _cook_torrance_runtime(params, nx, ny, nz, lx, ly, lz, vx, vy, vz):
    """Cook-Torrance's S with its terms chosen from the block at run time: ``_terms_with``'s
    composition (the one the row and term kernels use) of the ``_chosen`` terms."""
    return specular_terms(CHOSEN_KEY, params, nx, ny, nz, lx, ly, lz, vx, vy, vz)[3]


@njit(cache=True, error_model="numpy")
def specular_factor(params, nx, ny, nz, lx, ly, lz, vx, vy, vz):
    """S of the block's model for unit n, l, v (0 where n.l <= 0): the public scalar entry."""
    model = params[MODEL]
    if model == 0.0:
        return 0.0
    if model == 1.0:
        return _phong(params, nx, ny, nz, lx, ly, lz, vx, vy, vz)
    if model == 2.0:
        return _blinn_phong(params, nx, ny, nz, lx, ly, lz, vx, vy, vz)
    return _cook_torrance_runtime(params, nx, ny, nz, lx, ly, lz, vx, vy, vz)


@njit(cache=True, error_model="numpy", inline="always")
def summands(params, c, diffuse, s):
    """Channel c of ka Ia, kd Id max(0, n.l) and ks Is S (``diffuse`` = max(0, n.l)): the
    three parts of the colour, which the term kernel keeps apart."""
    return (params[KA + c] * params[IA + c], params[KD + c] * params[ID + c] * diffuse,
            params[KS + c] * params[IS + c] * s)


@njit(cache=True, error_model="numpy", inline="always")
def _combine(params, c, diffuse, s):
    """Channel c of ka Ia + kd Id max(0, n.l) + ks Is S."""
    ambient, diffuse_part, specular_part = summands(params, c, diffuse, s)
    return ambient + diffuse_part + specular_part


@njit(cache=True, error_model="numpy")
def shade(params, nx, ny, nz, px, py, pz):
    """RGB before clamping at world point p with unit normal n. Always finite."""
    lx, ly, lz, vx, vy, vz = _directions(params, nx, ny, nz, px, py, pz)
    diffuse = max(0.0, nx * lx + ny * ly + nz * lz)
    s = specular_factor(params, nx, ny, nz, lx, ly, lz, vx, vy, vz)
    return _combine(params, 0, diffuse, s), _combine(params, 1, diffuse, s), _combine(params, 2, diffuse, s)


# ---- the row kernel ---------------------------------------------------------------------
@njit(cache=True, error_model="numpy", nogil=True, fastmath=ROW_FASTMATH)
def shade_samples(key, params, count, n, p, out):
    """The model ``key`` names over ``count`` samples: n, p (3, count) unit normals and
    world points, out (3, count) colours before clamping. One loop without calls or
    branches on the model, which LLVM vectorises; compiled once per key."""
    literally(key)
    # The block as a tuple of scalars: read from an array, every parameter would have to be
    # re-read after each store to ``out`` (they might alias), and the loop would not vectorise.
    block = to_fixed_tuple(params, N_PARAMS)
    for i in range(count):
        nx, ny, nz = n[0, i], n[1, i], n[2, i]
        lx, ly, lz, vx, vy, vz = _directions(block, nx, ny, nz, p[0, i], p[1, i], p[2, i])
        # S of the one (D, F, G, S) function of the key (its D, F and G, unused, are dead code to LLVM)
        s = specular_terms(key, block, nx, ny, nz, lx, ly, lz, vx, vy, vz)[3]
        diffuse = max(0.0, nx * lx + ny * ly + nz * lz)
        for c in range(3):
            out[c, i] = _combine(block, c, diffuse, s)


keep_python_wrapper(shade_samples)  # called from Python too, with the entry points' types (jit/wrappers.py)

# The per-sample step the term kernel (term_kernel.py) shares with shade_samples.
directions = _directions
