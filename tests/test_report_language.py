"""A Russian report's pictures speak Russian: the term views' legends (pipeline/legend.py,
lang="ru") and the lobe and albedo plots (report/figures.py). Fast: no report is written."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from shadelab.pipeline import legend as lg
from shadelab.pipeline.term_views import _SCALARS, Legend

CYRILLIC = re.compile("[а-яё]", re.I)
# Legend words that are formulas or symbols, the same in both languages.
SYMBOLS = {"N·L", "N·V", "N·H"}


def _dejavu(size: int):
    """matplotlib's DejaVu Sans, found here on its own (not through legend.py)."""
    import matplotlib
    from PIL import ImageFont

    return ImageFont.truetype(str(Path(matplotlib.get_data_path(), "fonts", "ttf", "DejaVuSans.ttf")), size)


def _title_band(lines: list[str], width: int, size: int, font) -> np.ndarray:
    """The top of a legend panel with ``lines`` written as a title, drawn here by Pillow."""
    from PIL import Image, ImageDraw

    panel = Image.new("RGB", (width, 4 + len(lines) * (size + 2)), (24, 24, 28))
    draw = ImageDraw.Draw(panel)
    for i, line in enumerate(lines):
        draw.text((5, 4 + i * (size + 2)), line, fill=(235, 235, 235), font=font)
    return np.asarray(panel)


def test_every_legend_has_russian_words():
    titles = [t for t, _, _ in _SCALARS.values()] + [u for _, u, _ in _SCALARS.values()]
    for text in titles:
        ru = lg.legend_words(text, "ru")
        assert ru in SYMBOLS or CYRILLIC.search(ru), (text, ru)
        assert lg.legend_words(text, "en") == text
    assert lg.legend_words("the lambert model has no D", "ru") == "в модели Ламберта нет D"
    assert lg.legend_words("12.5% of the body clips", "ru") == "12,5% тела > 1"
    with pytest.raises(KeyError):  # a view added without its Russian words is found out
        lg.legend_words("Q: a new term", "ru")


@pytest.mark.parametrize("english, russian", [
    ("D: microfacet distribution", ["D: распределение", "микрограней"]),
    ("F: Fresnel reflectance", ["F: коэффициент", "Френеля"]),
    ("G: shadowing-masking", ["G: затенение и", "маскирование"]),
])
def test_a_russian_legend_draws_the_russian_title(english, russian):
    """The panel's title rows are the Russian words as Pillow draws them in DejaVu Sans,
    and not the English."""
    legend = Legend(english, "fraction", 0.0, 1.0, "linear", "viridis")
    panel = lg.legend_image(legend, 150, 240, "ru")
    expected = _title_band(russian, 150, 11, _dejavu(11))
    assert (panel[:expected.shape[0]] == expected).all()
    english_band = lg.legend_image(legend, 150, 240, "en")[:expected.shape[0]]
    assert not (english_band == expected).all()


def test_the_default_language_is_english_and_unchanged():
    """English keeps Pillow's default font: the CLI's and the viewer's legends."""
    from PIL import ImageFont

    legend = Legend("F: Fresnel reflectance", "fraction", 0.0, 1.0, "linear", "viridis")
    band = _title_band(["F: Fresnel reflectance"], 150, 11, ImageFont.load_default(11))
    assert (lg.legend_image(legend, 150, 240)[:band.shape[0]] == band).all()
    with pytest.raises(ValueError):
        lg.legend_image(legend, 150, 240, "de")


def test_legends_are_the_same_bytes_run_to_run():
    legend = Legend("S: specular factor", "dimensionless", 1e-4, 3.5, "log", "viridis")
    a, b = lg.legend_image(legend, 150, 240, "ru"), lg.legend_image(legend, 150, 240, "ru")
    assert a.tobytes() == b.tobytes()
    image = np.zeros((150, 200, 3), np.uint8)
    x0, y0, w, h = lg.legend_box(150, 200)
    burned = lg.burn_legend(image, legend, "ru")
    assert (burned[y0:y0 + h, x0:x0 + w] == lg.legend_image(legend, w, h, "ru")).all()
    outside = np.ones(burned.shape[:2], bool)
    outside[y0:y0 + h, x0:x0 + w] = False
    assert (burned[outside] == 0).all()


def _figure_words(fig) -> list[str]:
    """Every visible text of a figure but the tick labels (numbers)."""
    from matplotlib.text import Text

    ticks = {id(t) for ax in fig.axes for t in ax.get_xticklabels() + ax.get_yticklabels()}
    return [t.get_text() for t in fig.findobj(Text) if t.get_text() and t.get_visible() and id(t) not in ticks]


@pytest.mark.parametrize("lang", ["en", "ru"])
def test_plots_are_in_the_reports_language(lang):
    from shadelab import Scene
    from shadelab.analysis import albedo, lobe, selection
    from shadelab.report.figures import albedo_figure, lobe_figure

    material = Scene.default().material()
    models = selection.parse_models("all", material.model)
    theta_v = lobe.theta_v_signed_grid()[::8]
    curves = lobe.lobe_curves(selection.lobe_materials(material, models), lobe.DEFAULT_THETA_L, theta_v)
    words = _figure_words(lobe_figure(lobe.DEFAULT_THETA_L, theta_v, curves, material, lang))
    grid = albedo.theta_v_grid()[::10]
    a_curves = albedo.albedo_curves(selection.albedo_materials(material, models), grid)
    words += _figure_words(albedo_figure(grid, a_curves, material, lang))
    # the axis letters alone ("L" for the light's direction, "S" on the S axis) are symbols
    prose = [w for w in words if len(w) > 2]
    assert len(prose) >= 12
    if lang == "ru":
        assert [w for w in prose if not CYRILLIC.search(w)] == []
    else:
        assert [w for w in prose if CYRILLIC.search(w)] == []
