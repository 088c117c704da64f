"""The pixel probe: every float buffer's value at one pixel, the reflection vector, the
angles and the formula of each term, as one record (the CLI's ``probe``, the viewer's
probe dock). It only reads what Renderer.render_buffers and Renderer.render made."""
from __future__ import annotations

import math

import numpy as np

from .errors import SceneError, quote
from .pipeline.buffers import BUFFER_KEYS
from .shading.formulas import formulas

__all__ = ["probe_record", "parse_pixel", "format_record", "format_value", "ANGLES"]

# Angle name -> the two unit vectors it is between (degrees in the record). theta_d is the
# "difference angle" of Rusinkiewicz (1998) and Burley (2012): between l and h (= v and h).
ANGLES = {"theta_l": ("normal", "L"), "theta_v": ("normal", "V"), "theta_h": ("normal", "H"), "theta_d": ("L", "H")}


def parse_pixel(text: str, width: int, height: int) -> tuple[int, int]:
    """"X,Y" -> (x, y), X from the left and Y from the top, inside the frame, or SceneError."""
    allowed = f"must be X,Y with integers 0 <= X < {width} and 0 <= Y < {height}"
    parts = text.split(",")
    try:
        x, y = (int(p.strip()) for p in parts) if len(parts) == 2 else (None, None)
    except ValueError:
        x = y = None
    if x is None or not (0 <= x < width and 0 <= y < height):
        raise SceneError(f"--pixel = {quote(text)}: {allowed}")
    return x, y


def _value(a: np.ndarray):
    """A buffer value as JSON: numbers, lists; NaN (a term the model has not) as None."""
    if a.dtype == bool:
        return bool(a)
    if a.dtype.kind == "i":
        return int(a)
    if a.ndim:
        return [float(v) for v in a]
    v = float(a)
    return None if math.isnan(v) else v


def _angle(a, b) -> float:
    return math.degrees(math.acos(min(1.0, max(-1.0, float(np.dot(a, b))))))


def probe_record(buffers: dict, image: np.ndarray, material: dict, x: int, y: int) -> dict:
    """The probe at pixel (x, y): ``hit`` false (and nothing else) off the body; else every
    buffer value, R = 2(n.l)n - l, theta_l/v/h/d in degrees, colour_8bit (the image's
    pixel) and the formulas of the material's model."""
    height, width = buffers["mask"].shape
    if isinstance(x, bool) or isinstance(y, bool) or not (isinstance(x, (int, np.integer))
                                                          and isinstance(y, (int, np.integer))) \
            or not (0 <= x < width and 0 <= y < height):  # -1 would index from the far edge
        raise SceneError(f"pixel ({quote(repr(x), marks='')}, {quote(repr(y), marks='')}): must be integers with "
                         f"0 <= x < {width} and 0 <= y < {height}")
    x, y = int(x), int(y)
    record = {"pixel": [x, y], "hit": bool(buffers["mask"][y, x])}
    if not record["hit"]:
        return record
    record.update({k: _value(buffers[k][y, x]) for k in BUFFER_KEYS if k != "mask"})
    n = buffers["normal"][y, x].astype(np.float64)
    vec = {k: buffers[k][y, x].astype(np.float64) for k in ("normal", "L", "V", "H")}
    r = 2.0 * float(np.dot(n, vec["L"])) * n - vec["L"]
    record["R"] = [float(v) for v in r]
    for name, (a, b) in ANGLES.items():
        record[name] = _angle(vec[a], vec[b])
    record["colour_8bit"] = [int(v) for v in image[y, x]]
    record["formulas"] = formulas(material)
    return record


def format_value(value) -> str:
    """One record value as text: 6 significant digits, lists in brackets."""
    if isinstance(value, list):
        return "[" + ", ".join(f"{v:.6g}" if isinstance(v, float) else str(v) for v in value) + "]"
    if isinstance(value, float):
        return f"{value:.6g}"
    if value is None:
        return "none (the model has no such term)"
    return str(value).lower() if isinstance(value, bool) else str(value)


def format_record(record: dict) -> str:
    """The record as an aligned text table (the CLI's output without --json)."""
    rows = [(k, format_value(v)) for k, v in record.items() if k != "formulas"]
    rows += [(f"formula {k}", v) for k, v in record.get("formulas", {}).items()]
    width = max(len(k) for k, _ in rows)
    return "".join(f"{k:<{width}}  {v}\n" for k, v in rows)
