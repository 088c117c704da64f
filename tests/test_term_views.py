"""False-colour term views: each view checked against the buffers it maps, with the colour
map's own table (matplotlib) as the reference."""
import numpy as np
import pytest
from matplotlib import colormaps

from shadelab import Scene
from shadelab.pipeline.legend import burn_legend, legend_image

SMALL = {"render.width": 96, "render.height": 72, "tessellation.segments": 24, "object.scale": 1.6}
VIRIDIS = colormaps["viridis"](np.linspace(0, 1, 256))[:, :3] * 255


def view(renderer, show, **more):
    scene = Scene.default().updated(SMALL | {"render.show": show} | more)
    image, legend = renderer.render(scene), renderer.legend
    return image, renderer.render_buffers(scene.updated({"render.show": "colour"})), legend


def viridis_position(pixels):
    """Index in viridis (0..255) nearest each RGB pixel, and its distance (8-bit levels)."""
    d = np.linalg.norm(pixels[:, None, :].astype(float) - VIRIDIS[None], axis=2)
    return d.argmin(axis=1), d.min(axis=1)


def test_normal_view_is_half_plus_half_n(renderer):
    image, b, legend = view(renderer, "normal")
    m = b["mask"]
    want = np.clip((0.5 + 0.5 * b["normal"][m].astype(float)) * 255 + 0.5, 0, 255).astype(np.uint8)
    assert np.abs(image[m].astype(int) - want).max() <= 1
    bg = (np.array(Scene.default()["render.background"]) * 255 + 0.5).astype(int)
    assert np.abs(image[~m].astype(int) - bg).max() <= 1 and legend.title.startswith("normal")


@pytest.mark.parametrize("show, key, log", [("n_dot_l", "n_dot_l", False), ("D", "D", True), ("S", "S", True),
                                            ("G", "G", False), ("depth", "depth", False)])
def test_scalar_views_follow_viridis_in_the_order_of_the_values(renderer, show, key, log):
    image, b, legend = view(renderer, show)
    m = b["mask"]
    index, distance = viridis_position(image[m])
    assert distance.max() < 1.5  # every body pixel is a viridis colour
    values = b[key][m].astype(float)
    lo, hi = legend.lo, legend.hi
    assert legend.scale == ("log" if log else "linear") and legend.units
    t = (np.log10(np.clip(values, lo, hi)) - np.log10(lo)) / (np.log10(hi) - np.log10(lo)) if log \
        else (np.clip(values, lo, hi) - lo) / (hi - lo)
    assert np.abs(index - t * 255).max() <= 1.5  # the pixel's place in the map is the value's place in the range
    if key == "n_dot_l":
        assert (lo, hi) == (-1.0, 1.0)
    if log:
        assert hi == pytest.approx(values.max(), rel=1e-6) and lo >= hi * 1e-6


def test_log_scale_can_be_switched_to_linear(renderer):
    _, _, legend = view(renderer, "D", **{"render.show_scale": "linear"})
    assert legend.scale == "linear" and legend.lo == 0.0


def test_clipped_marks_exactly_the_channels_over_one(renderer):
    image, b, legend = view(renderer, "clipped", **{"light.specular": [3.0, 3.0, 3.0]})
    m = b["mask"]
    over = b["colour"][m] > 1.0
    assert over.any() and (~over).any()
    lit = image[m] >= 64  # a clipping channel is drawn at 0.25 or more; the rest at most 0.25 * luminance
    clipping_pixels = over.any(axis=1)
    assert np.array_equal(lit[clipping_pixels], over[clipping_pixels])
    assert (image[m][~clipping_pixels] <= 64).all()
    excess = (b["colour"][m] - 1.0).max()
    assert legend.hi == pytest.approx(excess, rel=1e-6)
    brightest = np.unravel_index(np.argmax(b["colour"][m] - 1.0), over.shape)
    assert image[m][brightest] == 255  # the largest excess is full intensity


def test_polygons_each_in_its_own_colour(renderer):
    image, b, _ = view(renderer, "polygons")
    m = b["mask"]
    colour_of = {}
    for p, rgb in zip(b["polygon"][m], map(tuple, image[m])):
        colour_of.setdefault(p, set()).add(rgb)
    assert all(len(c) == 1 for c in colour_of.values())  # one colour per polygon
    # neighbours (polygons sharing a pixel edge) differ
    pairs = set()
    for a, c in ((b["polygon"][:, :-1], b["polygon"][:, 1:]), (b["polygon"][:-1], b["polygon"][1:])):
        both = (a >= 0) & (c >= 0) & (a != c)
        pairs |= set(zip(a[both], c[both]))
    assert pairs and all(colour_of[p] != colour_of[q] for p, q in pairs)


def test_a_model_without_the_term_says_so(renderer):
    _, _, legend = view(renderer, "F", **{"material.model": "phong"})
    assert "no F" in legend.note


def test_burned_legend_changes_only_its_panel(renderer):
    image, _, legend = view(renderer, "D")
    burned = burn_legend(image, legend)
    changed = (burned != image).any(axis=2)
    ys, xs = np.nonzero(changed)
    h, w = changed.shape
    # one panel, at the top right, at most a quarter of the width (60 pixels for small images)
    assert changed.any() and xs.max() >= w - 9 and ys.min() <= 8
    assert xs.max() - xs.min() + 1 <= max(60, w // 4) and ys.max() - ys.min() + 1 <= max(60, h - 16)
    panel = legend_image(legend, 150, 240)
    assert panel.shape == (240, 150, 3)
    # the bar holds the map's top colour at its top and bottom colour at its bottom
    column = panel[:, 12].astype(float)
    assert np.linalg.norm(column - VIRIDIS[-1], axis=1).min() < 2
    assert np.linalg.norm(column - VIRIDIS[0], axis=1).min() < 2


def test_a_term_the_model_has_not_is_refused_by_the_flag_not_by_its_zeros(renderer):
    """D under Phong: the buffer holds 0 (finite), has_terms is false, and the view says
    "no D" in the flat grey rather than mapping the zeros as if they were D's values."""
    from shadelab.pipeline.term_views import term_view

    image, b, legend = view(renderer, "D", **{"material.model": "phong"})
    assert not b["has_terms"] and np.isfinite(b["D"]).all() and (b["D"] == 0).all()
    assert legend.note == "the phong model has no D" and legend.colour_map is None
    grey = round(0.35 * 255)
    assert (image[b["mask"]] == grey).all()  # the no-term grey on the whole body
    # The flag decides: Cook-Torrance's buffers with D set to 0 are still a D view (a bar)
    # and the same zeros with has_terms false are not.
    _, ct, _ = view(renderer, "D")
    zeros = dict(ct, D=np.zeros_like(ct["D"]))
    _, as_value = term_view(zeros, "D", "linear", (0.0, 0.0, 0.0), "cook_torrance")
    assert as_value.note == "" and as_value.colour_map == "viridis"
    _, flagged = term_view(dict(zeros, has_terms=np.array(False)), "D", "linear", (0.0, 0.0, 0.0), "cook_torrance")
    assert flagged.note == "the cook_torrance model has no D"
    # An .npz written before the flag (NaN D, F, G, no has_terms) still reads as "no D".
    old = {k: v for k, v in b.items() if k != "has_terms"} | {k: np.full_like(b[k], np.nan) for k in ("D", "F", "G")}
    out, old_legend = term_view(old, "D", "auto", (0.0, 0.0, 0.0), "phong")
    assert old_legend.note == "the phong model has no D" and np.isfinite(out).all()
