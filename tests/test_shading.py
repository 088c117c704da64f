"""Lighting terms and models against hand computations, published properties and
boundary cases; fuzzed for finiteness over the whole parameter space."""
import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, strategies as st

from shadelab.shading.material import Material
from shadelab.shading import terms
from shadelab.shading.models import S_MAX, pack_params, shade
from shadelab.shading.presets import PRESETS

unit = st.floats(0.0, 1.0)


def test_beckmann_text_value_by_hand():
    # c = 0.9, m = 0.3: exp(-0.19 / 0.0729) / (4 * 0.09 * 0.6561)
    assert terms.d_beckmann_text(0.9, 0.3) == pytest.approx(math.exp(-0.19 / 0.0729) / 0.236196, rel=1e-12)
    assert terms.d_beckmann_text(0.9, 0.3) == pytest.approx(0.3124794, rel=1e-6)


def test_beckmann_is_not_the_labs_precedence_slip():
    c, m = 0.9, 0.3
    slip = math.exp(c * c - 1 / (m * m * c * c)) / (4 * m * m * c ** 4)
    assert abs(terms.d_beckmann_text(c, m) - slip) > 0.1


def _projected_integral(d, m, n=4000):
    """Integral of D(h) (n.h) over the hemisphere of h: 2 pi int_0^1 D(c) c dc."""
    c = (np.arange(n) + 0.5) / n
    return 2 * math.pi * sum(d(float(ci), m) * ci for ci in c) / n


@pytest.mark.parametrize("m", [0.15, 0.3, 0.6, 1.0])
def test_normalised_distributions_integrate_to_one(m):
    # Walter et al. 2007, eq. 4: the projected microfacet area is 1.
    assert _projected_integral(terms.d_beckmann, m) == pytest.approx(1.0, rel=2e-3)
    assert _projected_integral(terms.d_ggx, m) == pytest.approx(1.0, rel=2e-3)
    # The lab's form is pi/4 of the normalised one.
    assert terms.d_beckmann_text(0.8, m) == pytest.approx(terms.d_beckmann(0.8, m) * math.pi / 4, rel=1e-12)


def test_ggx_value_by_hand():
    c, m = 0.8, 0.4
    assert terms.d_ggx(c, m) == pytest.approx(0.16 / (math.pi * ((0.16 - 1) * 0.64 + 1) ** 2), rel=1e-12)


def test_v_cavity_by_hand_and_limits():
    assert terms.g_v_cavity(1.0, 1.0, 1.0, 1.0) == 1.0
    nh, nv, nl, vh = 0.9, 0.3, 0.8, 0.7
    assert terms.g_v_cavity(nh, nv, nl, vh) == pytest.approx(min(1, 2 * nh * nv / vh, 2 * nh * nl / vh))
    assert terms.g_v_cavity(0.5, 0.5, 0.5, 0.0) == 1.0  # l = -v: no division by zero


def test_smith_terms():
    assert terms.g1_smith_ggx(1.0, 0.5) == pytest.approx(1.0)
    x, m = 0.4, 0.3
    assert terms.g1_smith_ggx(x, m) == pytest.approx(2 * x / (x + math.sqrt(m * m + (1 - m * m) * x * x)))
    a = x / (m * math.sqrt(1 - x * x))  # 1.4547 < 1.6: the rational branch
    assert terms.g1_smith_beckmann(x, m) == pytest.approx((3.535 * a + 2.181 * a * a) / (1 + 2.276 * a + 2.577 * a * a))
    assert terms.g1_smith_beckmann(0.9, 0.3) == 1.0  # a = 6.88 >= 1.6
    assert terms.g1_smith_beckmann(1.0, 0.3) == 1.0
    assert terms.g1_smith_beckmann(0.0, 0.3) == 0.0
    # Walter's approximation is continuous at a = 1.6 to within 0.1%.
    s = math.sqrt(1 - 0.5 ** 2)
    m_edge = 0.5 / (1.6 * s)
    assert terms.g1_smith_beckmann(0.5, m_edge * 1.0001) == pytest.approx(1.0, abs=1e-3)


def test_schlick_and_simple_fresnel():
    assert terms.f_schlick(1.0, 0.04) == pytest.approx(0.04)
    assert terms.f_schlick(0.0, 0.04) == pytest.approx(1.0)
    assert terms.f_schlick(0.5, 0.2) == pytest.approx(0.2 + 0.8 * 0.5 ** 5)
    assert terms.f_simple(1.0) == 0.5 and terms.f_simple(0.0) == 1.0


