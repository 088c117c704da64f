"""Which curves a plot shows: the models asked for, each with its label.

Labels are the model names; under the physical normalisation (which only
Cook-Torrance has) "/physical" is appended.
"""
from __future__ import annotations

from ..errors import SceneError
from ..shading.models import MODELS

__all__ = ["parse_models", "label", "lobe_materials", "albedo_materials"]


def parse_models(text: str | None, scene_model: str) -> list[str]:
    """``None`` -> the scene's model; "all" -> the four; else a comma-separated list."""
    if text is None:
        return [scene_model]
    if text.strip() == "all":
        return list(MODELS)
    names = [t.strip() for t in text.split(",") if t.strip()]
    bad = [n for n in names if n not in MODELS]
    if bad or not names:
        raise SceneError(f"--models {text!r}: must be \"all\" or a comma-separated list of "
                         + ", ".join(MODELS))
    return list(dict.fromkeys(names))


def label(material: dict) -> str:
    if material["model"] == "cook_torrance" and material["normalization"] == "physical":
        return "cook_torrance/physical"
    return material["model"]


def lobe_materials(material: dict, models: list[str]) -> dict[str, dict]:
    """The scene's material under each model (its own normalisation)."""
    out = {}
    for model in models:
        m = dict(material, model=model)
        out[label(m)] = m
    return out


def albedo_materials(material: dict, models: list[str]) -> dict[str, dict]:
    """Each model; Cook-Torrance under both normalisations, text and physical."""
    out = {}
    for model in models:
        norms = ("text", "physical") if model == "cook_torrance" else (material["normalization"],)
        for norm in norms:
            m = dict(material, model=model, normalization=norm)
            out[label(m)] = m
    return out
