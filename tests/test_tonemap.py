"""Tone mapping: each operator against its published formula, and whole frames against the
clamped frame mapped here."""
import json
import math

import numpy as np
import pytest
from hypothesis import given, strategies as st

from shadelab import Scene
from shadelab.pipeline.frame_record import frame_record
from shadelab.pipeline.tonemap import TONEMAPS, tone_map


def tone(op: str, exposure: float = 0.0) -> np.ndarray:
    return np.array([float(TONEMAPS.index(op)), 2.0 ** exposure])


@pytest.mark.parametrize("op, exposure, x, expected", [
    ("clamp", 0, 0.3, 0.3), ("clamp", 0, 1.7, 1.0), ("clamp", 1, 0.3, 0.6), ("clamp", -2, 2.0, 0.5),
    # Reinhard et al. 2002, eq. 3: L / (1 + L).
    ("reinhard", 0, 1.0, 0.5), ("reinhard", 0, 3.0, 0.75), ("reinhard", 0, 0.25, 0.2),
    ("reinhard", 1, 1.0, 2 / 3), ("reinhard", -1, 1.0, 1 / 3), ("reinhard", 0, math.inf, 1.0),
    # Narkowicz 2016: x (2.51 x + 0.03) / (x (2.43 x + 0.59) + 0.14), saturated.
    ("aces", 0, 1.0, 2.54 / 3.16), ("aces", 0, 0.5, 0.6425 / 1.0425), ("aces", 0, 0.1, 0.0281 / 0.2233),
    ("aces", 1, 0.5, 2.54 / 3.16), ("aces", 0, 8.0, 1.0), ("aces", 0, 1e300, 1.0), ("aces", 0, math.inf, 1.0),
    ("clamp", 0, 0.0, 0.0), ("reinhard", 0, 0.0, 0.0), ("aces", 0, 0.0, 0.0),
])
def test_each_tone_map_is_its_formula(op, exposure, x, expected):
    assert tone_map(x, *tone(op, exposure)) == pytest.approx(expected, rel=1e-12, abs=1e-15)


@given(st.sampled_from(TONEMAPS), st.floats(-16, 16), st.floats(0, 1e300), st.floats(0, 1e300))
def test_tone_maps_are_monotone_and_in_range(op, exposure, x, y):
    t = tone(op, exposure)
    a, b = tone_map(min(x, y), *t), tone_map(max(x, y), *t)
    assert 0.0 <= a <= b <= 1.0


def small(**changes):
    return Scene.default().updated({"render.width": 96, "render.height": 72, **changes})


def _reference(lin: np.ndarray, op: str, exposure: float, srgb: bool) -> np.ndarray:
    """The map, written out here, of linear values ``lin`` in [0, 1]; then sRGB if asked."""
    x = lin * 2.0 ** exposure
    if op == "reinhard":
        y = x / (1 + x)
    else:
        y = np.clip(x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14), 0, 1)
    if srgb:
        y = np.where(y <= 0.0031308, 12.92 * y, 1.055 * y ** (1 / 2.4) - 0.055)
    return y * 255


@pytest.mark.parametrize("op, exposure, srgb", [("reinhard", 0.0, False), ("aces", 0.0, False),
                                                ("reinhard", 1.0, True), ("aces", -1.0, True)])
@pytest.mark.parametrize("shading", ["phong", "flat"])
def test_frames_are_the_clamped_frame_tone_mapped(renderer, op, exposure, srgb, shading):
    """A dim light keeps every lit value below 1, so the clamped frame holds the linear colour
    to half a level; the tone-mapped frame is that colour mapped here (all maps are
    monotone: the interval of the half level, mapped, plus half a level of rounding).
    Gouraud is left out: it maps the vertex colours, then interpolates."""
    dim = {"light.ambient": [0.2, 0.2, 0.2], "light.diffuse": [0.5, 0.5, 0.5], "light.specular": [0.3, 0.3, 0.3],
           "render.shading": shading}
    lin = renderer.render(small(**dim)).astype(float)
    body = renderer.framebuffer.vis_tri >= 0
    assert lin[body].max() < 250 and body.sum() > 500  # nothing clipped
    out = renderer.render(small(**dim, **{"render.tonemap": op, "render.exposure": exposure, "render.srgb": srgb}))
    out = out[body].astype(float)
    lo = _reference(np.maximum(lin[body] - 0.5, 0) / 255, op, exposure, srgb) - 0.5 - 1e-6
    hi = _reference((lin[body] + 0.5) / 255, op, exposure, srgb) + 0.5 + 1e-6
    assert ((lo <= out) & (out <= hi)).all()
    # ... and not the clamped frame itself.
    assert np.abs(out - lin[body]).max() > 5


def test_a_bright_highlight_keeps_its_hue(renderer):
    """Gold, over-exposed by three stops: clamped, the highlight goes white (every channel 255);
    tone-mapped, red stays above green above blue wherever the body is lit."""
    base = {"render.exposure": 3.0, "material.model": "blinn_phong"}
    clamped = renderer.render(small(**base)).astype(int)
    body = renderer.framebuffer.vis_tri >= 0
    assert ((clamped == 255).all(axis=2) & body).sum() > 20
    for op in ("reinhard", "aces"):
        img = renderer.render(small(**base, **{"render.tonemap": op})).astype(int)
        lit = body & (img.sum(axis=2) > 60)
        ordered = (img[..., 0] > img[..., 1]) & (img[..., 1] > img[..., 2])
        assert lit.sum() > 500 and ordered[lit].mean() > 0.98, op


def test_frame_record_carries_the_tone_map(renderer):
    scene = small(**{"render.tonemap": "aces", "render.exposure": -1.5})
    renderer.render(scene)
    record = json.loads(json.dumps(frame_record(renderer.frame)))
    assert record["render"]["tonemap"] == "aces" and record["render"]["exposure"] == -1.5
