"""The probe agrees with itself: each printed formula, evaluated with the printed numbers,
gives the printed value, in every interpolation (under Gouraud: at each of the three
vertices, and each pixel value is their weighted sum). The evaluators are keyed by the
formula's exact text, so a formula whose text changes without its evaluator fails here."""
import math

import numpy as np
import pytest

from shadelab import Scene
from shadelab.pipeline import Renderer
from shadelab.probe import probe_pixel, probe_record


def _rv(v):
    """r.v, r = 2(n.l)n - l, from the dot products and l.v."""
    return 2.0 * v["n_dot_l"] * v["n_dot_v"] - float(np.dot(v["L"], v["V"]))


def _beckmann(c, m, k):
    m = max(m, 1e-3)
    x = (c * c - 1.0) / (m * m * c * c) if c > 0 else -math.inf
    return math.exp(x) / (k * m * m * c ** 4) if c > 0 and x >= -87.0 else 0.0


def _ggx(c, m):
    m2 = max(m, 1e-3) ** 2
    return m2 / (math.pi * ((m2 - 1.0) * c * c + 1.0) ** 2) if c > 0 else 0.0


def _g1_beckmann(x, m):
    m = max(m, 1e-3)
    if x <= 0:
        return 0.0
    if x >= 1.0:
        return 1.0
    a = x / (m * math.sqrt(1.0 - x * x))
    return (3.535 * a + 2.181 * a * a) / (1.0 + 2.276 * a + 2.577 * a * a) if a < 1.6 else 1.0


def _g1_ggx(x, m):
    m2 = max(m, 1e-3) ** 2
    return 2.0 * x / (x + math.sqrt(m2 + (1.0 - m2) * x * x)) if x > 0 else 0.0


def _schlick(x, f0):
    return f0 + (1.0 - f0) * (1.0 - min(max(x, 0.0), 1.0)) ** 5


# formula text -> (the record's key it gives, evaluator(values, material)).
BECKMANN_D = ("D = exp((c^2 - 1) / (m^2 c^2)) / ({k}m^2 c^4), c = n.h, m = max(roughness, 0.001); "
              "0 where c <= 0 or the exponent < -87")
GGX_D = "D = m^2 / (pi ((m^2 - 1) c^2 + 1)^2), c = n.h, m = max(roughness, 0.001); 0 where c <= 0"
EVALUATORS = {
    "S = 0": lambda v, m: 0.0,
    "S = min(max(0, r.v), 1)^a, r = 2(n.l)n - l; 0 where n.l <= 0":
        lambda v, m: min(max(0.0, _rv(v)), 1.0) ** m.shininess if v["n_dot_l"] > 0 else 0.0,
    "S = min(max(0, n.h), 1)^b; 0 where n.l <= 0":
        lambda v, m: min(max(0.0, v["n_dot_h"]), 1.0) ** m.blinn_shininess if v["n_dot_l"] > 0 else 0.0,
    "S = F G D / ((n.v)(n.l)); 0 where n.l <= 0 or n.v <= 0; at most 1e30":
        lambda v, m: min(v["F"] * v["G"] * v["D"] / (v["n_dot_v"] * v["n_dot_l"]), 1e30)
        if v["n_dot_l"] > 0 and v["n_dot_v"] > 0 else 0.0,
    "S = pi F G D / (4 n.v); 0 where n.l <= 0 or n.v <= 0; at most 1e30":
        lambda v, m: min(math.pi * v["F"] * v["G"] * v["D"] / (4 * v["n_dot_v"]), 1e30)
        if v["n_dot_l"] > 0 and v["n_dot_v"] > 0 else 0.0,
    BECKMANN_D.format(k="4 "): lambda v, m: _beckmann(v["n_dot_h"], m.roughness, 4.0),
    BECKMANN_D.format(k="pi "): lambda v, m: _beckmann(v["n_dot_h"], m.roughness, math.pi),
    GGX_D: lambda v, m: _ggx(v["n_dot_h"], m.roughness),
    "G = min(1, 2 (n.h)(n.v) / (v.h), 2 (n.h)(n.l) / (v.h)); 1 where v.h = 0":
        lambda v, m: min(1.0, 2 * v["n_dot_h"] * v["n_dot_v"] / v["v_dot_h"],
                         2 * v["n_dot_h"] * v["n_dot_l"] / v["v_dot_h"]) if v["v_dot_h"] > 0 else 1.0,
    "G = G1(n.l) G1(n.v), a = x / (m sqrt(1 - x^2)), m = max(roughness, 0.001), "
    "G1 = (3.535 a + 2.181 a^2) / (1 + 2.276 a + 2.577 a^2) for a < 1.6, else 1; G1 = 0 where x <= 0":
        lambda v, m: _g1_beckmann(v["n_dot_l"], m.roughness) * _g1_beckmann(v["n_dot_v"], m.roughness),
    "G = G1(n.l) G1(n.v), G1(x) = 2x / (x + sqrt(m^2 + (1 - m^2) x^2)), m = max(roughness, 0.001); "
    "G1 = 0 where x <= 0":
        lambda v, m: _g1_ggx(v["n_dot_l"], m.roughness) * _g1_ggx(v["n_dot_v"], m.roughness),
    "F = F0 + (1 - F0)(1 - min(max(n.v, 0), 1))^5": lambda v, m: _schlick(v["n_dot_v"], m.f0),
    "F = F0 + (1 - F0)(1 - min(max(v.h, 0), 1))^5": lambda v, m: _schlick(v["v_dot_h"], m.f0),
    "F = 1 / (1 + max(n.v, 0))": lambda v, m: 1.0 / (1.0 + max(v["n_dot_v"], 0.0)),
}
COLOURS = {  # per channel; the light's intensities come from the frame
    "ambient = ka * Ia": lambda v, m, light: np.multiply(m.ambient, light.ambient),
    "diffuse = kd * Id * max(0, n.l)": lambda v, m, light: np.multiply(m.diffuse, light.diffuse) * max(0.0, v["n_dot_l"]),
    "specular = ks * Is * S": lambda v, m, light: np.multiply(m.specular, light.specular) * v["S"],
}
LINEAR_COLOUR = "colour = ambient + diffuse + specular (linear, before tone mapping and clamping)"
GOURAUD_COLOUR = ("colour = w0 c0 + w1 c1 + w2 c2, vertex i's c = the tone map of its ambient + diffuse + "
                  "specular (the lab's clamp: min(max(x, 0), 1))")
