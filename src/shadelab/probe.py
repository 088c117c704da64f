"""The pixel probe: every float buffer's value at one pixel, the reflection vector, the
angles and the formula of each term, as one record (the CLI's ``probe``, the viewer's
probe dock), made by ``probe_pixel``, the one probe both call: one render_frame of the
frame with its float buffers, then only reads of what that made."""
from __future__ import annotations

import math

import numpy as np

from .errors import SceneError, quote
from .pipeline.buffers import BUFFER_KEYS, TERM_KEYS, has_terms, vertex_values
from .pipeline.frame import GOURAUD, INTERPOLATIONS
from .shading.formulas import formulas

__all__ = ["probe_pixel", "probe_record", "record_rows", "parse_pixel", "format_record", "format_value", "ANGLES",
           "DERIVED"]

# Angle name -> the printed dot product it is the arccosine of (degrees in the record), so
# that the angles agree with the table's numbers in every interpolation (under Gouraud the
# dot products are interpolated, and are not those of the renormalised vectors). theta_d is
# the "difference angle" of Rusinkiewicz (1998) and Burley (2012): between l and h, whose
# cosine l.h equals v.h (h bisects l and v).
ANGLES = {"theta_l": "n_dot_l", "theta_v": "n_dot_v", "theta_h": "n_dot_h", "theta_d": "v_dot_h"}
# The probe's own derived values, written as they are computed.
DERIVED = {"R": "R = 2 (n.l) normal - L", **{k: f"{k} = acos({v.replace('_dot_', '.')})" for k, v in ANGLES.items()}}
# What each interpolation's numbers are (the record's "values" row).
VALUES = {
    "flat": "flat: every term is its polygon's, lit at the centroid with the plane's normal (as drawn)",
    "gouraud": "gouraud: every value is its triangle's three vertex values (\"vertices\", each lit by the "
               "formulas) interpolated with the pixel's weights, x = w0 x0 + w1 x1 + w2 x2; L, V, H and normal "
               "renormalised after; colour is the vertices' tone-mapped colours interpolated (as drawn)",
    "phong": "phong: every term lit at this pixel's interpolated, renormalised normal and its point (float32, "
             "as drawn)",
}
GOURAUD_COLOUR = ("colour = w0 c0 + w1 c1 + w2 c2, vertex i's c = the tone map of its ambient + diffuse + "
                  "specular (the lab's clamp: min(max(x, 0), 1))")
_VERTEX_KEYS = ("L", "V", "H", "n_dot_l", "n_dot_v", "n_dot_h", "v_dot_h", "D", "F", "G", "S", "ambient", "diffuse",
                "specular")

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
    """A buffer value as JSON: numbers, lists (every buffer is finite)."""
    if a.dtype == bool:
        return bool(a)
    if a.dtype.kind == "i":
        return int(a)
    if a.ndim:
        return [float(v) for v in a]
    return float(a)


def _no_terms(values: dict) -> dict:
    """D, F and G as None (JSON null): the model has none (its buffers hold 0 there, and
    the flag ``has_terms`` says so; 0 is a value D may take, so it is not printed)."""
    return values | {k: None for k in TERM_KEYS}


def _angle(cosine: float) -> float:
    return math.degrees(math.acos(min(1.0, max(-1.0, cosine))))


def probe_pixel(renderer, frame, x: int, y: int):
    """(record, FrameResult): the probe at pixel (x, y) of ``frame`` (Renderer.frame_for's),
    from one render_frame with the float buffers."""
    from .pipeline.renderer import FrameRequest

    result = renderer.render_frame(frame, FrameRequest(buffers=True))
    return probe_record(result, x, y), result


def probe_record(result, x: int, y: int) -> dict:
    """The probe at pixel (x, y) of a FrameResult with buffers: ``hit`` false (and nothing
    else) off the body; else what the values are ("values", by interpolation), every
    buffer value, R and the angles from the printed numbers (DERIVED), colour_8bit (the
    pixel of the colour image the buffers were read from), under Gouraud the three
    "vertices" the values interpolate, and the formulas of the frame's material."""
    buffers, frame = result.buffers, result.frame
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
    interpolation = INTERPOLATIONS[frame.settings.interpolation]
    record["values"] = VALUES[interpolation]
    record.update({k: _value(buffers[k][y, x]) for k in BUFFER_KEYS if k != "mask"})
    if not has_terms(buffers):
        record.update(_no_terms(record))
    n, l = (np.asarray(record[k], np.float64) for k in ("normal", "L"))
    record["R"] = [float(v) for v in 2.0 * record["n_dot_l"] * n - l]
    for name, cosine in ANGLES.items():
        record[name] = _angle(record[cosine])
    record["colour_8bit"] = [int(v) for v in result.colour_image[y, x]]
    if frame.settings.interpolation == GOURAUD:
        record["vertices"] = _vertices(result, record)
    if frame.material.model == "user":
        _note_not_finite(result, record)
    record["formulas"] = formulas(frame.material) | DERIVED
    if frame.settings.interpolation == GOURAUD:
        record["formulas"]["colour"] = GOURAUD_COLOUR
    return record


