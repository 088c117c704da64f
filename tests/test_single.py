"""The float32 twins of the lighting kernels (jit/twins.py): they compute in float32
(no double arithmetic is left in their machine code), agree with the float64 kernels
within float32's error bounds, stay finite where the float64 guards would have rounded to
0, and a guard float32 cannot hold is refused rather than silently zeroed."""
import re

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from numba import njit, typeof, types

from shadelab.shading.models import shade_samples as _shade_samples
from shadelab.jit.twins import single as _single

shade_samples_single = _single(_shade_samples)
from shadelab.shading import shader_for
from shadelab.shading.models import EYE as EYE_AT, IA, IS, KA, KERNEL_KEYS, KS, LIGHT as LIGHT_AT, shade_samples
from shadelab.shading.models import VIEW_DIR as VIEW_AT
from shadelab.jit.twins import single
from shadelab.jit.specialise import call_keyed
from shadelab.shading.term_kernel import N_TERM_ROWS, shade_terms
from test_shading_kernels import LIGHT, material_of, samples, unit

EPS32 = 2.0 ** -24  # float32's unit roundoff
# A double-precision instruction (arithmetic, compare, widening) or math intrinsic in LLVM IR.
_DOUBLE_OP = re.compile(r"= (?:fadd|fsub|fmul|fdiv|frem|fneg|fcmp \w+|fpext)[^\n]*\bdouble\b"
                        r"|@llvm\.\w+\.(?:v\d+)?f64\b")


def _rows(kernel, key, params, n, p, rows=3):
    out = np.empty((rows, n.shape[1]), n.dtype)
    call_keyed(kernel, 0, key, params, n.shape[1], n, p, out)
    return out


def _single(n, p, params):
    return (np.ascontiguousarray(n, np.float32), np.ascontiguousarray(p, np.float32),
            np.asarray(params, np.float32))


# Keys that between them hold every term function (D: Beckmann text and normalised, GGX;
# G: V-cavity, Smith-Beckmann, Smith-GGX; F: Schlick on n.v and v.h, simple; S: text,
# physical), every model's own and every composition (Lambert's among them). The
# Cook-Torrance ones are keys whose float32 row kernel the suite's frames never draw
# (tests/fill_kernel_cache.py's LIT_KEYS leaves them out): the tests here compile them in
# this process, and keep their LLVM IR to be inspected. Why these keys check every key's twin: a twin is one source rewriting (jit/twins.py) of
# the functions a key's kernel is composed of, each rewritten the same whichever key holds
# it, and a key's kernel holds nothing but them: the row kernel's own loop (shade_samples:
# the same in every key), the composition _terms_of(key) returns (Cook-Torrance's
# _terms_with, _no_microfacets for Phong and Blinn-Phong, Lambert's own) and the term
# functions it calls (D, G, F, S, or the model's S). A float64 operation in some key's
# twin is in one of these, so it is in the twin of a key below that holds the same one.
# Three Cook-Torrance keys are the fewest that hold the three F's; the test below computes
# the cover from _terms_of, so a term function added later fails it until a key here holds it.
EVERY_TERM = ("lambert", "phong", "blinn_phong", "cook_torrance/beckmann/v_cavity/simple/text",
              "cook_torrance/beckmann/smith/schlick_vh/physical", "cook_torrance/ggx/smith/schlick/text")


def _parts_of(key):
    """The names of the functions key's row kernel is composed of: the composition
    _terms_of(key) returns and the term functions its closure holds (numba dispatchers)."""
    from shadelab.shading import models

    composition = models._terms_of(key)
    parts = {composition.__qualname__}
    for cell in composition.__closure__ or ():
        term = cell.cell_contents
        parts.add(getattr(term, "py_func", term).__qualname__)
    return parts


def test_the_keys_inspected_hold_every_term_function_of_every_key():
    """EVERY_TERM's kernels hold between them every function any key's kernel is made of."""
    every = set().union(*(_parts_of(key) for key in KERNEL_KEYS))
    held = set().union(*(_parts_of(key) for key in EVERY_TERM))
    assert every - held == set(), f"no key of EVERY_TERM holds {sorted(every - held)}"
    # not vacuous: the parts are the cited terms and the three compositions
    assert {"_d_beckmann_text", "_d_beckmann", "_d_ggx", "_g_v_cavity", "_g_smith_beckmann", "_g_smith_ggx",
            "_f_schlick_nv", "_f_schlick_vh", "_f_simple", "_s_text", "_s_physical", "_phong", "_blinn_phong",
            "_lambert_terms", "_terms_with.<locals>.t", "_no_microfacets.<locals>.t"} <= every


