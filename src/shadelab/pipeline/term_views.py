"""False-colour term views (``render.show``): a float buffer mapped to colours, with the
legend that explains them. Scalars use matplotlib's perceptually uniform viridis; D and S
on a log scale by default (``render.show_scale``); normals as 0.5 + 0.5 N.

Everything is mapped from Renderer.render_buffers, so a view shows exactly the numbers the
probe reports and the colour image was made of."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..scene import SCHEMA
from .buffers import TERM_KEYS, has_terms

__all__ = ["SHOWS", "SCALES", "Legend", "term_view"]

SHOWS = SCHEMA["render.show"].choices  # "colour" first: the image itself
SCALES = SCHEMA["render.show_scale"].choices
COLOUR_MAP = "viridis"
_LOG_SPAN = 1e6  # a log view covers at most six decades below its maximum
_NO_TERM_GREY = 0.35
_LUMA = np.array([0.2126, 0.7152, 0.0722])  # Rec. 709 luminance of linear RGB

# View -> (title, units, fixed range or None for the data's own).
_SCALARS = {
    "depth": ("depth: distance from the eye's plane", "world units", None),
    "n_dot_l": ("N·L", "cosine", (-1.0, 1.0)),
    "n_dot_v": ("N·V", "cosine", (-1.0, 1.0)),
    "n_dot_h": ("N·H", "cosine", (-1.0, 1.0)),
    "D": ("D: microfacet distribution", "1/sr", None),
    "F": ("F: Fresnel reflectance", "fraction", (0.0, 1.0)),
    "G": ("G: shadowing-masking", "fraction", (0.0, 1.0)),
    "S": ("S: specular factor", "dimensionless", None),
    "diffuse": ("diffuse: kd·Id·max(0, N·L), luminance", "linear RGB", None),
    "specular": ("specular: ks·Is·S, luminance", "linear RGB", None),
}


@dataclass(frozen=True)
class Legend:
    """What a view's colours mean. ``colour_map`` None: no bar (the colour image);
    ``swatches``: discrete colours instead of a bar (polygons, normal axes)."""

    title: str
    units: str = ""
    lo: float = 0.0
    hi: float = 1.0
    scale: str = "linear"
    colour_map: str | None = None
    note: str = ""
    swatches: tuple = ()


def _lut(name: str) -> np.ndarray:
    from matplotlib import colormaps

    return colormaps[name](np.linspace(0.0, 1.0, 256))[:, :3]


def _scalar_view(values, mask, title, units, fixed, scale):
    body = values[mask].astype(np.float64)
    # The range from the finite values only (the buffers are finite; a caller's array may
    # not be): a NaN or an infinity must not make the whole view NaN; those pixels take the ends.
    finite = body[np.isfinite(body)]
    body = np.nan_to_num(body, nan=0.0)  # +inf -> the largest double: the top of the bar
    if scale == "log":
        positive = finite[finite > 0.0]
        hi = float(positive.max()) if positive.size else 1.0
        lo = max(float(positive.min()) if positive.size else hi / _LOG_SPAN, hi / _LOG_SPAN)
        if not lo > 0.0:  # hi a subnormal: hi / 1e6 is 0
            lo = hi
        decades = math.log10(hi) - math.log10(lo)
        t = (np.log10(np.clip(body, lo, hi)) - math.log10(lo)) / decades if decades > 0.0 \
            else np.ones_like(body)
    else:
        if fixed:
            lo, hi = fixed
        else:
            lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
            if units != "world units":
                lo = min(lo, 0.0)
        span = hi - lo
        # Halved first where hi - lo overflows (values of both signs near the double's range).
        t = (np.clip(body, lo, hi) - lo) / span if 0.0 < span < math.inf else \
            ((np.clip(body, lo, hi) * 0.5 - lo * 0.5) / (hi * 0.5 - lo * 0.5) if span > 0.0 else np.zeros_like(body))
    index = np.clip(np.rint(np.clip(t, 0.0, 1.0) * 255.0), 0, 255).astype(np.int64)
    return _lut(COLOUR_MAP)[index], Legend(title, units, lo, hi, scale, COLOUR_MAP)


def _clipped(colour, mask, gain):
    """Channels over 1 lit by how far over (black: at most 1; the body's luminance dimmed
    underneath so its shape still shows); a channel never goes below 0 (every term >= 0).
    ``colour`` is scaled by the exposure's gain first: what the tone map receives."""
    c = np.nan_to_num(colour[mask].astype(np.float64) * gain, nan=0.0, posinf=1e300)  # inf: far over 1
    excess = np.maximum(c - 1.0, 0.0)
    top = float(excess.max()) if excess.size else 0.0
    rgb = np.where(excess > 0.0, 0.25 + 0.75 * (excess / top if top > 0.0 else 0.0), 0.0)
    dim = 0.25 * np.clip(c @ _LUMA, 0.0, 1.0)[:, None]
    rgb = np.where((excess > 0.0).any(axis=1)[:, None], rgb, dim)
    legend = Legend("clipped: how far 2^exposure x colour exceeds 1, per channel (R, G, B lit where it clamps)",
                    "linear colour above 1",
                    0.0, top,
                    "linear", "gray", note=f"{(excess > 0).any(axis=1).mean() if excess.size else 0.0:.1%} of the body clips")
    return rgb, legend


def _polygons(polygon, mask):
    """Each polygon its own colour: tab20 stepped by 7 so neighbouring indices differ."""
    lut = _lut_discrete()
    index = polygon[mask].astype(np.int64)
    legend = Legend("polygons: index mod 20 (neighbours differ)", "index", 0, int(index.max()) if index.size else 0,
                    swatches=tuple(tuple(c) for c in lut))
    return lut[(index * 7) % 20], legend


def _lut_discrete():
    from matplotlib import colormaps

    return np.asarray(colormaps["tab20"].colors)[:, :3]


def term_view(buffers: dict, show: str, scale: str, background, model: str,
              gain: float = 1.0) -> tuple[np.ndarray, Legend]:
    """(H, W, 3) display colours in [0, 1] of the view ``show`` (not "colour"), and its
    legend. Off the body: the background. gain: the exposure's 2^exposure (for "clipped")."""
    mask = buffers["mask"]
    out = np.empty(mask.shape + (3,))
    out[:] = background
    if show == "normal":
        out[mask] = 0.5 + 0.5 * buffers["normal"][mask]
        legend = Legend("normal: RGB = 0.5 + 0.5·N (world x, y, z)", "unit vector", -1.0, 1.0,
                        swatches=((1, 0.5, 0.5), (0.5, 1, 0.5), (0.5, 0.5, 1)))
    elif show == "clipped":
        out[mask], legend = _clipped(buffers["colour"], mask, gain)
    elif show == "polygons":
        out[mask], legend = _polygons(buffers["polygon"], mask)
    else:
        title, units, fixed = _SCALARS[show]
        values = buffers[show]
        if values.ndim == 3:  # diffuse, specular: their luminance
            values = values @ _LUMA.astype(np.float32)
        if show in TERM_KEYS and not has_terms(buffers):  # the flag: 0 there is no value
            out[mask] = _NO_TERM_GREY
            return out, Legend(title, note=f"the {model} model has no {show}")
        chosen = scale if scale != "auto" else ("log" if show in ("D", "S") else "linear")
        out[mask], legend = _scalar_view(values, mask, title, units, fixed, chosen)
    return out, legend
