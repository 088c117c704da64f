"""Blinn-Phong, written as a model file for shadelab (docs/user-models.md).

The lab text: the specular term ks * Is * (H.N)^b, with H the unit half vector between
the directions to the light and to the eye. shadelab adds the ambient and diffuse terms
(ka Ia + kd Id max(0, n.l)) itself and calls S only where n.l > 0.
"""

NAME = "Blinn-Phong (model file)"
FORMULA = "S = max(0, n.h)^b"

PARAMETERS = {
    # name: (default, lo, hi, "one-line description")
    "b": (32.0, 0.0, 10000.0, "Blinn-Phong exponent b in (n.h)^b: larger is a smaller, sharper highlight"),
}


def S(n_dot_l, n_dot_v, n_dot_h, v_dot_h, b):
    """The specular factor: (n.h)^b, none where h points away from the normal."""
    c = min(max(n_dot_h, 0.0), 1.0)  # rounding can put n.h a hair above 1
    return c ** b