def machine_code(kernel, key, params, n, p, rows):
    """The optimised LLVM IR of ``kernel``'s specialisation for ``key`` and these arrays:
    the very code the other tests here and the frames run. numba's inspect_llvm has none
    for a specialisation loaded from the disk cache, but the cache holds the optimised
    module beside the object code (numba's CodeLibrary keeps it as the module other
    libraries link and inline), and that module is what is read here, compiled or loaded
    alike. Where a numba version keeps no such module, a fresh uncached copy is compiled
    to be inspected (a few CPU-seconds a key)."""
    out = np.empty((rows, n.shape[1]), n.dtype)
    call_keyed(kernel, 0, key, params, n.shape[1], n, p, out)
    arg_types = (types.literal(key),) + tuple(typeof(a) for a in (params, n.shape[1], n, p, out))
    library = kernel.overloads[arg_types].library
    linked = getattr(library, "_get_module_for_linking", None)
    if linked is not None:
        return str(linked())
    fresh = njit(**uncached(kernel))(kernel.py_func)
    _rows(fresh, key, params, n, p, rows)
    (ir,) = fresh.inspect_llvm().values()
    return ir


@pytest.mark.slow  # seconds of work: left out of `make test-fast`
@pytest.mark.parametrize("key", EVERY_TERM)
def test_the_twins_compute_in_float32(key):
    """No double-precision arithmetic or math call in the row kernel's twin (and in the
    term kernel's, for two keys), over keys that hold every term: a float literal or
    constant left float64 would promote its whole formula. (A kernel loaded from the disk
    cache is inspected as loaded: machine_code.)"""
    shader = shader_for(material_of(key), LIGHT, (0.0, 0.0, 5.0))
    n, p = samples(np.random.default_rng(0), LIGHT["position"], (0.0, 0.0, 5.0), 8)
    n, p, params = _single(n, p, shader.params)

    twins = [(shade_samples_single, 3)]
    if key in ("phong", "cook_torrance/beckmann/smith/schlick_vh/physical"):
        twins.append((single(shade_terms), N_TERM_ROWS))
    for kernel, rows in twins:
        ir = machine_code(kernel, key, params, n, p, rows)
        assert "float" in ir and not _DOUBLE_OP.findall(ir), _DOUBLE_OP.findall(ir)[:5]
    if key == "phong":  # not vacuous: the float64 kernel on float64 rows does have them
        assert _DOUBLE_OP.findall(machine_code(shade_samples, key, shader.params, n.astype(float), p.astype(float), 3))


def uncached(kernel):
    return {k: v for k, v in kernel.targetoptions.items() if k != "nopython"}


