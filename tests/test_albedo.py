"""The albedo A(theta_v) = (1/pi) * integral of S over the hemisphere: against closed
forms, against scipy's adaptive quadrature in other coordinates, and the white furnace."""
import json
import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from shadelab import Scene
from shadelab.analysis.albedo import albedo, lobe_width, theta_v_grid
from shadelab.cli import main

from brdf_reference import albedo_reference

TOL = 1e-3  # the accuracy; the method's own is ~1e-4 (README)


def material(**changes):
    return Scene.default().updated({f"material.{k}": v for k, v in changes.items()}).material()


@pytest.mark.parametrize("n", [0.0, 1.0, 7.5, 51.2, 10000.0])
def test_phong_at_normal_incidence_is_two_over_n_plus_one(n):
    # v = n: r.v = n.l = cos(theta), so A = (1/pi) 2 pi * integral of cos^n sin = 2 / (n + 1).
    assert albedo(material(model="phong", shininess=n), [0.0])[0] == pytest.approx(2 / (n + 1), abs=1e-9)


@pytest.mark.parametrize("n", [0.0, 1.0, 32.0, 10000.0])
def test_blinn_phong_at_normal_incidence_has_its_closed_form(n):
    # v = n: theta_h = theta_l / 2, so A = 8 (1 - 2^-(n+2)/2) / (n + 2).
    expected = 8 * (1 - 2 ** (-(n + 2) / 2)) / (n + 2)
    assert albedo(material(model="blinn_phong", shininess=n), [0.0])[0] == pytest.approx(expected, abs=1e-9)


@pytest.mark.parametrize("d,angles", [("beckmann", [0.0, 30.0, 60.0, 85.0, 89.5]), ("ggx", [0.0, 30.0, 60.0, 80.0])])
def test_a_near_mirror_with_full_fresnel_returns_everything(d, angles):
    # m -> 0 and F = 1: a mirror; G = 1 at h = n, so A = 1. GGX's tail (a fraction
    # m^2 / tan^2 of its projected area lies beyond a half-vector angle) is cut off by the
    # horizon, which is (90 - theta_v) / 2 away: 1.3e-4 of it at 80 deg, 5% at 89.5.
    mat = material(model="cook_torrance", normalization="physical", roughness=1e-3, f0=1.0, distribution=d)
    assert np.allclose(albedo(mat, angles), 1.0, atol=2e-4)


@pytest.mark.parametrize("n", [1.0, 51.2, 10000.0])
def test_phong_equals_its_one_dimensional_reduction(n):
    """About the mirror direction S = cos(alpha)^n, so the alpha integral is closed:
    A = (2/pi) * integral over beta in [0, pi] of (1 - max(0, cos alpha_max)^(n+1)) / (n+1),
    alpha_max(beta) = atan2(sin(theta_v) cos(beta), cos(theta_v)) + 90 deg (the horizon)."""
    from scipy.integrate import quad

    for theta_v in (10.0, 60.0, 85.0, 89.5):
        tv = math.radians(theta_v)

        def inner(beta):
            a_max = math.atan2(math.sin(tv) * math.cos(beta), math.cos(tv)) + math.pi / 2
            return (1 - max(0.0, math.cos(a_max)) ** (n + 1)) / (n + 1)
        expected = 2 / math.pi * quad(inner, 0, math.pi, epsabs=1e-12, limit=200, points=[math.pi / 2])[0]
        assert albedo(material(model="phong", shininess=n), [theta_v])[0] == pytest.approx(expected, abs=1e-6)


def test_lambert_returns_nothing_specular():
    assert not albedo(material(model="lambert"), theta_v_grid(10.0)).any()


# Materials for the independent check: low roughness, high shininess, rough, every D and G,
# both normalisations (the angles include grazing ones).
CASES = [
    ("phong", {"model": "phong", "shininess": 1.0}),
    ("phong-sharp", {"model": "phong", "shininess": 10000.0}),
    ("blinn-sharp", {"model": "blinn_phong", "shininess": 5000.0}),
    ("gold-text", {}),
    ("beckmann-vcavity-rough-text", {"roughness": 1.0}),
    ("ggx-smith-smooth-physical", {"distribution": "ggx", "geometry": "smith", "roughness": 0.02,
                                   "normalization": "physical"}),
    ("beckmann-smith-rough-physical", {"geometry": "smith", "roughness": 0.8, "normalization": "physical",
                                       "fresnel": "schlick_vh"}),
    ("ggx-vcavity-physical", {"distribution": "ggx", "roughness": 0.3, "normalization": "physical",
                              "fresnel": "simple"}),
]


