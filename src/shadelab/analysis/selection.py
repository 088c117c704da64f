"""Which curves a plot shows: the models asked for, each with its label.

Labels are the model names; under the physical normalisation (which only
Cook-Torrance has) "/physical" is appended.
"""
from __future__ import annotations

from ..errors import SceneError
from ..shading.material import BLINN_MATCHING_FACTOR, MODELS, RANGES

__all__ = ["parse_models", "label", "lobe_materials", "albedo_materials", "BLINN_MATCHED"]

BLINN_MATCHED = "blinn_phong/b=4a"  # the lobe plot's Blinn-Phong at four times Phong's exponent


def parse_models(text: str | None, scene_model: str) -> list[str]:
    """``None`` -> the scene's model; "all" -> the four (and the scene's model file); else a
    comma-separated list ("user" where the scene's model is a model file)."""
    known = list(MODELS) + (["user"] if scene_model == "user" else [])
    if text is None:
        return [scene_model]
    if text.strip() == "all":
        return known
    names = [t.strip() for t in text.split(",") if t.strip()]
    bad = [n for n in names if n not in known]
    if bad or not names:
        raise SceneError(f"--models {text!r}: must be \"all\" or a comma-separated list of "
                         + ", ".join(known))
    return list(dict.fromkeys(names))


def label(material) -> str:
    if material.model == "user":  # the model file's display name (its NAME, else its stem)
        from ..usermodel.model_file import read_model_file

        return "user: " + read_model_file(material.user_model).model.name
    if material.model == "cook_torrance" and material.normalization == "physical":
        return "cook_torrance/physical"
    return material.model


def lobe_materials(material, models: list[str]) -> dict:
    """The scene's material under each model (its own normalisation)."""
    out = {}
    for model in models:
        m = material.with_model(model)
        out[label(m)] = m
    # Phong's a and Blinn-Phong's b side by side: with both models shown, also Blinn-Phong
    # at b = 4a, where its highlight is as wide as Phong's in this plane (material.py).
    matched = min(BLINN_MATCHING_FACTOR * material.shininess, RANGES["blinn_shininess"][1])
    if {"phong", "blinn_phong"} <= set(models) and matched != material.blinn_shininess:
        out[BLINN_MATCHED] = material.with_model("blinn_phong", blinn_shininess=matched)
    return out


def albedo_materials(material, models: list[str]) -> dict:
    """Each model; Cook-Torrance under both normalisations, text and physical."""
    out = {}
    for model in models:
        norms = ("text", "physical") if model == "cook_torrance" else (material.normalization,)
        for norm in norms:
            m = material.with_model(model, normalization=norm)
            out[label(m)] = m
    return out
