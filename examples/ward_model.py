"""Ward's isotropic model (G. J. Ward, "Measuring and modeling anisotropic reflection",
SIGGRAPH 1992, eq. 4 with alpha_x = alpha_y = alpha), written as a model file.

Ward's specular BRDF is

    f = rho_s exp(-tan^2(delta) / alpha^2) / (4 pi alpha^2 sqrt(cos(theta_l) cos(theta_v)))

with delta the angle between n and h: tan^2(delta) = (1 - (n.h)^2) / (n.h)^2.
shadelab's colour is ka Ia + kd Id max(0, n.l) + ks Is S, with S the BRDF times
pi (n.l) (the built-in Cook-Torrance's convention), so here

    S = rho_s exp(-tan^2(delta) / alpha^2) sqrt(n.l / n.v) / (4 alpha^2).

Written as microfacet terms (B. Walter, "Notes on the Ward BRDF", 2005): D is the
Beckmann distribution exp(-tan^2 / alpha^2) / (pi alpha^2 (n.h)^4), F the constant rho_s,
and G the shadowing Ward's normalisation implies, (n.h)^4 sqrt((n.l)(n.v)), so that
S = pi F G D / (4 n.v). Its 1 / sqrt(n.v) grows without bound as the view grazes the
surface (`shadelab plot lobe` shows the spike at 90 degrees); its albedo stays below 1 on
0..89.5 degrees even at alpha = 1 (`shadelab plot albedo`: 0.26 at normal view, 0.68 at
89.5 degrees).
"""
import math

NAME = "Ward isotropic"
FORMULA = "S = pi F G D / (4 n.v), 0 where n.v <= 0 or n.h <= 0 (Ward 1992, isotropic)"

PARAMETERS = {
    "alpha": (0.2, 0.02, 1.0, "Ward's roughness alpha: the RMS slope of the surface's facets"),
    "rho_s": (1.0, 0.0, 1.0, "Ward's specular reflectance rho_s"),
}


def D(n_dot_l, n_dot_v, n_dot_h, v_dot_h, alpha):
    """Beckmann's distribution of the facet normals, normalised over the hemisphere."""
    if n_dot_h <= 0.0:
        return 0.0
    c2 = n_dot_h * n_dot_h
    tan2 = (1.0 - c2) / c2
    return math.exp(-tan2 / (alpha * alpha)) / (math.pi * alpha * alpha * c2 * c2)


def F(n_dot_l, n_dot_v, n_dot_h, v_dot_h, rho_s):
    """Ward's model has no Fresnel term: a constant specular reflectance."""
    return rho_s


def G(n_dot_l, n_dot_v, n_dot_h, v_dot_h):
    """The geometric factor Ward's normalisation amounts to (Walter 2005)."""
    if n_dot_l <= 0.0 or n_dot_v <= 0.0:
        return 0.0
    c2 = n_dot_h * n_dot_h
    return c2 * c2 * math.sqrt(n_dot_l * n_dot_v)


def S(n_dot_l, n_dot_v, n_dot_h, v_dot_h, alpha, rho_s):
    """S = pi F G D / (4 n.v): the BRDF times pi n.l."""
    if n_dot_v <= 0.0:
        return 0.0
    d = D(n_dot_l, n_dot_v, n_dot_h, v_dot_h, alpha)
    f = F(n_dot_l, n_dot_v, n_dot_h, v_dot_h, rho_s)
    g = G(n_dot_l, n_dot_v, n_dot_h, v_dot_h)
    return math.pi * f * g * d / (4.0 * n_dot_v)
