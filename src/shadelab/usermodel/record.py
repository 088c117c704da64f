"""A model file in a frame record (pipeline/frame_record.py): everything needed to draw
the frame again without the file, the file's text included."""
from __future__ import annotations

from .model_file import read_model_file

__all__ = ["model_file_record"]


def model_file_record(material) -> dict:
    """The model file of a Material of model "user", as plain JSON data: its path (as the
    scene named it), display name, FORMULA line, sha256 of its text (UTF-8), the text
    itself, the value of every parameter the frame was drawn with (the scene's, else the
    file's default) with its range, and what the pipeline does around S (the guard)."""
    from .formulas import S_GUARD

    source = read_model_file(material.user_model)
    model = source.model
    values = material.user_values()
    return {
        "path": str(model.path),
        "name": model.name,
        "formula": model.formula,
        "sha256": model.digest,
        "source": source.text,
        "parameters": {p.name: {"value": values.get(p.name, p.default), "default": p.default, "lo": p.lo,
                                "hi": p.hi} for p in model.parameters},
        "has_terms": model.has_terms,
        "colour": "ka Ia + kd Id max(0, n.l) + ks Is S(n.l, n.v, n.h, v.h, parameters), h = normalize(l + v)",
        "guard": S_GUARD,
    }
