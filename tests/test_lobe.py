"""The lobe: S in the plane of incidence, against closed forms and the renderer's own shade()."""
import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, strategies as st

from shadelab import Scene
from shadelab.analysis.lobe import lobe, theta_v_signed_grid
from shadelab.analysis.selection import albedo_materials, lobe_materials, parse_models
from shadelab.shading.models import pack_params, shade

from brdf_reference import s_reference

ANGLES = st.floats(0.0, 89.0)


def close_to_power(s, base, n):
    """s == base^n, allowing for the renderer's base (a dot product) being rounded by
    ~1e-15: near base = 0 a fractional power magnifies that (sqrt(1e-15) = 3e-8)."""
    base = np.maximum(0.0, base)
    expected = base ** n
    tol = np.abs((base + 1e-15) ** n - expected) + 1e-9 * expected + 1e-300
    return np.all(np.abs(s - expected) <= tol)


def material(**changes):
    return Scene.default().updated({f"material.{k}": v for k, v in changes.items()}).material()


@given(theta_l=ANGLES, n=st.floats(0.5, 2000.0))
def test_phong_lobe_is_cos_of_the_angle_from_the_mirror_direction(theta_l, n):
    theta_v = theta_v_signed_grid(2.0)
    s = lobe(material(model="phong", shininess=n), theta_l, theta_v)
    assert close_to_power(s, np.cos(np.radians(theta_v - theta_l)), n)


@given(theta_l=ANGLES, n=st.floats(0.5, 2000.0))
def test_blinn_phong_lobe_is_cos_of_half_the_angle(theta_l, n):
    # In the plane of incidence h lies halfway between l (at -theta_l) and v (at theta_v).
    theta_v = theta_v_signed_grid(2.0)
    s = lobe(material(model="blinn_phong", shininess=n), theta_l, theta_v)
    assert close_to_power(s, np.cos(np.radians(theta_v - theta_l) / 2), n)


@given(theta_l=ANGLES, m=st.floats(0.01, 1.0), f0=st.floats(0.0, 1.0),
       d=st.sampled_from(["beckmann", "ggx"]), g=st.sampled_from(["v_cavity", "smith"]),
       f=st.sampled_from(["schlick", "schlick_vh", "simple"]), norm=st.sampled_from(["text", "physical"]))
def test_cook_torrance_lobe_equals_the_formulas(theta_l, m, f0, d, g, f, norm):
    mat = material(model="cook_torrance", roughness=m, f0=f0, distribution=d, geometry=g, fresnel=f,
                   normalization=norm)
    theta_v = theta_v_signed_grid(3.0)
    s = lobe(mat, theta_l, theta_v)
    tl = math.radians(theta_l)
    l = (-math.sin(tl), 0.0, math.cos(tl))
    expected = [s_reference(mat, l, (math.sin(math.radians(t)), 0.0, math.cos(math.radians(t)))) for t in theta_v]
    # exp is a polynomial in the renderer (relative error < 1e-7, terms.exp_neg)
    assert np.allclose(s, expected, rtol=1e-6, atol=1e-12)


def test_lambert_has_no_lobe():
    assert not lobe(material(model="lambert"), 45.0, theta_v_signed_grid()).any()


def test_lobe_is_what_the_renderer_shades():
    """shade() with only a specular term of unit reflectance returns S itself: place the
    light and the eye along l and v from a point with normal +z."""
    theta_l, theta_v = 35.0, np.array([-70.0, -10.0, 20.0, 35.0, 50.0, 80.0])
    for model in ("phong", "blinn_phong", "cook_torrance"):
        mat = replace(material(model=model), ambient=(0, 0, 0), diffuse=(0, 0, 0), specular=(1, 1, 1))
        s = lobe(mat, theta_l, theta_v)
        tl = math.radians(theta_l)
        light = {"position": (-1e3 * math.sin(tl), 0.0, 1e3 * math.cos(tl)), "ambient": (0,) * 3,
                 "diffuse": (0,) * 3, "specular": (1.0,) * 3}
        for t, s_lobe in zip(np.radians(theta_v), s):
            params = pack_params(mat, light, (1e3 * math.sin(t), 0.0, 1e3 * math.cos(t)))
            assert math.isclose(shade(params, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)[0], s_lobe, rel_tol=1e-9, abs_tol=1e-12)


def test_labels_and_model_lists():
    mat = material(normalization="physical")
    assert parse_models(None, "phong") == ["phong"]
    assert parse_models("all", "phong") == ["lambert", "phong", "blinn_phong", "cook_torrance"]
    shown = lobe_materials(mat, parse_models("all", "x"))
    assert list(shown) == ["lambert", "phong", "blinn_phong", "cook_torrance/physical", "blinn_phong/b=4a"]
    # With Phong and Blinn-Phong both shown, Blinn-Phong also at b = 4a; not when b is 4a
    # already, nor beside one of them alone.
    assert shown["blinn_phong/b=4a"].blinn_shininess == 4 * mat.shininess
    assert shown["blinn_phong/b=4a"].model == "blinn_phong" and shown["blinn_phong"].blinn_shininess == mat.shininess
    assert "blinn_phong/b=4a" not in lobe_materials(replace(mat, blinn_shininess=4 * mat.shininess),
                                                    ["phong", "blinn_phong"])
    assert list(lobe_materials(mat, ["blinn_phong"])) == ["blinn_phong"]
    assert list(albedo_materials(mat, ["cook_torrance", "phong"])) == ["cook_torrance", "cook_torrance/physical",
                                                                       "phong"]


@pytest.mark.slow  # 4-17 s in a warm-cache `make test-fast` (loaded VM): left out of it
@given(peak=st.floats(0.05, 500.0))
def test_the_polar_lobe_radius_labels_keep_apart(peak):
    """The radius labels along the half-disc's base of the viewer's Plots dock (2.8 in
    high, as there): none overlaps the next, whatever the lobe's peak (matplotlib's default
    eight ran together: "16141210 8 6 4 2 0")."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from shadelab.analysis.plots import draw_lobe
    fig = Figure(figsize=(8.0, 2.8), layout="constrained")
    FigureCanvasAgg(fig)
    polar = fig.add_subplot(1, 2, 1, projection="polar")
    theta_v = np.linspace(-90.0, 90.0, 181)
    draw_lobe(polar, None, 45.0, theta_v, {"model": peak * np.cos(np.radians(theta_v - 45.0)).clip(0.0)})
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    boxes = sorted((t.get_window_extent(renderer) for t in polar.yaxis.get_ticklabels()
                    if t.get_visible() and t.get_text()), key=lambda b: b.x0)
    assert len(boxes) >= 2
    for left, right in zip(boxes, boxes[1:]):
        assert left.x1 + 2 <= right.x0 or left.y1 + 1 <= right.y0 or right.y1 + 1 <= left.y0, (left, right)
