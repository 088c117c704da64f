"""The formulas the report typesets are the ones the renderer computes: each expression
tree of report/formulas.py is evaluated and held against the renderer's own scalar kernel
(analysis/factor.s_at, the S the pixels use), for every model and Cook-Torrance variant."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, strategies as st

from shadelab.analysis.factor import material_params, s_at
from shadelab.report import formulas as fm
from shadelab.shading import formulas as probe_formulas
from shadelab.shading.models import DISTRIBUTIONS, FRESNELS, GEOMETRIES, NORMALIZATIONS


def test_every_variant_the_probe_names_has_a_typeset_formula():
    assert set(fm.D) == set(probe_formulas.D)
    assert set(fm.G) == set(probe_formulas.G)
    assert set(fm.F) == set(probe_formulas.F)
    assert set(fm.S_COOK_TORRANCE) == set(probe_formulas.S_COOK_TORRANCE)
    assert set(fm.S_OF_MODEL) == set(probe_formulas.S_OF_MODEL)


def _unit(theta, phi):
    return np.array([math.sin(theta) * math.cos(phi), math.sin(theta) * math.sin(phi), math.cos(theta)])


def _page_s(material: dict, l: np.ndarray, v: np.ndarray) -> float:
    """S evaluated from the equations the report shows for this material, n = +z."""
    n = np.array([0.0, 0.0, 1.0])
    h = (l + v) / np.linalg.norm(l + v)
    r = 2.0 * float(n @ l) * n - l
    env = {"nl": float(n @ l), "nv": float(n @ v), "nh": float(n @ h), "vh": float(v @ h), "rv": float(r @ v),
           "pi": math.pi} | fm.parameters(material)
    env["g1b_nl"] = fm.smith_beckmann_g1_value(env["nl"], env["m"])
    env["g1b_nv"] = fm.smith_beckmann_g1_value(env["nv"], env["m"])
    by_term = {eq.term: eq for eq in fm.model_equations(material)}
    for term in ("D", "G", "F"):
        if term in by_term:
            env[term] = by_term[term].value(env)
    return by_term["S"].value(env)


_MATERIALS = [{"model": m} for m in ("lambert", "phong", "blinn_phong")] + [
    {"model": "cook_torrance", "distribution": d, "geometry": g, "fresnel": f, "normalization": n}
    for d in DISTRIBUTIONS for g in GEOMETRIES for f in FRESNELS for n in NORMALIZATIONS]


@pytest.mark.parametrize("choice", _MATERIALS, ids=lambda c: "/".join(c.values()))
@given(theta_l=st.floats(0.0, 1.45), phi_l=st.floats(0.0, 2 * math.pi), theta_v=st.floats(0.0, 1.45),
       phi_v=st.floats(0.0, 2 * math.pi), roughness=st.floats(0.05, 1.0), f0=st.floats(0.0, 1.0),
       shininess=st.floats(1.0, 200.0), blinn_shininess=st.floats(1.0, 800.0))
def test_the_typeset_s_is_the_kernels_s(choice, theta_l, phi_l, theta_v, phi_v, roughness, f0, shininess,
                                        blinn_shininess):
    material = {"ambient": (0.1,) * 3, "diffuse": (0.5,) * 3, "specular": (0.5,) * 3, "shininess": shininess,
                "blinn_shininess": blinn_shininess,
                "roughness": roughness, "f0": f0, "distribution": "beckmann", "geometry": "v_cavity",
                "fresnel": "schlick", "normalization": "text"} | choice
    l, v = _unit(theta_l, phi_l), _unit(theta_v, phi_v)
    if np.linalg.norm(l + v) < 1e-3:
        return
    kernel = s_at(material_params(material), *l, *v)
    page = _page_s(material, l, v)
    assert page == pytest.approx(kernel, rel=1e-9, abs=1e-12), (choice, page, kernel)


def test_a_wrong_formula_would_be_caught():
    """The comparison can fail: the lab code's precedence slip, exp(c^2 - 1/(m^2 c^2)),
    differs from the kernel's D at an ordinary point."""
    material = {"model": "cook_torrance", "distribution": "beckmann", "geometry": "v_cavity", "fresnel": "schlick",
                "normalization": "text", "roughness": 0.3, "f0": 0.5, "shininess": 10.0,
                "ambient": (0,) * 3, "diffuse": (0,) * 3, "specular": (1,) * 3}
    l, v = _unit(0.4, 0.0), _unit(0.3, 2.0)
    slip = fm.Equation("D|D", fm.Div(fm.call("exp", fm.NH ** 2 - fm.Div(fm.Num(1.0), fm.M ** 2 * fm.NH ** 2)),
                                     fm.Mul((fm.Num(4.0), fm.M ** 2, fm.NH ** 4))), term="D")
    saved = fm.D[("beckmann", "text")]
    try:
        fm.D[("beckmann", "text")] = slip
        wrong = _page_s(material, l, v)
    finally:
        fm.D[("beckmann", "text")] = saved
    assert abs(wrong - s_at(material_params(material), *l, *v)) > 1e-3 * abs(wrong)


def test_values_are_substituted_and_written_in_the_language():
    from shadelab.report.strings import strings

    eq = fm.D[("beckmann", "text")]
    ru = eq.typst({"m": 0.25}, strings("ru").num)
    en = eq.latex({"m": 0.25}, strings("en").num)
    assert '"0,25"' in ru and "m" not in ru.replace("dot", "")
    assert "{0.25}" in en
