"""The legend of a term view drawn as pixels (Pillow): a colour bar from the view's own
colour map, its numeric range and units, and the title. ``shadelab render`` burns it into
the image (render.legend = true); the viewer shows the same picture beside the view."""
from __future__ import annotations

import math
import textwrap

import numpy as np

from .term_views import Legend

__all__ = ["legend_image", "burn_legend"]

_PANEL = (24, 24, 28)
_TEXT = (235, 235, 235)
_END_GAP = 0.1  # of the bar's length: the least room between two tick labels, a label's height at 120 px


def _ticks(legend: Legend) -> list[tuple[float, str]]:
    """(position in [0, 1] from the bottom, label) along the bar."""
    lo, hi = legend.lo, legend.hi
    if legend.scale == "log" and lo > 0.0 and hi > lo:
        a, b = math.log10(lo), math.log10(hi)
        decades = [d for d in range(math.ceil(a), math.floor(b) + 1)]
        step = max(1, len(decades) // 5)
        picked = {(d - a) / max(b - a, 1e-12): f"1e{d}" for d in decades[::step]}
        # A decade this close to an end would print over that end's own label ("1e0" on "1.65").
        picked = {t: text for t, text in picked.items() if _END_GAP <= t <= 1.0 - _END_GAP}
        picked[0.0], picked[1.0] = f"{lo:.3g}", f"{hi:.3g}"
        return sorted(picked.items())
    return [(t, f"{lo + t * (hi - lo):.3g}") for t in (0.0, 0.25, 0.5, 0.75, 1.0)]


def legend_image(legend: Legend, width: int = 150, height: int = 240) -> np.ndarray:
    """(height, width, 3) uint8: the legend on a dark panel."""
    from PIL import Image, ImageDraw, ImageFont

    size = 11 if width >= 120 else 9
    font = ImageFont.load_default(size)
    panel = Image.new("RGB", (width, height), _PANEL)
    draw = ImageDraw.Draw(panel)
    y = 4
    for line in textwrap.wrap(legend.title, max(8, int(width // (size * 0.55))))[:4]:
        draw.text((5, y), line, fill=_TEXT, font=font)
        y += size + 2
    bar_top, bar_bottom = y + 6, height - (2 * size + 14 if legend.note else size + 12)
    if legend.colour_map or legend.swatches:
        if legend.colour_map:
            from matplotlib import colormaps

            t = np.linspace(1.0, 0.0, max(bar_bottom - bar_top, 2))
            colours = (colormaps[legend.colour_map](t)[:, :3] * 255 + 0.5).astype(np.uint8)
        else:  # discrete swatches, stacked from the top
            sw = np.asarray(legend.swatches, float)
            rows = np.minimum(np.arange(max(bar_bottom - bar_top, 2)) * len(sw) // max(bar_bottom - bar_top, 2),
                              len(sw) - 1)
            colours = (sw[rows] * 255 + 0.5).astype(np.uint8)
        bar = np.repeat(colours[:, None, :], 16, axis=1)
        panel.paste(Image.fromarray(bar, "RGB"), (8, bar_top))
        if legend.colour_map:
            span = bar_bottom - bar_top - 1
            for t, label in _ticks(legend):
                ty = bar_bottom - 1 - int(round(t * span))
                draw.line([(24, ty), (28, ty)], fill=_TEXT)
                draw.text((31, ty - size // 2 - 1), label, fill=_TEXT, font=font)
        else:
            draw.text((31, bar_top), f"{legend.lo:g} … {legend.hi:g}", fill=_TEXT, font=font)
    if legend.units:
        draw.text((5, height - size - 6 - (size + 2 if legend.note else 0)), legend.units + (", log scale" if legend.scale == "log" else ""),
                  fill=_TEXT, font=font)
    if legend.note:
        draw.text((5, height - size - 4), legend.note, fill=_TEXT, font=font)
    return np.asarray(panel)


def burn_legend(image: np.ndarray, legend: Legend) -> np.ndarray:
    """A copy of ``image`` with the legend drawn over its right edge (inset 8 pixels),
    scaled down for small images."""
    h, w = image.shape[:2]
    width, height = min(170, max(60, w // 4)), min(260, max(60, h - 16))
    if w < width + 16 or h < height + 16:
        width, height = max(1, min(width, w - 2)), max(1, min(height, h - 2))
    out = image.copy()
    x0, y0 = w - width - min(8, w - width), min(8, h - height)
    out[y0:y0 + height, x0:x0 + width] = legend_image(legend, width, height)
    return out