@pytest.mark.parametrize("key", KERNEL_KEYS)
@settings(max_examples=8)
@given(st.floats(0.05, 1.0), st.floats(0.0, 1.0), st.floats(1.0, 500.0), st.booleans(), st.integers(0, 2 ** 31))
def test_the_twin_equals_the_float64_kernel_within_float32_rounding(key, roughness, f0, shininess, ortho, seed):
    """On the same inputs (normals, points and parameters rounded to float32 once, then
    given to both), away from grazing angles (n.l, n.v >= 0.1), each colour differs from
    the float64 kernel's by at most
        A u |colour| + 8 s u ks Is + u ka Ia                  (u: float32's unit roundoff)
    where A adds up how much each step multiplies the roundings before it (each cosine
    carries a few, about 4 u):
    - 64 for the steps that do not amplify (about 40 roundings);
    - 4 |x|, x the exponent e or 2 is raised to (Beckmann's (c^2 - 1) / (m^2 c^2), the
      powers' log2 S): exp multiplies x's relative rounding by |x|;
    - Cook-Torrance: 16 / (m^2 c^3), c = n.h: D's relative sensitivity to c is at most
      2 / (m^2 c^3) + 4 / c (Beckmann) and 4 / m^2 (GGX, near c = 1); and 8 / (n.v) +
      8 / (n.l), for the quotients and G's products by the cosines;
    - s, the shininess (Phong, Blinn-Phong): base^s multiplies the base's rounding by s
      where the base is near 1, and s base^(s-1) <= s below that (the 8 s u ks Is)."""
    rng = np.random.default_rng(seed)
    towards_eye = unit(rng.normal(size=(3, 1)))[:, 0]
    eye = tuple(5.0 * towards_eye)
    view_dir = tuple(towards_eye) if ortho else None
    # The light within 37 degrees of the eye (as seen from the body) and normals around their
    # bisector: nearly all samples face both (at least 568 of 600 over 3000 seeds tried).
    away = unit(rng.normal(size=(3, 1)))[:, 0]
    light = dict(LIGHT, position=tuple(5.0 * unit((towards_eye + 0.6 * away)[:, None])[:, 0]))
    shader = shader_for(material_of(key, roughness, f0, shininess), light, eye, view_dir)
    p = rng.uniform(-0.5, 0.5, (3, 600))
    to_l = unit(np.asarray(light["position"])[:, None] - p)
    to_v = unit(np.asarray(eye)[:, None] - p) if view_dir is None else np.asarray(view_dir)[:, None]
    n = unit(to_l + to_v + 0.8 * rng.normal(size=(3, 600)))  # mostly facing both, some highlights
    n32, p32, params32 = _single(n, p, shader.params)
    n64, p64 = n32.astype(np.float64), p32.astype(np.float64)
    params64 = params32.astype(np.float64)
    # The bound's quantities, from the same inputs in numpy (float64).
    lv = unit(params64[LIGHT_AT:LIGHT_AT + 3, None] - p64)
    vv = (unit(params64[EYE_AT:EYE_AT + 3, None] - p64) if view_dir is None
          else unit(params64[VIEW_AT:VIEW_AT + 3, None]))
    nl, nv, nh = (n64 * lv).sum(0), (n64 * vv).sum(0), (n64 * unit(lv + vv)).sum(0)
    keep = (nl >= 0.1) & (nv >= 0.1)
    assert keep.sum() > 50
    nl, nv, nh, lv_dot_v = nl[keep], nv[keep], nh[keep], (lv * vv).sum(0)[keep]
    c64 = _rows(shade_samples, key, params64, n64, p64)[:, keep]
    c32 = _rows(shade_samples_single, key, params32, n32, p32)[:, keep].astype(np.float64)
    m = max(roughness, 1e-3)
    x = np.zeros_like(nh)
    if "beckmann" in key:
        x = (nh * nh - 1.0) / (m * m * nh * nh)
    elif key == "phong":  # log2 S, S = max(0, r.v)^s with r.v = 2 (n.l)(n.v) - l.v
        x = shininess * np.log2(np.clip(2 * nl * nv - lv_dot_v, 1e-300, 1.0))
    elif key == "blinn_phong":  # S = max(0, n.h)^s
        x = shininess * np.log2(np.clip(nh, 1e-300, 1.0))
    power = shininess if key in ("phong", "blinn_phong") else 0.0
    ks_is = (params64[KS:KS + 3] * params64[IS:IS + 3])[:, None]
    ambient = (params64[KA:KA + 3] * params64[IA:IA + 3])[:, None]
    amplification = 64 + 4 * np.abs(x)
    if key.startswith("cook_torrance"):
        amplification += 16 / (m * m * np.maximum(nh, 1e-3) ** 3) + 8 / nv + 8 / nl
    bound = amplification * EPS32 * np.abs(c64) + 8 * power * EPS32 * ks_is + EPS32 * ambient
    assert np.all(np.abs(c32 - c64) <= bound), np.max(np.abs(c32 - c64) / bound)


@pytest.mark.parametrize("key", KERNEL_KEYS)
def test_the_twin_is_finite_at_grazing_angles_and_degenerate_directions(key):
    """Grazing normals (within 1e-6 rad of l or v's perpendicular), the light on the point
    and the eye on it: the float64 guards (1e-300, 1e-200, 1e-150) are 0 in float32; their
    float32 values (FLOAT32 in models and terms) keep every colour finite and >= ambient."""
    eye = (0.0, 0.5, 3.0)
    light = dict(LIGHT, position=(0.0, 3.0, 4.0))
    # 5e-324: the least positive double (a Material refuses 0, as the scene does); in the
    # float32 block the twins read it is 0, the M_MIN guard's case.
    for roughness in (5e-324, 1e-3, 0.3, 1.0):
        shader = shader_for(material_of(key, roughness, 0.5, 500.0), light, eye)
        n, p = samples(np.random.default_rng(1), light["position"], eye, 300)
        p[:, 0], p[:, 1] = light["position"], eye  # the light and the eye on the point
        n[:, 2] = -unit(np.asarray(light["position"])[:, None] - p[:, 2:3])[:, 0]  # l = -n
        n32, p32, params32 = _single(n, p, shader.params)
        out = _rows(shade_samples_single, key, params32, n32, p32)
        assert np.isfinite(out).all()
        ambient = (np.asarray(material_of(key).ambient) * np.asarray(LIGHT["ambient"]))[:, None]
        assert np.all(out >= ambient.astype(np.float32) * (1 - 4 * EPS32))
        if key in EVERY_TERM:  # the term kernel's twin: the same terms, kept apart
            terms = _rows(single(shade_terms), key, params32, n32, p32, N_TERM_ROWS)
            assert np.isfinite(terms[16]).all() and np.isfinite(terms[:13]).all()


