"""The built-in models' float32 row kernels as C entry points, one per kernel key
(jit/entry_points.py says why and how): ``lit_entry(key)`` for the colour
(``shade_samples``' twin), ``terms_entry(key)`` for the terms (``shade_terms``' twin).
The Shader (shader.py) hands their addresses to the passes."""
from __future__ import annotations

from ..jit.entry_points import call_rows, entry_point, made_entries
from ..jit.twins import single
from .models import KERNEL_KEYS, N_PARAMS, shade_samples
from .term_kernel import N_TERM_ROWS, shade_terms

__all__ = ["lit_entry", "terms_entry", "call_rows", "made_entries"]

_KINDS = {"lit": (shade_samples, 3), "terms": (shade_terms, N_TERM_ROWS)}


def _entry(kind: str, key: str):
    if key not in KERNEL_KEYS:  # it becomes source and a name
        raise ValueError(f"kernel key {key!r}: not one of shading.models.KERNEL_KEYS")
    kernel, rows = _KINDS[kind]
    return entry_point(kind, single(kernel), rows, key, N_PARAMS)


def lit_entry(key: str) -> int:
    """The address of the float32 row kernel of ``key`` (shading.models.KERNEL_KEYS):
    (3, width) lit colours, before the tone map, from (3, width) normals and points."""
    return _entry("lit", key).address


def terms_entry(key: str) -> int:
    """The address of the float32 term kernel of ``key``: (N_TERM_ROWS, width) terms
    (term_kernel.TERM_ROWS) from (3, width) normals and points."""
    return _entry("terms", key).address
