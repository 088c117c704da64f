"""The formula of each term under a material's choices, as text for the probe: the same
formulas terms.py and models.py compute (their docstrings cite the sources), written with
the probe's symbols: c = n.h, m = roughness, F0 = f0, a = shininess (Phong), b =
blinn_shininess (Blinn-Phong). Every clamp and floor the code applies is written out,
so that each formula, evaluated with the probe's printed numbers, gives its printed value
(tests/test_probe_cli.py does so)."""
from __future__ import annotations

__all__ = ["formulas"]

COLOUR = "colour = ambient + diffuse + specular (linear, before tone mapping and clamping)"
AMBIENT = "ambient = ka * Ia"
DIFFUSE = "diffuse = kd * Id * max(0, n.l)"
SPECULAR = "specular = ks * Is * S"

# S of the models other than Cook-Torrance (models._phong, models._blinn_phong).
S_OF_MODEL = {
    "lambert": "S = 0",
    "phong": "S = min(max(0, r.v), 1)^a, r = 2(n.l)n - l; 0 where n.l <= 0",
    "blinn_phong": "S = min(max(0, n.h), 1)^b; 0 where n.l <= 0",
}
# terms.d_beckmann_text, d_beckmann, d_ggx (by distribution and normalisation).
D = {
    ("beckmann", "text"): "D = exp((c^2 - 1) / (m^2 c^2)) / (4 m^2 c^4), c = n.h, m = max(roughness, 0.001); "
                          "0 where c <= 0 or the exponent < -87",
    ("beckmann", "physical"): "D = exp((c^2 - 1) / (m^2 c^2)) / (pi m^2 c^4), c = n.h, m = max(roughness, 0.001); "
                              "0 where c <= 0 or the exponent < -87",
    ("ggx", "text"): "D = m^2 / (pi ((m^2 - 1) c^2 + 1)^2), c = n.h, m = max(roughness, 0.001); 0 where c <= 0",
    ("ggx", "physical"): "D = m^2 / (pi ((m^2 - 1) c^2 + 1)^2), c = n.h, m = max(roughness, 0.001); 0 where c <= 0",
}
# terms.g_v_cavity, g1_smith_beckmann, g1_smith_ggx.
G = {
    ("v_cavity", "beckmann"): "G = min(1, 2 (n.h)(n.v) / (v.h), 2 (n.h)(n.l) / (v.h)); 1 where v.h = 0",
    ("v_cavity", "ggx"): "G = min(1, 2 (n.h)(n.v) / (v.h), 2 (n.h)(n.l) / (v.h)); 1 where v.h = 0",
    ("smith", "beckmann"): "G = G1(n.l) G1(n.v), a = x / (m sqrt(1 - x^2)), m = max(roughness, 0.001), "
                           "G1 = (3.535 a + 2.181 a^2) / (1 + 2.276 a + 2.577 a^2) for a < 1.6, else 1; "
                           "G1 = 0 where x <= 0",
    ("smith", "ggx"): "G = G1(n.l) G1(n.v), G1(x) = 2x / (x + sqrt(m^2 + (1 - m^2) x^2)), m = max(roughness, 0.001); "
                      "G1 = 0 where x <= 0",
}
# terms.f_schlick (with n.v or v.h), f_simple.
F = {
    "schlick": "F = F0 + (1 - F0)(1 - min(max(n.v, 0), 1))^5",
    "schlick_vh": "F = F0 + (1 - F0)(1 - min(max(v.h, 0), 1))^5",
    "simple": "F = 1 / (1 + max(n.v, 0))",
}
# models._s_text, _s_physical.
S_COOK_TORRANCE = {
    "text": "S = F G D / ((n.v)(n.l)); 0 where n.l <= 0 or n.v <= 0; at most 1e30",
    "physical": "S = pi F G D / (4 n.v); 0 where n.l <= 0 or n.v <= 0; at most 1e30",
}
NONE = "none: the model has no such term"


def formulas(material) -> dict[str, str]:
    """{"colour", "ambient", "diffuse", "specular", "S", "D", "F", "G"} -> formula text of
    the Material (material.py) as the shader computes it."""
    out = {"colour": COLOUR, "ambient": AMBIENT, "diffuse": DIFFUSE, "specular": SPECULAR}
    if material.model == "user":  # a model file's own lines (usermodel/formulas.py)
        from ..usermodel.formulas import user_formulas

        return out | user_formulas(material)
    if not material.has_microfacet_terms:
        return out | {"S": S_OF_MODEL[material.model], "D": NONE, "F": NONE, "G": NONE}
    d, g, n = material.distribution, material.geometry, material.normalization
    return out | {"S": S_COOK_TORRANCE[n], "D": D[d, n], "F": F[material.fresnel], "G": G[g, d]}