SCALARS = ("n_dot_l", "n_dot_v", "n_dot_h", "v_dot_h", "D", "F", "G", "S")

MATERIALS = [
    {"material.model": "phong", "material.shininess": 12.0},
    {"material.model": "blinn_phong", "material.shininess": 12.0, "material.blinn_shininess": 30.0},
    {"material.model": "cook_torrance"},
    {"material.model": "cook_torrance", "material.distribution": "ggx", "material.geometry": "smith",
     "material.fresnel": "schlick_vh", "material.normalization": "physical"},
    {"material.model": "cook_torrance", "material.geometry": "smith", "material.fresnel": "simple",
     "material.roughness": 0.6},
]


def close(got, want, what):
    assert np.allclose(got, want, rtol=2e-4, atol=2e-6), f"{what}: printed {got}, formula gives {want}"


def check_terms(v, material, light, formulas, where):
    """Every term formula of ``formulas`` with the numbers ``v`` gives v's value."""
    for key in ("D", "F", "G"):
        if v[key] is not None:
            close(v[key], EVALUATORS[formulas[key]](v, material), f"{where} {key}")
    close(v["S"], EVALUATORS[formulas["S"]](v, material), f"{where} S")
    for key in ("ambient", "diffuse", "specular"):
        close(v[key], COLOURS[formulas[key]](v, material, light), f"{where} {key}")


@pytest.fixture(scope="module")
def renderer():
    return Renderer()


@pytest.mark.parametrize("interpolation", ["flat", "gouraud", "phong"])
@pytest.mark.parametrize("changes", MATERIALS)
def test_every_printed_formula_gives_the_printed_value(renderer, interpolation, changes):
    scene = Scene.default().updated({"render.width": 64, "render.height": 48, "tessellation.segments": 20,
                                     "render.shading": interpolation, "render.cull": False,
                                     "light.position": [1.5, 2.0, 2.5], **changes})
    frame = renderer.frame_for(scene)
    _, result = probe_pixel(renderer, frame, 0, 0)
    ys, xs = np.nonzero(result.buffers["mask"])
    picked = np.linspace(0, len(xs) - 1, 9).astype(int)
    material, light = frame.material, frame.light
    checked_vertices = 0
    for x, y in zip(xs[picked], ys[picked]):
        rec = probe_record(result, int(x), int(y))
        f = rec["formulas"]
        assert rec["values"].startswith(interpolation)
        # What the probe derives from its own numbers.
        n, l = np.array(rec["normal"]), np.array(rec["L"])
        close(rec["R"], 2 * rec["n_dot_l"] * n - l, "R")
        for angle, dot in (("theta_l", "n_dot_l"), ("theta_v", "n_dot_v"), ("theta_h", "n_dot_h"),
                           ("theta_d", "v_dot_h")):
            assert f[angle] == f"{angle} = acos({dot.replace('_dot_', '.')})"
            close(math.cos(math.radians(rec[angle])), rec[dot], angle)
        if interpolation != "gouraud":
            check_terms(rec, material, light, f, "pixel")
            assert f["colour"] == LINEAR_COLOUR
            close(rec["colour"], np.sum([rec["ambient"], rec["diffuse"], rec["specular"]], axis=0), "colour")
            continue
        assert f["colour"] == GOURAUD_COLOUR
        w = np.array([vertex["weight"] for vertex in rec["vertices"]])
        close(w, rec["weights"], "weights")
        for vertex in rec["vertices"]:
            check_terms(vertex, material, light, f, f"vertex {vertex['vertex']}")
            lit = np.sum([vertex["ambient"], vertex["diffuse"], vertex["specular"]], axis=0)
            close(vertex["colour"], np.clip(lit, 0.0, 1.0), "vertex colour")
            checked_vertices += 1
        for key in SCALARS + ("ambient", "diffuse", "specular", "colour"):
            if rec[key] is None:
                continue
            values = np.array([vertex[key] for vertex in rec["vertices"]], np.float64)
            close(rec[key], np.tensordot(w, values, axes=1), f"interpolated {key}")
    assert interpolation != "gouraud" or checked_vertices == 27