# ---- the models, on hand-made geometry -----------------------------------------------

def material(**kw):
    m = dict(model="phong", ambient=(0.1, 0.2, 0.3), diffuse=(0.5, 0.4, 0.3), specular=(0.9, 0.8, 0.7),
             shininess=10.0, roughness=0.3, f0=0.5, distribution="beckmann", geometry="v_cavity",
             fresnel="schlick", normalization="text")
    m.update(kw)
    return Material.of(m)


LIGHT = dict(position=(0.0, 3.0, 4.0), ambient=(0.2, 0.2, 0.2), diffuse=(1.0, 0.9, 0.8), specular=(1.0, 1.0, 1.0))
EYE = (3.0, 0.0, 4.0)


def expected_colour(mat, spec):
    """ka Ia + kd Id (n.l) + ks Is S at p = 0, n = z, for the LIGHT and EYE above."""
    l = np.array(LIGHT["position"]) / 5.0
    nl = l[2]
    return (np.multiply(mat.ambient, LIGHT["ambient"]) + np.multiply(mat.diffuse, LIGHT["diffuse"]) * nl
            + np.multiply(mat.specular, LIGHT["specular"]) * spec)


def shade_here(mat):
    return np.array(shade(pack_params(mat, LIGHT, EYE), 0.0, 0.0, 1.0, 0.0, 0.0, 0.0))


# Geometry by hand: n = (0, 0, 1), l = (0, 3, 4)/5, v = (3, 0, 4)/5.
N_L, N_V = 0.8, 0.8
R = np.array([0, -0.6, 0.8])  # 2 (n.l) n - l
V = np.array([0.6, 0, 0.8])
H = (np.array([0, 0.6, 0.8]) + V) / np.linalg.norm(np.array([0, 0.6, 0.8]) + V)


@given(st.floats(0.0, 1.0), st.floats(0.0, 10000.0))
def test_pow01_is_pow_within_its_error_bound(x, y):
    # exp2(y log2 x): t = y log2 x carries about 2 ulps of |t| (log2, the product), exp2
    # one more; so |pow01 - x**y| <= (|t| + 2) 2^-52 x**y wherever x**y is a normal number.
    exact = x ** y
    got = terms.pow01(x, y)
    if exact >= 2.3e-308:
        t = abs(math.log2(exact))
        assert abs(got - exact) <= (t + 2) * 2.0 ** -52 * exact
    else:  # 0, or below the normal range: nothing a pixel can show
        assert 0.0 <= got < 2.3e-308


def test_pow01_exact_cases():
    assert terms.pow01(0.0, 0.0) == 1.0  # as pow: the lobe of shininess 0 is 1 everywhere
    assert terms.pow01(0.0, 3.0) == 0.0
    assert terms.pow01(0.25, 0.0) == 1.0
    assert terms.pow01(1.0, 7.5) == 1.0
    assert terms.pow01(0.5, 16.0) == 2.0 ** -16
    assert terms.pow01(0.5, 5000.0) == 0.0  # 2^-5000 underflows
    assert terms.pow01(0.5, 1074.0) == 2.0 ** -1074  # the least subnormal, exactly


def test_lambert():
    assert np.allclose(shade_here(material(model="lambert")), expected_colour(material(), 0.0))


def test_phong():
    s = max(0.0, R @ V) ** 10
    assert np.allclose(shade_here(material(model="phong")), expected_colour(material(), s))


def test_blinn_phong():
    s = max(0.0, H[2]) ** 10
    assert np.allclose(shade_here(material(model="blinn_phong")), expected_colour(material(), s))


