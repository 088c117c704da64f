"""The material: every value the lighting reads, typed and validated once.

``Scene.material()`` builds it (the preset resolved, explicit keys on top); every module
that reads material values (the shaders, the probe's formulas, the plots, the glTF
export, the viewer's panel) reads its attributes, never a dict by string.

Phong and Blinn-Phong have an exponent each, as in the lab text: (R·V)^a becomes
(H·N)^b ("величину (R*V)^a можно заменить величиной (H*N)^b"). ``shininess`` is
Phong's a, ``blinn_shininess`` Blinn-Phong's b. In the plane of the light, the angle
between n and h is half the angle between r and v, so for small angles
cos(α/2)^b ≈ exp(-b α²/8) equals cos(α)^a ≈ exp(-a α²/2) when b = 4a: at b = 4a the two
highlights have the same width in that plane (out of it they do not: Blinn-Phong's lobe
is wider across). When ``blinn_shininess`` is not given it equals ``shininess``: a scene
written before the key existed draws as it did (one exponent for both models).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

from ..errors import SceneError

__all__ = ["Material", "MODELS", "USER", "MATERIAL_MODELS", "DISTRIBUTIONS", "GEOMETRIES", "FRESNELS", "NORMALIZATIONS",
           "BLINN_MATCHING_FACTOR", "RANGES"]

MODELS = ("lambert", "phong", "blinn_phong", "cook_torrance")  # the built-in four
USER = "user"  # a model file of the student's own (usermodel/, issue #34)
MATERIAL_MODELS = MODELS + (USER,)
DISTRIBUTIONS = ("beckmann", "ggx")
GEOMETRIES = ("v_cavity", "smith")
FRESNELS = ("schlick", "schlick_vh", "simple")
NORMALIZATIONS = ("text", "physical")
# b = BLINN_MATCHING_FACTOR x a: Blinn-Phong's highlight as wide as Phong's in the plane of the light.
BLINN_MATCHING_FACTOR = 4.0

_CHOICES = {"model": MATERIAL_MODELS, "distribution": DISTRIBUTIONS, "geometry": GEOMETRIES, "fresnel": FRESNELS,
            "normalization": NORMALIZATIONS}
# name -> (lo, hi, lo open); scene.SCHEMA's keys take their ranges from here.
RANGES = {"shininess": (0.0, 10000.0, False), "blinn_shininess": (0.0, 10000.0, False),
           "roughness": (0.0, 1.0, True), "f0": (0.0, 1.0, False)}
_COLOURS = ("ambient", "diffuse", "specular")


def _refuse(name: str, value, allowed: str) -> SceneError:
    return SceneError(f"material.{name} = {value!r}: {allowed}")


def _user_pairs(value) -> tuple[tuple[str, float], ...]:
    """(name, value) pairs sorted by name from pairs or a mapping; finite numbers only."""
    items = value.items() if isinstance(value, dict) else value
    try:
        pairs = [(k, v) for k, v in items]
    except (TypeError, ValueError):
        raise _refuse("user", value, "must be pairs (name, number)") from None
    out = {}
    for k, v in pairs:
        try:
            x = float(v)
        except (TypeError, ValueError):
            x = math.nan
        if not isinstance(k, str) or not k.isidentifier() or isinstance(v, bool) or not math.isfinite(x):
            raise _refuse(f"user.{k}", v, "must be a finite number named by the model file's PARAMETERS")
        out[k] = x
    return tuple(sorted(out.items()))


@dataclass(frozen=True)
class Material:
    """A resolved material. Reflectances are RGB in [0, 1]; ``shininess`` is Phong's
    exponent a, ``blinn_shininess`` Blinn-Phong's b; roughness m, f0 and the four choices
    are Cook-Torrance's. ``preset``: the published material it started from ("none")."""

    model: str = "cook_torrance"
    ambient: tuple[float, float, float] = (0.2, 0.2, 0.2)
    diffuse: tuple[float, float, float] = (0.6, 0.6, 0.6)
    specular: tuple[float, float, float] = (0.5, 0.5, 0.5)
    shininess: float = 32.0
    blinn_shininess: float = 32.0
    roughness: float = 0.3
    f0: float = 0.04
    distribution: str = "beckmann"
    geometry: str = "v_cavity"
    fresnel: str = "schlick"
    normalization: str = "text"
    preset: str = "none"
    # The user model (model "user"): the file's absolute path, and every one of its
    # parameters as (name, value) pairs sorted by name (Scene.material() fills in the
    # file's defaults; the scene checked them against the file's ranges).
    user_model: str = ""
    user: tuple[tuple[str, float], ...] = ()

    def __post_init__(self):
        for name, choices in _CHOICES.items():
            value = getattr(self, name)
            if not isinstance(value, str) or value not in choices:
                raise _refuse(name, value, "allowed are " + ", ".join(choices))
        for name in _COLOURS:
            value = getattr(self, name)
            try:
                rgb = tuple(float(v) for v in value)
            except (TypeError, ValueError):
                rgb = ()
            if len(rgb) != 3 or not all(0.0 <= v <= 1.0 for v in rgb):
                raise _refuse(name, value, "must be three numbers in [0, 1]")
            object.__setattr__(self, name, rgb)
        for name, (lo, hi, lo_open) in RANGES.items():
            value = getattr(self, name)
            try:
                x = float(value)
            except (TypeError, ValueError):
                x = math.nan
            if isinstance(value, bool) or not (lo < x if lo_open else lo <= x) or not x <= hi:
                raise _refuse(name, value, f"must be a number in {'(' if lo_open else '['}{lo:g}, {hi:g}]")
            object.__setattr__(self, name, x)
        if not isinstance(self.preset, str):
            raise _refuse("preset", self.preset, "must be a preset's name or \"none\"")
        if not isinstance(self.user_model, str) or "\0" in self.user_model:
            raise _refuse("user_model", self.user_model, "must be a model file's name")
        if self.model == USER and not self.user_model:
            raise _refuse("user_model", self.user_model, 'material.model = "user" needs a model file')
        object.__setattr__(self, "user", _user_pairs(self.user))

    @classmethod
    def of(cls, values: dict) -> "Material":
        """From a mapping of material leaves (``Scene.material`` gives every one);
        ``blinn_shininess`` absent or None means the same as ``shininess``."""
        values = dict(values)
        if values.get("blinn_shininess") is None:
            values["blinn_shininess"] = values.get("shininess", cls.shininess)
        names = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in values.items() if k in names})

    def with_model(self, model: str, **changes) -> "Material":
        """The same material under another model (and any other changes)."""
        return replace(self, model=model, **changes)

    @property
    def has_microfacet_terms(self) -> bool:
        """Whether the built-in model has D, F and G terms (Cook-Torrance only; a user
        model's own D, F and G: UserModel.has_terms)."""
        return self.model == "cook_torrance"

    def user_values(self) -> dict[str, float]:
        """The user model's parameter values, name -> value."""
        return dict(self.user)

    @property
    def exponent(self) -> float:
        """The exponent the model's S raises its cosine to: a for Phong, b for Blinn-Phong."""
        return self.blinn_shininess if self.model == "blinn_phong" else self.shininess
