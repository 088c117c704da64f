"""The legend of a term view drawn as pixels (Pillow): a colour bar from the view's own
colour map, its numeric range and units, and the title. ``shadelab render`` burns it into
the image (render.legend = true); the viewer shows the same picture beside the view.

The words are English unless a language is asked (``lang="ru"``: the report in Russian),
drawn then in matplotlib's DejaVu Sans, which has Cyrillic (Pillow's default font has not);
English keeps Pillow's default font, so the CLI's and the viewer's legends are unchanged."""
from __future__ import annotations

import math
import re
import textwrap
from pathlib import Path

import numpy as np

from .term_views import Legend

__all__ = ["legend_image", "burn_legend", "legend_box", "legend_words", "legend_font", "title_lines", "LEGEND_LANGS"]

LEGEND_LANGS = ("en", "ru")

_PANEL = (24, 24, 28)
_TEXT = (235, 235, 235)
_END_GAP = 0.1  # of the bar's length: the least room between two tick labels, a label's height at 120 px


# The legends' words in Russian, keyed by the English that term_views.py writes (the report's
# terminology: нормаль, вектор полупути, зеркальный множитель...).
_RU = {
    "depth: distance from the eye's plane": "глубина: расстояние от плоскости глаза",
    "N·L": "N·L", "N·V": "N·V", "N·H": "N·H",
    "D: microfacet distribution": "D: распределение микрограней",
    "F: Fresnel reflectance": "F: коэффициент Френеля",
    "G: shadowing-masking": "G: затенение и маскирование",
    "S: specular factor": "S: зеркальный множитель",
    "diffuse: kd·Id·max(0, N·L), luminance": "диффузная часть: kd·Id·max(0, N·L), яркость",
    "specular: ks·Is·S, luminance": "зеркальная часть: ks·Is·S, яркость",
    "normal: RGB = 0.5 + 0.5·N (world x, y, z)": "нормаль: RGB = 0,5 + 0,5·N (мировые x, y, z)",
    "clipped: how far 2^exposure x colour exceeds 1, per channel (R, G, B lit where it clamps)":
        "переполнение: на сколько 2^exposure x цвет больше 1 по каналам (R, G, B светятся при отсечении)",
    "polygons: index mod 20 (neighbours differ)": "многоугольники: номер mod 20 (соседние различаются)",
    # units
    "world units": "единицы сцены", "cosine": "косинус", "1/sr": "1/ср", "fraction": "доля",
    "dimensionless": "безразмерная", "linear RGB": "линейный RGB", "unit vector": "единичный вектор",
    "linear colour above 1": "цвет сверх 1", "index": "номер",
    ", log scale": ", лог. шкала",
}
_RU_MODELS = {"lambert": "Ламберта", "phong": "Фонга", "blinn_phong": "Блинна-Фонга", "cook_torrance": "Кука-Торренса"}
_NOTE_NO_TERM = re.compile(r"the (\w+) model has no (\w+)")
_NOTE_CLIPS = re.compile(r"([0-9.]+)% of the body clips")
_FONT = "DejaVuSans.ttf"  # matplotlib's own copy: Latin, Greek and Cyrillic


def legend_words(text: str, lang: str) -> str:
    """A legend's title, units or note in ``lang`` (the English as term_views.py wrote it)."""
    if lang == "en" or not text:
        return text
    if text in _RU:
        return _RU[text]
    m = _NOTE_NO_TERM.fullmatch(text)
    if m:
        return f"в модели {_RU_MODELS.get(m.group(1), m.group(1))} нет {m.group(2)}"
    m = _NOTE_CLIPS.fullmatch(text)
    if m:
        return f"{m.group(1).replace('.', ',')}% тела > 1"
    raise KeyError(f"legend text without a Russian wording: {text!r}")  # a new view: add it to _RU


def legend_font(size: int, lang: str):
    """The font the legend's words are drawn in: Pillow's default for English (as ever),
    DejaVu Sans for Russian."""
    from PIL import ImageFont

    if lang == "en":
        return ImageFont.load_default(size)
    import matplotlib

    return ImageFont.truetype(str(Path(matplotlib.get_data_path()) / "fonts" / "ttf" / _FONT), size)


def _tick_text(text: str, lang: str) -> str:
    return text.replace(".", ",") if lang == "ru" else text  # the decimal comma, as the report writes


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


def legend_image(legend: Legend, width: int = 150, height: int = 240, lang: str = "en") -> np.ndarray:
    """(height, width, 3) uint8: the legend on a dark panel, its words in ``lang``."""
    from PIL import Image, ImageDraw

    if lang not in LEGEND_LANGS:
        raise ValueError(f"legend language {lang!r}: allowed are {', '.join(LEGEND_LANGS)}")
    size = 11 if width >= 120 else 9
    font = legend_font(size, lang)
    panel = Image.new("RGB", (width, height), _PANEL)
    draw = ImageDraw.Draw(panel)
    y = 4
    for line in title_lines(legend, width, lang):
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
                draw.text((31, ty - size // 2 - 1), _tick_text(label, lang), fill=_TEXT, font=font)
        else:
            draw.text((31, bar_top), _tick_text(f"{legend.lo:g} … {legend.hi:g}", lang), fill=_TEXT, font=font)
    if legend.units:
        units = legend_words(legend.units, lang) + (legend_words(", log scale", lang) if legend.scale == "log" else "")
        draw.text((5, height - size - 6 - (size + 2 if legend.note else 0)), units, fill=_TEXT, font=font)
    if legend.note:
        draw.text((5, height - size - 4), legend_words(legend.note, lang), fill=_TEXT, font=font)
    return np.asarray(panel)


def title_lines(legend: Legend, width: int, lang: str = "en") -> list[str]:
    """The title's lines as the panel of ``width`` pixels draws them (at most four)."""
    size = 11 if width >= 120 else 9
    em = 0.55 if lang == "en" else 0.62  # DejaVu Sans is wider than Pillow's default font
    return textwrap.wrap(legend_words(legend.title, lang), max(8, int(width // (size * em))))[:4]


def legend_box(image_height: int, image_width: int) -> tuple[int, int, int, int]:
    """(x0, y0, width, height) of the legend burnt into an image of that size: over its
    right edge (inset 8 pixels), scaled down for small images."""
    h, w = image_height, image_width
    width, height = min(170, max(60, w // 4)), min(260, max(60, h - 16))
    if w < width + 16 or h < height + 16:
        width, height = max(1, min(width, w - 2)), max(1, min(height, h - 2))
    return w - width - min(8, w - width), min(8, h - height), width, height


def burn_legend(image: np.ndarray, legend: Legend, lang: str = "en") -> np.ndarray:
    """A copy of ``image`` with the legend (its words in ``lang``) drawn over its right edge
    (legend_box)."""
    x0, y0, width, height = legend_box(*image.shape[:2])
    out = image.copy()
    out[y0:y0 + height, x0:x0 + width] = legend_image(legend, width, height, lang)
    return out