@pytest.mark.parametrize("dist, geom, fres, norm", [
    ("beckmann", "v_cavity", "schlick", "text"), ("ggx", "smith", "schlick_vh", "text"),
    ("beckmann", "smith", "simple", "physical"), ("ggx", "v_cavity", "schlick", "physical"),
])
def test_cook_torrance_by_hand(dist, geom, fres, norm):
    m, f0 = 0.3, 0.5
    c = H[2]
    vh = V @ H
    if dist == "ggx":
        d = m * m / (math.pi * ((m * m - 1) * c * c + 1) ** 2)
    elif norm == "physical":
        d = math.exp((c * c - 1) / (m * m * c * c)) / (math.pi * m * m * c ** 4)
    else:
        d = math.exp((c * c - 1) / (m * m * c * c)) / (4 * m * m * c ** 4)
    if geom == "v_cavity":
        g = min(1, 2 * c * N_V / vh, 2 * c * N_L / vh)
    elif dist == "ggx":
        g1 = lambda x: 2 * x / (x + math.sqrt(m * m + (1 - m * m) * x * x))
        g = g1(N_L) * g1(N_V)
    else:
        def g1(x):
            a = x / (m * math.sqrt(1 - x * x))
            return 1.0 if a >= 1.6 else (3.535 * a + 2.181 * a * a) / (1 + 2.276 * a + 2.577 * a * a)
        g = g1(N_L) * g1(N_V)
    f = {"schlick": f0 + (1 - f0) * (1 - N_V) ** 5, "schlick_vh": f0 + (1 - f0) * (1 - vh) ** 5,
         "simple": 1 / (1 + N_V)}[fres]
    s = f * g * d / (N_V * N_L) if norm == "text" else math.pi * f * g * d / (4 * N_V)
    mat = material(model="cook_torrance", distribution=dist, geometry=geom, fresnel=fres, normalization=norm)
    assert np.allclose(shade_here(mat), expected_colour(mat, s), rtol=1e-12)


def test_no_specular_where_the_light_is_behind():
    lit_from_below = dict(LIGHT, position=(0.0, 3.0, -4.0))
    for model in ("phong", "blinn_phong", "cook_torrance"):
        params = pack_params(material(model=model), lit_from_below, EYE)
        got = np.array(shade(params, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0))
        assert np.allclose(got, np.multiply(material().ambient, LIGHT["ambient"]))


def test_cook_torrance_zero_where_the_eye_is_below():
    params = pack_params(material(model="cook_torrance"), LIGHT, (3.0, 0.0, -4.0))
    got = np.array(shade(params, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0))
    expected = np.multiply(material().ambient, LIGHT["ambient"]) + np.multiply(material().diffuse,
                                                                                 LIGHT["diffuse"]) * N_L
    assert np.allclose(got, expected)


@pytest.mark.slow  # seconds of work: left out of `make test-fast`
@pytest.mark.parametrize("theta_v", [0.0, 30.0, 60.0, 80.0])
@pytest.mark.parametrize("dist", ["beckmann", "ggx"])
def test_physical_cook_torrance_conserves_energy(theta_v, dist):
    """White furnace: with F = 1 and Smith G, the directional albedo of the microfacet BRDF,
    int f (n.l) dw = int S / pi dw, is at most 1. At normal view only half vectors within
    45 degrees of n send light above the horizon, so the albedo is at most their share of
    the projected distribution, P45 = 1 / (1 + m^2) for GGX, 1 - exp(-1 / m^2) for
    Beckmann, and (Smith's G being close to 1 there) not far below it."""
    mat = material(model="cook_torrance", distribution=dist, geometry="smith", fresnel="schlick", f0=1.0,
                   normalization="physical", roughness=0.5, ambient=(0, 0, 0), diffuse=(0, 0, 0),
                   specular=(1, 1, 1))
    tv = math.radians(theta_v)
    eye = (1e6 * math.sin(tv), 0.0, 1e6 * math.cos(tv))
    n_t, n_p = 200, 200
    total = 0.0
    for i in range(n_t):
        t = (i + 0.5) / n_t * math.pi / 2
        for j in range(n_p):
            p = (j + 0.5) / n_p * 2 * math.pi
            light = dict(LIGHT, position=(1e6 * math.sin(t) * math.cos(p), 1e6 * math.sin(t) * math.sin(p),
                                          1e6 * math.cos(t)), specular=(1, 1, 1))
            s = shade(pack_params(mat, light, eye), 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)[0]
            total += s / math.pi * math.sin(t) * (math.pi / 2 / n_t) * (2 * math.pi / n_p)
    assert total <= 1.0 + 5e-3
    if theta_v == 0.0:
        p45 = 1 / (1 + 0.25) if dist == "ggx" else 1 - math.exp(-1 / 0.25)
        assert 0.75 * p45 <= total <= p45 + 5e-3


