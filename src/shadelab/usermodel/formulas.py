"""The probe's and the report's formula lines of a user model: the file's FORMULA (or
its S by name and line), and D, F, G by name and line where the file defines them."""
from __future__ import annotations

import os

from .model_file import read_model_file

__all__ = ["user_formulas", "S_GUARD"]

# What the row kernels do around the file's S (compiled.py), said with every formula.
S_GUARD = "0 where n.l <= 0; at most 1e30; not finite: the pixel drawn magenta, S = 0 in the buffers"


def _call(source, fname: str) -> str:
    args = "".join(f", {a}" for a in source.arguments[fname])
    return f"{fname}(n.l, n.v, n.h, v.h{args})"


def user_formulas(material) -> dict[str, str]:
    """{"S", "D", "F", "G"} -> text for a Material of model "user"."""
    source = read_model_file(material.user_model)
    shown = os.path.basename(str(source.model.path))
    values = ", ".join(f"{k} = {v:g}" for k, v in material.user_values().items())
    s = source.model.formula or f"S = {_call(source, 'S')}"
    out = {"S": f"{s} [{shown}:{source.lines['S']}, {source.model.name}"
                + (f"; {values}" if values else "") + f"]; {S_GUARD}"}
    for t in ("D", "F", "G"):
        out[t] = (f"{t} = {_call(source, t)} [{shown}:{source.lines[t]}]; not finite: 0"
                  if t in source.arguments else "none: the model file defines no such term")
    return out