@pytest.mark.slow  # seconds of work: left out of `make test-fast`
@pytest.mark.parametrize("name,changes", CASES, ids=[c[0] for c in CASES])
def test_cli_json_albedo_equals_scipy_adaptive_quadrature(name, changes, capsys):
    sets = []
    for k, v in changes.items():
        sets += ["--set", f"material.{k}={json.dumps(v)}"]
    assert main(["plot", "albedo", "--json", *sets]) == 0
    out = json.loads(capsys.readouterr().out)
    mat = material(**changes)
    label = "cook_torrance/physical" if mat.normalization == "physical" and mat.model == "cook_torrance" \
        else mat.model
    curve = dict(zip(out["theta_v"], out["albedo"][label]))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # quad's round-off notices at 1e-9 tolerances
        for theta_v in (0.0, 60.0, 89.5):
            ref = albedo_reference(mat, theta_v, 2 * lobe_width(mat))
            assert abs(curve[theta_v] - ref) < TOL, (theta_v, curve[theta_v], ref)


@pytest.mark.slow  # seconds of work: left out of `make test-fast`
@settings(max_examples=25)
@given(m=st.floats(1e-3, 1.0), f0=st.floats(0.0, 1.0), d=st.sampled_from(["beckmann", "ggx"]),
       g=st.sampled_from(["v_cavity", "smith"]), f=st.sampled_from(["schlick", "schlick_vh", "simple"]))
def test_physical_normalisation_never_returns_more_than_it_receives(m, f0, d, g, f):
    mat = material(model="cook_torrance", normalization="physical", roughness=m, f0=f0, distribution=d,
                   geometry=g, fresnel=f)
    a = albedo(mat, theta_v_grid(2.5))
    assert np.all(np.isfinite(a)) and np.all(a >= 0)
    assert a.max() <= 1.0 + 1e-4  # the white furnace, within the quadrature's accuracy


def test_text_cook_torrance_exceeds_one_at_grazing_angles():
    """What the lab's formula does: S = F G D / ((n.v)(n.l)) grows like 1 / cos(theta_v)."""
    a = albedo(material(), [0.0, 60.0, 89.5])
    assert a[0] < 1.0 < a[1] < a[2]


def test_angles_outside_the_hemisphere_are_refused():
    with pytest.raises(ValueError):
        albedo(material(), [90.0])


@given(st.lists(st.sampled_from([0.0, -0.0, 0.5, 1e-300, math.pi, 2.0]) | st.floats(-1e6, 1e6, allow_nan=False),
                max_size=70))
def test_the_kernels_sort_gives_np_sorts_values(values):
    """The albedo kernels' own sort (analysis/albedo.py's _sorted, used for numba's
    compile time instead of np.sort's quicksort) returns np.sort's values, in place of
    the slice it was given; being stable, it keeps equal values in their order, signed
    zeros included, as Python's sorted does (numpy's own SIMD sort does not keep the
    signs of zeros: [0, 0, 0, 0, -0] came back with four -0)."""
    from shadelab.analysis.albedo import _sorted

    a = np.array(values, dtype=np.float64)
    view = np.concatenate([a, [7.0]])[: a.size]  # a slice, as the kernels pass
    got = _sorted(view)
    assert np.array_equal(got, np.sort(a))
    stable = np.array(sorted(values), dtype=np.float64)
    assert np.array_equal(np.signbit(got), np.signbit(stable))
    assert np.array_equal(view, got) and (a.size == 0 or np.shares_memory(got, view))


_MODELS = st.sampled_from(["phong", "blinn_phong", "cook_torrance", "lambert"])


@settings(max_examples=30)
@given(st.lists(st.tuples(_MODELS, st.sampled_from([0.05, 0.3]), st.sampled_from([5.0, 80.0]),
                          st.sampled_from(["beckmann", "ggx"]), st.sampled_from([(10.0,), (10.0, 70.0)])),
                min_size=2, max_size=8))
def test_a_remembered_curve_is_the_quadratures_own_for_that_material_and_those_angles(calls):
    """albedo keeps its last curves (albedo._CURVES): whatever order the materials and
    angles come in, each answer is what the quadrature computes afresh for them, and
    changing the answer given changes nothing kept."""
    from shadelab.analysis import albedo as module

    for model, roughness, shininess, d, angles in calls:
        mat = material(model=model, roughness=roughness, shininess=shininess, distribution=d)
        got = albedo(mat, list(angles))
        assert np.array_equal(got, module._albedo(mat, np.radians(np.asarray(angles))))
        got[:] = -1.0
    assert all((kept >= 0).all() for kept in module._CURVES.values())