_NEEDS_A_NAME = """
from numba import njit
@njit
def guarded(x):
    return x / max(x, 1e-300)
"""

_NAMED = """
from numba import njit
_FLOOR = 1e-300
FLOAT32 = {"_FLOOR": 1e-30}
@njit
def guarded(x):
    return max(x, _FLOOR)
"""


def _module(tmp_path, monkeypatch, name, text):
    import importlib
    import sys

    import shadelab.jit.twins as single_module

    (tmp_path / f"{name}.py").write_text(text)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(single_module, "TWINNED_MODULES", single_module.TWINNED_MODULES + (name,))
    sys.modules.pop(name, None)
    return importlib.import_module(name)


def test_a_guard_float32_cannot_hold_is_refused_and_a_named_one_takes_its_float32_value(tmp_path, monkeypatch):
    with pytest.raises(ValueError, match=r"1e-300 is not a normal float32 number"):
        single(_module(tmp_path, monkeypatch, "twin_needs_a_name", _NEEDS_A_NAME).guarded)
    twin = single(_module(tmp_path, monkeypatch, "twin_named", _NAMED).guarded)
    assert twin(np.float32(0.0)) == np.float32(1e-30)
    assert [str(sig.return_type) for sig in twin.nopython_signatures] == ["float32"]


@pytest.mark.parametrize("changes", [
    # World lengths near 1e30 (squares overflow float32) and 1e-30 (squares underflow):
    {"object.scale": 2e29, "camera.distance": 1e30, "light.position": [3e29, 4e29, 1e30]},
    {"object.scale": 1e-30, "camera.distance": 5e-30, "light.position": [3e-30, 4e-30, 5e-30]},
    # World lengths at the schema's WORLD_MAX (1e30; issue 33 refuses more, which the float
    # buffers' float32 cannot hold) seen from inside, the far vertices 1e30 from the eye
    {"body.a": 5e29, "body.b": 3e29, "body.height": 1e30, "body.plane": [0.0, 0.3, 1.0, -6e29],
     "tessellation.segments": 64, "object.scale": 1.0, "camera.distance": 1e29, "render.cull": False},
    {"light.position": [1e30, -1e30, 1e30]},  # a light 1e30 away from a body of size 1
    {"camera.distance": 0.4, "render.cull": False},  # the eye inside the body
])
def test_the_float32_pass_draws_every_scene_scale_as_float64_lighting_does(changes):
    """The per-pixel image (float32, in shade_pass.single_frame's rescaled frame) against
    the scalar float64 path at the pixel's interpolated normal and point, in world space:
    within one level at every covered pixel, and the body drawn."""
    from shadelab import Renderer, Scene
    from shadelab.pipeline.setup import ORIG
    from shadelab.pipeline.shade_pass import original_barycentrics
    from shadelab.shading.models import shade

    r = Renderer()
    scene = Scene.default().updated({"render.width": 64, "render.height": 48, **changes})
    image = r.render(scene)
    fb, drawn, tris = r.framebuffer, r.drawn, r.mesh.triangles
    ys, xs = np.nonzero(fb.vis_tri >= 0)
    assert len(ys) > 300
    for y, x in zip(ys, xs):
        t = int(fb.vis_tri[y, x])
        o = int(drawn.setup.tri_i[t, ORIG])
        orig, sign = (o, 1.0) if o >= 0 else (-1 - o, -1.0)
        q = np.asarray(original_barycentrics(drawn.setup, t, x, y))
        n = sign * (q @ drawn.n_world[tris[orig]])
        rgb = np.clip(shade(r.frame.shader.params, *(n / np.linalg.norm(n)), *(q @ drawn.p_world[tris[orig]])), 0, 1)
        assert np.abs(np.floor(rgb * 255 + 0.5) - image[y, x]).max() <= 1, (y, x)
