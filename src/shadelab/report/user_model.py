"""The report of a scene whose model is the student's own file (material.model = "user",
issue 34): what the file says (its name, formula line and parameters), the values the
scene gives them, the file's source as the report's code, and which built-in model it is
compared with.

Every value here is read from the file by the loader the renderer uses
(``usermodel.load_user_model``) and from the scene's Material: nothing is recomputed.
"""
from __future__ import annotations

import re

__all__ = ["USER", "family_of", "user_info", "compare_models", "STRINGS"]

USER = "user"
# The built-in model a file is compared with: the one its NAME (else its file name)
# names, most specific first ("Blinn-Phong" before "Phong"); Blinn-Phong if it names none.
_FAMILIES = ("cook_torrance", "blinn_phong", "phong", "lambert")
DEFAULT_FAMILY = "blinn_phong"


def _words(text: str) -> str:
    return re.sub(r"[^a-z]+", "_", text.lower())


def family_of(model) -> str:
    """The built-in model of the same name as the UserModel ``model`` (its NAME or file
    stem: "Blinn-Phong (mine)", blinn_phong_model.py), else Blinn-Phong."""
    for text in (model.name, model.path.stem):
        words = f"_{_words(text)}_"
        for family in _FAMILIES:
            if f"_{family}_" in words or (family == "blinn_phong" and "_blinn_" in words):
                return family
    return DEFAULT_FAMILY


def user_info(material) -> dict | None:
    """JSON-ready facts of the scene's model file (None when the model is built in): its
    path, name, formula line, parameters with the scene's values, source text, whether it
    has its own D, F, G, and the built-in model it is compared with."""
    if material.model != USER:
        return None
    from ..usermodel import load_user_model
    from ..usermodel.model_file import read_model_file

    model = load_user_model(material.user_model, compile=False)
    source = read_model_file(material.user_model).text
    values = material.user_values()
    order = [name for name, _ in material.user]  # the frame record's material.user pairs, in this order
    parameters = [{"name": p.name, "value": values.get(p.name, p.default), "default": p.default, "lo": p.lo,
                   "hi": p.hi, "description": p.description,
                   "src": f"frame.material.user[{order.index(p.name)}][1]" if p.name in order else ""}
                  for p in model.parameters]
    return {"path": str(model.path), "file": model.path.name, "name": model.name, "formula": model.formula,
            "has_terms": model.has_terms, "parameters": parameters, "source": source, "digest": model.digest,
            "family": family_of(model)}


def compare_models(info: dict | None) -> tuple[dict, dict]:
    """The comparison's scene changes (A, B): a built-in model's scene compares Phong
    with Blinn-Phong; a model file's, the file (the scene as it is) with the built-in
    model of the same name."""
    if info is None:
        return {"material.model": "phong"}, {"material.model": "blinn_phong"}
    return {}, {"material.model": info["family"]}


STRINGS = {
    "en": {
        "user_heading": "The model file (the scene's model)",
        "user_text": ("The scene's lighting model is the file {file} ({name}): shadelab adds the ambient and "
                      "diffuse terms, k_a I_a + k_d I_d max(0, N·L), and the file gives the specular factor S of "
                      "k_s I_s S{terms}. Its formula line:"),
        "user_terms": ", and its own D, F and G terms",
        "user_no_formula": "(the file gives no FORMULA line)",
        "user_parameters": "The model file's parameters",
        "user_parameter": "parameter",
        "user_range": "range",
        "user_description": "what it is",
        "user_code": "The model file's code ({file}, sha256 {digest})",
        "compare_heading_user": "{name} against the built-in {family}",
        "compare_caption_user": ("A: the scene under the model file {file}; B: the same under the built-in "
                                 "{family} model; their difference."),
        "user_row": "model file",
        "built_in": "a built-in model",
    },
    "ru": {
        "user_heading": "Файл модели (модель сцены)",
        "user_text": ("Модель освещения сцены — файл {file} ({name}): фоновую и рассеянную составляющие "
                      "k_a I_a + k_d I_d max(0, N·L) shadelab добавляет сам, файл задаёт зеркальный множитель S "
                      "в k_s I_s S{terms}. Его формула:"),
        "user_terms": ", а также свои члены D, F и G",
        "user_no_formula": "(строки FORMULA в файле нет)",
        "user_parameters": "Параметры файла модели",
        "user_parameter": "параметр",
        "user_range": "диапазон",
        "user_description": "смысл",
        "user_code": "Код файла модели ({file}, sha256 {digest})",
        "compare_heading_user": "{name} и встроенная модель {family}",
        "compare_caption_user": ("A — сцена по файлу модели {file}; B — та же сцена по встроенной модели "
                                 "{family}; их разность."),
        "user_row": "файл модели",
        "built_in": "встроенная модель",
    },
}
