"""One scene value checked against its schema entry, and shown in an error message.

Python and numpy numbers and lists are taken alike; whatever cannot be a finite double
(10**400, nan, a string) is refused naming the key, the value (shown on one line and cut
to about QUOTE_LIMIT characters, without walking a huge list whole) and what is allowed.
"""
from __future__ import annotations

import math
import numbers
from typing import Any, Mapping

import numpy as np

from .errors import QUOTE_LIMIT, SceneError, quote

__all__ = ["validate", "show", "finite_number"]


def _scalar(v: Any) -> Any:
    """A numpy 0-d array as the scalar it holds (np.array(1.5) is 1.5, as np.float64(1.5)
    is); anything else unchanged."""
    return v[()] if isinstance(v, np.ndarray) and v.ndim == 0 else v


def finite_number(v: Any) -> float | None:
    """``v`` as a finite double if it is a Python or numpy number (0-d arrays included, never
    a bool) that one can hold, else None: for checks outside the schema (the public body
    class, the tessellation) that must take and refuse what the schema does."""
    v = _scalar(v)
    return _to_float(v) if _is_number(v) else None


def _is_number(v: Any) -> bool:
    """Python and numpy numbers (np.float32, np.int64, ...), never a bool."""
    return isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_))


def _to_float(v: Any) -> float | None:
    """float(v), or None where it is not a finite double (10**400, nan, inf)."""
    try:
        x = float(v)
    except (OverflowError, ValueError, TypeError):
        return None
    return x if math.isfinite(x) else None


def _refuse(key, value: Any) -> SceneError:
    return SceneError(f"{key.name} = {show(value)}: must be {key.allowed()}")


def show(value: Any, limit: int = QUOTE_LIMIT) -> str:
    """The value as TOML would write it, on one line and cut to about ``limit`` characters
    (a million-element list is not echoed whole, nor walked whole to be shown)."""
    parts: list[str] = []
    budget = [limit + 1]

    def put(text: str) -> None:
        parts.append(text)
        budget[0] -= len(text)

    def walk(v: Any) -> None:
        if budget[0] <= 0:
            return
        v = _scalar(v)
        if isinstance(v, (str, np.str_)):
            put(quote(v, limit=max(8, budget[0] - 2)))
        elif isinstance(v, (bool, np.bool_)):
            put("true" if v else "false")
        elif isinstance(v, (list, tuple, np.ndarray)):
            put("[")
            for i, item in enumerate(v):
                if i:
                    put(", ")
                if budget[0] <= 0:
                    put(f"… ({len(v):,} elements)")
                    break
                walk(item)
            put("]")
        elif isinstance(v, numbers.Integral):
            digits = int(v).bit_length() * 0.30103
            put(str(int(v)) if digits < limit else f"(an integer of about {int(digits) + 1:,} digits)")
        elif isinstance(v, numbers.Real):
            put(repr(float(v)))
        elif isinstance(v, Mapping):
            put("{…}")
        else:
            put(quote(repr(v), limit=limit, marks=""))

    walk(value)
    return "".join(parts)


def _is_row(row: Any) -> bool:
    return isinstance(row, (list, tuple, np.ndarray)) and len(row) == 4 \
        and all(_is_number(v) and _to_float(v) is not None for v in row)


def _raise(error: Exception):
    raise error


class _Row:
    """The schema of one row of a "planes" value (a plane of 4 finite numbers)."""

    name, kind, bound = "body.planes[i]", "plane", None

    @staticmethod
    def allowed() -> str:
        return "a list of 4 finite numbers"


_PLANE_ROW = _Row()


def _in_range(key, x: float, shown: Any) -> None:
    bad = ((key.lo is not None and (x < key.lo or (key.lo_open and x == key.lo)))
           or (key.hi is not None and (x > key.hi or (key.hi_open and x == key.hi))))
    if bad:
        raise _refuse(key, shown)


def validate(key, value: Any) -> Any:
    """The value in canonical form (Python floats, ints, tuples), or SceneError. numpy
    scalars, 0-d arrays and 1-D arrays are taken wherever numbers and lists are."""
    value = _scalar(value)
    if key.kind == "float":
        x = _to_float(value) if _is_number(value) else None
        if x is None:
            raise _refuse(key, value)
        _in_range(key, x, value)
        return x
    if key.kind == "int":
        if not isinstance(value, numbers.Integral) or isinstance(value, (bool, np.bool_)):
            raise _refuse(key, value)
        _in_range(key, int(value), value)
        return int(value)
    if key.kind == "bool":
        if not isinstance(value, (bool, np.bool_)):
            raise _refuse(key, value)
        return bool(value)
    if key.kind == "enum":
        if not isinstance(value, str) or value not in key.choices:
            raise _refuse(key, value)
        return str(value)
    if key.kind == "path":
        if not isinstance(value, str) or not value or "\0" in value:
            raise _refuse(key, value)
        return str(value)
    if key.kind == "planes":
        # A list of planes, each checked as a "plane" value; at most key.hi of them.
        if not isinstance(value, (list, tuple)) or len(value) > key.hi:
            raise _refuse(key, value)
        return tuple(validate(_PLANE_ROW, row) if _is_row(row) else _raise(_refuse(key, value)) for row in value)
    n = 4 if key.kind == "plane" else 3
    is_list = isinstance(value, (list, tuple)) or (isinstance(value, np.ndarray) and value.ndim == 1)
    if not is_list or len(value) != n:
        raise _refuse(key, value)
    xs = []
    for v in value:
        x = finite_number(v)
        if x is None or (key.kind == "rgb" and not 0.0 <= x <= 1.0) or (key.kind == "rgb_hdr" and x < 0.0) \
                or (key.bound is not None and abs(x) > key.bound):
            raise _refuse(key, value)
        xs.append(x)
    return tuple(xs)