def _is_error_colour(colour) -> bool:
    """Whether a lit colour is exactly usermodel/compiled.py's ERROR_COLOUR (in float32 or
    float64), which the user model's lit kernel writes where, and only where, its S is not
    finite (a finite S is capped at 1e30 and adds the ambient and diffuse terms)."""
    from .usermodel.compiled import ERROR_COLOUR

    return any(all(float(c) == float(t(e)) for c, e in zip(colour, ERROR_COLOUR)) for t in (np.float32, np.float64))


def _note_not_finite(result, record: dict) -> None:
    """record["error"] where the model file's S is not finite at what lit this pixel: per
    pixel and flat, the pass's own lit output at the pixel or its face (the kernel's flag,
    carried as the exact error colour: nothing is interpolated); Gouraud, the shader's flag
    at the triangle's vertices whose colour reaches the pixel (weight > 0)."""
    frame = result.frame
    if frame.settings.interpolation == GOURAUD:
        drawn = result.drawn
        corners = frame.mesh.mesh.triangles[record["triangle"]]
        weights = np.asarray(record["weights"], np.float64)
        side = int(np.dot(weights @ drawn.n_world[corners], record["normal"]) < 0.0)
        n = drawn.n_world[corners]
        bad = frame.shader.not_finite_points(-n if side else n, drawn.p_world[corners]) & (weights > 0.0)
        if bad.any():
            which = ", ".join(str(int(v)) for v in corners[bad])
            record["error"] = (f"the model file's S is not finite (NaN or inf) at vertex {which} of this triangle: "
                               "Gouraud interpolates the error colour (magenta) from it, S = 0 in the buffers")
    elif _is_error_colour(record["colour"]):
        record["error"] = ("the model file's S is not finite (NaN or inf) here: drawn in the error colour "
                           "(magenta), S = 0 in the buffers")


def _vertices(result, record: dict) -> list[dict]:
    """Gouraud: the pixel's triangle's three vertices, each with its weight, its terms
    and its tone-mapped colour (buffers.vertex_values: what the buffers interpolate)."""
    frame, drawn = result.frame, result.drawn
    corners = frame.mesh.mesh.triangles[record["triangle"]]
    weights = np.asarray(record["weights"], np.float64)
    # Back faces are lit from behind: the buffer's normal is then the negated interpolation.
    side = int(np.dot(weights @ drawn.n_world[corners], record["normal"]) < 0.0)
    terms, colours = vertex_values(frame, drawn, corners, side)
    out = [{"vertex": int(v), "weight": float(w), **{k: _value(np.asarray(terms[k][i])) for k in _VERTEX_KEYS},
            "colour": [float(c) for c in colours[i]]} for i, (v, w) in enumerate(zip(corners, weights))]
    return out if has_terms(result.buffers) else [_no_terms(vertex) for vertex in out]


def format_value(value) -> str:
    """One record value as text: 6 significant digits, lists in brackets."""
    if isinstance(value, list):
        return "[" + ", ".join(f"{v:.6g}" if isinstance(v, float) else str(v) for v in value) + "]"
    if isinstance(value, float):
        return f"{value:.6g}"
    if value is None:
        return "none (the model has no such term)"
    return str(value).lower() if isinstance(value, bool) else str(value)


def record_rows(record: dict, with_formulas: bool = True) -> list[tuple[str, str]]:
    """The record as (name, text) rows: values, then each vertex quantity as one row of
    the three vertices' values ("vertices ..."), then the formulas."""
    rows = [(k, format_value(v)) for k, v in record.items() if k not in ("formulas", "vertices")]
    vertices = record.get("vertices", [])
    for key in (vertices[0] if vertices else {}):
        rows.append((f"vertices {key}", "; ".join(format_value(v[key]) for v in vertices)))
    if with_formulas:
        rows += [(f"formula {k}", v) for k, v in record.get("formulas", {}).items()]
    return rows


def format_record(record: dict) -> str:
    """The record as an aligned text table (the CLI's output without --json)."""
    rows = record_rows(record)
    width = max(len(k) for k, _ in rows)
    return "".join(f"{k:<{width}}  {v}\n" for k, v in rows)