vectors = st.tuples(st.floats(-1e6, 1e6), st.floats(-1e6, 1e6), st.floats(-1e6, 1e6))
rgb01 = st.tuples(unit, unit, unit)
rgb_hdr = st.tuples(*(st.floats(0.0, 1e300),) * 3)


@given(vectors, vectors, vectors, st.sampled_from(["lambert", "phong", "blinn_phong", "cook_torrance"]),
       st.sampled_from(["beckmann", "ggx"]), st.sampled_from(["v_cavity", "smith"]),
       st.sampled_from(["schlick", "schlick_vh", "simple"]), st.sampled_from(["text", "physical"]),
       st.floats(1e-300, 1.0), unit, st.floats(0, 10000), rgb01, rgb01, rgb01, rgb_hdr, rgb_hdr, rgb_hdr,
       st.booleans())
def test_every_parameter_in_range_gives_finite_colour(n, light, eye, model, dist, geom, fres, norm, m, f0, shin,
                                                      ka, kd, ks, ia, idf, isp, on_surface):
    length = math.sqrt(sum(c * c for c in n))
    nn = tuple(c / length for c in n) if length > 1e-3 else (0.0, 0.0, 1.0)
    p = light if on_surface else (0.0, 0.0, 0.0)  # the light exactly on the surface point
    mat = Material(model=model, ambient=ka, diffuse=kd, specular=ks, shininess=shin, blinn_shininess=shin,
                   roughness=m, f0=f0, distribution=dist, geometry=geom, fresnel=fres, normalization=norm)
    lt = dict(position=light, ambient=ia, diffuse=idf, specular=isp)
    rgb = shade(pack_params(mat, lt, eye), *nn, *p)
    assert all(not math.isnan(c) and c >= 0 for c in rgb)
    # Never more than every term at its largest: n.l <= 1 and S <= S_MAX.
    for c in range(3):
        assert rgb[c] <= (ka[c] * ia[c] + kd[c] * idf[c] + ks[c] * isp[c] * S_MAX) * (1 + 1e-12)


@pytest.mark.parametrize("case", ["grazing_view", "grazing_light", "l_equals_minus_v", "m_tiny", "f0_edges"])
def test_named_boundary_cases_are_finite(case):
    mat = material(model="cook_torrance")
    light, eye, n = LIGHT, EYE, (0.0, 0.0, 1.0)
    if case == "grazing_view":
        eye = (5.0, 0.0, 1e-300)
    elif case == "grazing_light":
        light = dict(LIGHT, position=(5.0, 0.0, 1e-300))
    elif case == "l_equals_minus_v":
        light, eye = dict(LIGHT, position=(0.0, 0.0, 5.0)), (0.0, 0.0, -5.0)
    elif case == "m_tiny":
        mat = material(model="cook_torrance", roughness=1e-300)
    for f0 in ((0.0, 1.0) if case == "f0_edges" else (0.5,)):
        for norm in ("text", "physical"):
            for dist in ("beckmann", "ggx"):
                m = replace(mat, f0=f0, normalization=norm, distribution=dist)
                rgb = shade(pack_params(m, light, eye), *n, 0.0, 0.0, 0.0)
                assert all(math.isfinite(c) for c in rgb)


def test_specular_cap_prevents_nan_with_zero_reflectance():
    # A huge S times ks = 0 must be 0, not NaN.
    mat = material(model="cook_torrance", specular=(0.0, 0.0, 0.0), roughness=1e-300)
    light = dict(LIGHT, position=(0.0, 0.0, 5.0), specular=(1e300, 1e300, 1e300))
    rgb = shade(pack_params(mat, light, (0.0, 0.0, 5.0)), 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
    # Exactly the ambient and diffuse terms (n.l = 1): the specular one is 0, not NaN.
    expected = np.multiply(mat.ambient, light["ambient"]) + np.multiply(mat.diffuse, light["diffuse"])
    assert np.array_equal(np.array(rgb), expected)


def test_presets_are_in_range():
    for name, p in PRESETS.items():
        for k in ("ambient", "diffuse", "specular"):
            assert all(0 <= c <= 1 for c in p[k]), name
        assert 0 < p["roughness"] <= 1 and 0 <= p["f0"] <= 1
    # Hoffman 2015: gold's F0 is (1.000, 0.782, 0.344); its mean is the preset's scalar.
    assert PRESETS["gold"]["f0"] == pytest.approx((1.0 + 0.782 + 0.344) / 3, abs=1e-3)
