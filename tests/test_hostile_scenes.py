"""Issue 33, the scene side: valid scenes at the schema's limits draw finite numbers (or
the schema refuses them, saying why), term views and legends work at every size, a
degenerate body is refused by what is left of it, the library checks what the command
line checks, error lines stay short, and a later --set wins."""
import json
import math
import os
import warnings

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from inprocess import assert_clean, run_main
from shadelab import Renderer, Scene, SceneError, TruncatedEllipticCone
from shadelab.errors import LINE_LIMIT, quote
from shadelab.pipeline import FrameRequest
from shadelab.pipeline.buffers import BUFFER_KEYS
from shadelab.pipeline.legend import burn_legend, legend_image
from shadelab.pipeline.term_views import SHOWS, Legend, term_view
from shadelab.probe import probe_record
from shadelab.scene import COLOUR_MAX, LENGTH_MAX, LENGTH_MIN, MAX_SAMPLES, S_MAX, SCHEMA, WORLD_MAX

EXAMPLES = int(os.environ.get("SHADELAB_FUZZ_EXAMPLES", "40"))
FLOAT32_MAX = float(np.finfo(np.float32).max)
TERM_VIEWS = [s for s in SHOWS if s != "colour"]
_NO_TERM = ("D", "F", "G")  # 0, and has_terms false, where the model has no such term (docs/instruments.md)


def strict(data) -> str:
    return json.dumps(data, allow_nan=False)  # raises on NaN or an infinity


def quiet():
    """A context in which any warning is an error (a warning line is a broken promise)."""
    ctx = warnings.catch_warnings()
    ctx.__enter__()
    warnings.simplefilter("error")
    for hidden in (DeprecationWarning, PendingDeprecationWarning):
        warnings.simplefilter("ignore", hidden)
    return ctx


# 1. Every valid scene draws finite numbers, or the schema refuses it -------------------------
def test_the_derived_limits_are_what_float32_holds():
    from shadelab.shading.models import S_MAX as MODELS_S_MAX

    assert S_MAX == MODELS_S_MAX  # the scene's copy of the shading's cap
    # The largest world coordinate (a translation, plus the body's size) and the largest lit
    # colour (ambient + diffuse + the specular budget) are within float32's range.
    assert LENGTH_MAX + WORLD_MAX < FLOAT32_MAX / 1e6
    assert COLOUR_MAX + 2 * SCHEMA["light.ambient"].bound < FLOAT32_MAX


@pytest.mark.parametrize("changes, words", [
    ({"object.scale": 1e30, "body.a": 1e30, "body.b": 1e30, "body.height": 1e30, "body.plane": [0, 0, 1, -5e29]},
     ["object.scale x the body's largest size", "1e30 x 1e30 = 1e+60", "at most 1e30", "float32"]),
    ({"object.scale": 1e11, "body.a": 1e20, "body.b": 1e20, "body.height": 1e20, "body.plane": [0, 0, 1, -5e19]},
     ["= 1e+31", "at most 1e30"]),
    ({"light.specular": [1e30, 1e30, 1e30]}, ["light.specular x material.specular x S (up to 1e30)",
                                               "at most 1e38 fits", "float32"]),
    ({"light.specular": [0, 0, 1e9], "material.preset": "none", "material.specular": [1, 1, 1]},
     ["channel B", "1000000000 x 1 x 1e30"]),
])
def test_scenes_past_the_derived_limits_are_refused_saying_why(changes, words):
    with pytest.raises(SceneError) as caught:
        Scene.default().updated(changes)
    assert all(w in str(caught.value) for w in words), str(caught.value)
    sets = [a for k, v in changes.items() for a in ("--set", f"{k}={json.dumps(v)}")]
    r = run_main("scene", *sets)
    assert_clean(r)
    assert r.status == 2 and words[0] in r.err


def test_the_limits_themselves_are_allowed():
    Scene.default().updated({"object.scale": 1e30 / 2.0})  # the default body's largest size is 2
    Scene.default().updated({"light.specular": [1e38 / 1e30 / 0.5 * 0.999] * 3, "material.preset": "none"})
    with pytest.raises(SceneError):
        Scene.default().updated({"object.scale": 1e30 / 2.0 * 1.0001})


@st.composite
def scenes_at_the_limits(draw):
    """Valid scenes whose lengths, world size and light sit at or next to the schema's
    limits: the body's world size up to WORLD_MAX, the eye inside it or 1e30 away, the light
    at 1e30 or on the body, the specular budget spent to within a hair."""
    edge = st.sampled_from([LENGTH_MIN, 1e-20, 1.0, 1e20, LENGTH_MAX])
    a, b = draw(st.sampled_from([(1.0, 0.6), (1.0, 1.0), (0.5, 1.0)]))
    largest = 2.0
    world = 10.0 ** draw(st.floats(-29.0, math.log10(WORLD_MAX)))  # the body's world size
    body_scale = 10.0 ** draw(st.integers(-28, 28))
    object_scale = min(max(world / (largest * body_scale), LENGTH_MIN), LENGTH_MAX)
    body_scale = min(body_scale, WORLD_MAX / (largest * object_scale) * (1 - 1e-12))  # rounding: stay under
    ks = draw(st.sampled_from([1.0, 0.5, 1e-3]))
    specular = draw(st.sampled_from([0.0, 1.0, COLOUR_MAX / S_MAX / ks * (1 - 1e-6)]))
    vec = st.lists(st.one_of(edge, edge.map(lambda x: -x), st.just(0.0)), min_size=3, max_size=3)
    return {
        "body.a": a * body_scale, "body.b": b * body_scale, "body.height": largest * body_scale,
        "body.plane": [0.0, 0.3 / body_scale, 1.0 / body_scale, -1.2],
        "tessellation.segments": draw(st.integers(3, 24)),
        "object.scale": object_scale, "object.translation": draw(vec),
        "object.rotation": draw(st.lists(st.floats(-360, 360), min_size=3, max_size=3)),
        "camera.distance": draw(edge), "camera.projection": draw(st.sampled_from(["perspective", "orthographic"])),
        "light.position": draw(vec), "light.ambient": [draw(st.sampled_from([0.0, 1.0, 1e30]))] * 3,
        "light.diffuse": [draw(st.sampled_from([0.0, 1.0, 1e30]))] * 3, "light.specular": [specular] * 3,
        "material.preset": "none", "material.specular": [ks] * 3,
        # Two models only: every kernel key compiles on its first frame in a process (seconds
        # each); the text Cook-Torrance S is the unbounded one (capped at S_MAX), Lambert has none.
        "material.model": draw(st.sampled_from(["cook_torrance", "lambert"])),
        "material.roughness": draw(st.sampled_from([1e-9, 0.3, 1.0])),
        "render.shading": draw(st.sampled_from(["flat", "gouraud", "phong"])),
        "render.cull": draw(st.booleans()), "render.tonemap": draw(st.sampled_from(["clamp", "reinhard", "aces"])),
        "render.exposure": draw(st.sampled_from([-16.0, 0.0, 16.0])),
        "render.show": draw(st.sampled_from(SHOWS)), "render.legend": draw(st.booleans()),
        "render.width": draw(st.integers(1, 20)), "render.height": draw(st.integers(1, 16)),
    }


@pytest.mark.slow  # real processes or many frames: left out of `make test-fast`
@settings(max_examples=max(12, EXAMPLES // 3), deadline=None)
@given(scenes_at_the_limits())
def test_scenes_at_the_schemas_limits_draw_finite_numbers(renderer, fields):
    """The image, the frame record, every float buffer on the body (probe and .npz read
    them) and the probe's record: finite, strict JSON, and no warning on the way."""
    ctx = quiet()
    try:
        scene = Scene.default().updated(fields)
        image = renderer.render(scene)
        from shadelab.pipeline.frame_record import frame_record

        strict(frame_record(renderer.frame))
        result = renderer.render_frame(renderer.frame_for(scene), FrameRequest(buffers=True))
        buffers = result.buffers
    finally:
        ctx.__exit__(None, None, None)
    assert image.shape == (fields["render.height"], fields["render.width"], 3)
    mask = buffers["mask"]
    for key in BUFFER_KEYS[3:]:
        assert np.isfinite(buffers[key]).all(), key
    assert bool(buffers["has_terms"]) == (fields["material.model"] == "cook_torrance")
    for y, x in zip(*np.nonzero(mask)):
        strict(probe_record(result, int(x), int(y)))
        break


def test_the_issues_scene_probe_and_npz_are_clean(tmp_path):
    """The issue's example, at the new limit: lengths to 1e30, the eye inside the body
    (world coordinates 1e30), back faces drawn; probe --json and -o frame.npz."""
    sets = ["--set", "body.a=1e30", "--set", "body.b=1e30", "--set", "body.height=1e30", "--set",
            "body.plane=[0, 0, 1, -5e29]", "--set", "camera.distance=1e29", "--set", "render.cull=false",
            "--set", "render.width=16", "--set", "render.height=12", "--set", "tessellation.segments=12",
            "--set", "light.position=[1e30, -1e30, 1e30]", "--set", "light.ambient=[1e30, 1e30, 1e30]"]
    r = run_main("render", "-o", str(tmp_path / "frame.npz"), *sets)
    assert_clean(r)
    assert r.status == 0
    with np.load(tmp_path / "frame.npz") as data:
        mask = data["mask"]
        assert mask.all()  # seen from inside: every pixel is on the body
        for key in ("position", "depth", "colour", "normal", "S"):
            assert np.isfinite(data[key][mask]).all(), key
        assert np.abs(data["position"][mask]).max() > 1e28
    r = run_main("probe", "--pixel", "8,6", "--json", *sets)
    assert_clean(r)
    assert r.status == 0
    record = json.loads(r.out, parse_constant=lambda c: pytest.fail(c))
    assert record["hit"] and max(abs(v) for v in record["position"]) > 1e28


# 2. Term views and legends at every size, on every scene ----------------------------------------
def _legends():
    """One legend of each shape term views make: linear, log, swatches, a note, a long title."""
    return [Legend("N·L", "cosine", -1.0, 1.0, "linear", "viridis"),
            Legend("D: microfacet distribution", "1/sr", 1e-4, 2.5e5, "log", "viridis"),
            Legend("normal: RGB = 0.5 + 0.5·N (world x, y, z)", "unit vector", -1.0, 1.0,
                   swatches=((1, 0.5, 0.5), (0.5, 1, 0.5), (0.5, 0.5, 1))),
            Legend("clipped: how far 2^exposure x colour exceeds 1, per channel (R, G, B lit where it clamps)",
                   "linear colour above 1", 0.0, 0.0, "linear", "gray", note="0.0% of the body clips"),
            Legend("S", note="the lambert model has no S")]


@pytest.mark.slow  # 4-17 s in a warm-cache `make test-fast` (loaded VM): left out of it
def test_legends_burn_at_every_width_and_height_from_1_to_320():
    """The widths 47-61 were a TypeError (a float text width); every size must draw, the
    image keep its size and the pixels outside the legend stay as they were."""
    ctx = quiet()
    try:
        for legend in (_legends()[1], _legends()[3]):  # a bar with ticks; a long title, a note, no range
            for n in range(1, 321):  # every width and every height from 1 to 320
                for w, h in ((n, 321 - n),):
                    image = np.full((h, w, 3), 7, np.uint8)
                    out = burn_legend(image, legend)
                    assert out.shape == image.shape and out.dtype == np.uint8
                    assert (image == 7).all()  # a copy: the frame itself is untouched
    finally:
        ctx.__exit__(None, None, None)
    panel = legend_image(_legends()[0], 52, 80)  # a width of the broken range draws its bar
    assert panel.shape == (80, 52, 3) and len(np.unique(panel.reshape(-1, 3), axis=0)) > 10


_finite32 = st.floats(width=32, allow_nan=False, allow_infinity=False)
_special = st.sampled_from([0.0, -0.0, 1e-45, 1e-38, 3e38, -3e38, 1.0])


@st.composite
def buffer_sets(draw):
    """Buffers of a (h, w) frame as the pipeline stores them, with masks empty, full or
    one pixel, and values all equal, subnormal, huge or of both signs."""
    h, w = draw(st.integers(1, 6)), draw(st.integers(1, 6))
    kind = draw(st.sampled_from(["empty", "full", "one", "random"]))
    mask = np.zeros((h, w), bool)
    if kind == "full":
        mask[:] = True
    elif kind == "one":
        mask[draw(st.integers(0, h - 1)), draw(st.integers(0, w - 1))] = True
    elif kind == "random":
        mask = np.array(draw(st.lists(st.booleans(), min_size=h * w, max_size=h * w))).reshape(h, w)
    value = st.one_of(_finite32, _special)
    equal = draw(st.booleans())

    def field(shape):
        if equal:
            return np.full(shape, draw(value), np.float32)
        return np.array(draw(st.lists(value, min_size=int(np.prod(shape)), max_size=int(np.prod(shape)))),
                        np.float32).reshape(shape)

    buffers = {"mask": mask, "polygon": np.array(draw(st.lists(st.integers(0, 10 ** 6), min_size=h * w,
                                                                max_size=h * w))).reshape(h, w)}
    for key in ("depth", "n_dot_l", "n_dot_v", "n_dot_h", "D", "F", "G", "S"):
        buffers[key] = np.abs(field((h, w))) if key in ("depth", "D", "S") else field((h, w))
    for key in ("diffuse", "specular", "colour"):
        buffers[key] = np.abs(field((h, w, 3)))
    n = field((h, w, 3)).astype(np.float64)
    buffers["normal"] = (n / np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-300)).astype(np.float32)
    return buffers


@pytest.mark.slow  # 4-17 s in a warm-cache `make test-fast` (loaded VM): left out of it
@settings(max_examples=EXAMPLES * 2, deadline=None)
@given(buffer_sets(), st.sampled_from(TERM_VIEWS), st.sampled_from(["auto", "linear", "log"]),
       st.sampled_from([2.0 ** -16, 1.0, 2.0 ** 16]), st.sampled_from(["cook_torrance", "lambert"]))
def test_term_views_of_any_buffers_are_finite_and_silent(buffers, show, scale, gain, model):
    buffers["has_terms"] = np.array(model != "lambert")
    if model == "lambert":
        for key in _NO_TERM:
            buffers[key][:] = 0.0
    ctx = quiet()
    try:
        view, legend = term_view(buffers, show, scale, (0.1, 0.2, 0.3), model, gain)
        w = buffers["mask"].shape[1]
        burn_legend((view * 255).astype(np.uint8), legend)
    finally:
        ctx.__exit__(None, None, None)
    assert np.isfinite(view).all() and view.min() >= 0.0 and view.max() <= 1.0
    assert np.isfinite([legend.lo, legend.hi]).all() and legend.lo <= legend.hi, legend
    assert (view[~buffers["mask"]] == np.array([0.1, 0.2, 0.3])).all()  # off the body: the background
    assert w >= 1


@pytest.mark.parametrize("show", TERM_VIEWS)
@pytest.mark.parametrize("body", ["empty", "one pixel", "constant"])
def test_every_view_of_an_empty_one_pixel_or_constant_body_is_silent(show, body):
    """The cases that warned: the clipped view of a frame with no body ("Mean of empty
    slice"), and views whose range is one value (hi - lo = 0)."""
    mask = np.zeros((3, 4), bool)
    if body != "empty":
        mask[1, 2] = True
    if body == "constant":
        mask[:] = True
    buffers = {"mask": mask, "polygon": np.full((3, 4), 5), "normal": np.tile(np.float32([0, 0, 1]), (3, 4, 1))}
    for key in ("depth", "n_dot_l", "n_dot_v", "n_dot_h", "D", "F", "G", "S"):
        buffers[key] = np.full((3, 4), 0.5, np.float32)
    for key in ("diffuse", "specular", "colour"):
        buffers[key] = np.full((3, 4, 3), 2.0, np.float32)
    ctx = quiet()
    try:
        for scale in ("auto", "linear", "log"):
            view, legend = term_view(buffers, show, scale, (0.0, 0.0, 0.0), "cook_torrance", 1.0)
            assert np.isfinite(view).all() and legend.lo <= legend.hi
            burn_legend((view * 255).astype(np.uint8), legend)
    finally:
        ctx.__exit__(None, None, None)


def test_every_term_view_renders_with_its_legend_at_tiny_and_odd_sizes(renderer, tmp_path):
    base = Scene.default().updated({"render.legend": True, "tessellation.segments": 8})
    ctx = quiet()
    try:
        for show in TERM_VIEWS:
            for w, h in ((1, 1), (54, 3)):  # a 1-pixel frame; a width of the issue's 47-61
                image = renderer.render(base.updated({"render.show": show, "render.width": w, "render.height": h}))
                assert image.shape == (h, w, 3)
    finally:
        ctx.__exit__(None, None, None)
    r = run_main("render", "-o", str(tmp_path / "v.png"), "--set", 'render.show="D"', "--set", "render.legend=true",
                 "--set", "render.width=52", "--set", "render.height=40", "--set", "tessellation.segments=8")
    assert_clean(r)
    assert r.status == 0 and (tmp_path / "v.png").stat().st_size > 0


def test_a_grazing_mirror_view_with_a_legend_is_clean(renderer):
    """The issue's grazing mirror: roughness at its floor, the light behind the body and the
    view along its surface, where S is capped and the specular view's range is degenerate."""
    base = {"render.width": 40, "render.height": 30, "tessellation.segments": 16, "render.legend": True,
            "material.roughness": 1e-9, "material.f0": 1.0, "material.preset": "none", "render.cull": False,
            "object.rotation": [-90.0, 0.0, 0.0]}
    ctx = quiet()
    try:
        for light in ([0.0, 0.0, -5.0], [0.0, 1e30, 1e-30], [5.0, 0.0, 5.0]):
            for show in ("specular", "S", "clipped"):
                for scale in ("linear", "log"):
                    renderer.render(Scene.default().updated({**base, "light.position": light, "render.show": show,
                                                             "render.show_scale": scale}))
    finally:
        ctx.__exit__(None, None, None)


# 5. Degenerate bodies are refused by what is left --------------------------------------------
@pytest.mark.parametrize("plane", [[0, 0, -1, 1e-300], [0, 0, 1, -1e-300], [0, 0, 1e300, -1e-10],
                                   [1e-7, 0, 1, -2e-7], [0, 0, -1, 1e-7]])
def test_a_cut_that_leaves_a_sliver_is_refused_by_its_thickness(plane):
    with quiet_warnings():
        with pytest.raises(SceneError, match="leaves a sliver") as caught:
            TruncatedEllipticCone(1.0, 0.6, 2.0, plane)
    assert "at least 1e-06" in str(caught.value)
    # The scene's body (geometry.bodies, the general convex body) refuses it by what is left
    # too: nothing (the cut at 1e-300 counts as the base plane), or under 1e-6 of its size thick.
    r = run_main("info", "--set", f"body.plane={plane!r}")
    assert_clean(r)
    assert r.status == 2 and any(w in r.err for w in ("sliver", "thick", "nothing is left")), r.err


def test_a_thin_cut_just_over_the_bound_is_a_body_with_the_exact_volume():
    """1 - mu is the kept fraction of the thinnest generatrix: a flat cut at z = 2e-6 on a
    cone of height 2 keeps 1e-6 of it (just over the bound), a frustum whose volume has the
    closed form pi a b (h - (h - z)^3 / h^2) / 3."""
    z = 2.0000001e-6
    body = TruncatedEllipticCone(1.0, 0.6, 2.0, [0.0, 0.0, 1.0, -z])
    expected = math.pi * 1.0 * 0.6 * (2.0 - (2.0 - z) ** 3 / 4.0) / 3.0
    assert body.volume() == pytest.approx(expected, rel=1e-6)
    with pytest.raises(SceneError, match="sliver"):
        TruncatedEllipticCone(1.0, 0.6, 2.0, [0.0, 0.0, 1.0, -1.9999e-6])


class quiet_warnings:
    def __enter__(self):
        self.ctx = quiet()

    def __exit__(self, *exc):
        self.ctx.__exit__(*exc)


# 8. The library validates what the CLI validates ----------------------------------------------
@pytest.mark.parametrize("size", [{"width": 2 ** 31, "height": 1}, {"width": 0}, {"height": -3},
                                  {"width": 16384, "height": 16385}, {"width": 1.5}, {"width": True}])
def test_renderer_sizes_are_checked_like_the_scenes(size):
    with pytest.raises(SceneError, match="render.width|render.height"):
        Renderer().render(Scene.default(), **size)


def test_renderer_sizes_share_the_sample_limit():
    scene = Scene.default().updated({"render.ssaa": 2})
    with pytest.raises(SceneError, match="2\\^28"):
        Renderer().frame_for(scene, 16384, 16384)
    assert 16384 * 16384 * 4 > MAX_SAMPLES
    frame = Renderer().frame_for(scene, np.int64(8), 6)  # numpy integers are integers
    assert (frame.width, frame.height) == (8, 6)


@pytest.mark.parametrize("tile", [(0, 0, 0, 0), (0, 0, 8, 0), (4, 0, 2, 6), (-1, 0, 8, 6), (0, 0, 9, 6),
                                  (0, 0, 8.0, 6), (0, 0, 8), None])
def test_render_tile_refuses_an_empty_or_outside_tile(tile):
    with pytest.raises(SceneError, match="tile"):
        Renderer().render_tile(Scene.default().updated({"tessellation.segments": 8}), 8, 6, tile)


def test_render_tile_takes_a_valid_tile_as_the_frame_draws_it():
    scene = Scene.default().updated({"tessellation.segments": 8, "render.width": 8, "render.height": 6})
    r = Renderer()
    whole = r.render(scene)
    np.testing.assert_array_equal(r.render_tile(scene, 8, 6, (2, 1, 7, 6)), whole[1:6, 2:7])


@pytest.mark.parametrize("value, ok", [(np.array(1.5), 1.5), (np.array(1.5, np.float32), 1.5),
                                       (np.array(3), 3.0), (np.array([1.5]), None), (np.array("1.5"), None),
                                       (np.array(True), None)])
def test_numpy_0d_arrays_are_taken_as_their_scalar(value, ok):
    if ok is not None:
        got = Scene({"body.a": value})["body.a"]
        assert got == ok and type(got) is float
    else:
        with pytest.raises(SceneError, match="body.a"):
            Scene({"body.a": value})
    assert Scene({"render.width": np.array(64)})["render.width"] == 64
    assert Scene({"light.position": [np.array(1.0), np.float32(2.0), 3]})["light.position"] == (1.0, 2.0, 3.0)


def test_none_removes_an_optional_key_and_is_refused_for_the_others():
    scene = Scene.default().updated({"material.shininess": 40.0})
    assert "material.shininess" not in scene.updated({"material.shininess": None}).values
    assert "material.shininess" not in Scene({"material.shininess": None}).values
    assert Scene({"material.shininess": None}).material().shininess == scene.updated(
        {"material.shininess": None}).material().shininess
    for make in (lambda: Scene({"body.a": None}), lambda: Scene.default().updated({"body.a": None})):
        with pytest.raises(SceneError, match="body.a cannot be removed"):
            make()


@pytest.mark.parametrize("name, value, ok", [
    ("a", 1e300, False), ("a", 1e-200, False), ("a", 10 ** 400, False), ("a", np.float32(1.5), True),
    ("a", np.array(1.5), True), ("a", True, False), ("a", "1", False), ("a", math.nan, False),
    ("height", 1e31, False), ("b", 1e-31, False), ("b", 1e-7, False),  # the last: a sheet, 1e7 : 1
])
def test_the_public_body_class_validates_like_the_scene(name, value, ok):
    sizes = {"a": 1.0, "b": 0.6, "height": 2.0, name: value}
    plane = (0.0, 0.3, 1.0, -1.2)
    scene_ok = True
    try:
        Scene({f"body.{k}": v for k, v in sizes.items()})
    except SceneError:
        scene_ok = False
    assert scene_ok == ok
    with quiet_warnings():
        if ok:
            body = TruncatedEllipticCone(sizes["a"], sizes["b"], sizes["height"], plane)
            assert type(body.a) is float and body.a == 1.5
        else:
            with pytest.raises(SceneError, match="body."):
                TruncatedEllipticCone(sizes["a"], sizes["b"], sizes["height"], plane)


@pytest.mark.parametrize("plane", [(0, 0.3, 1, 10 ** 400), (0, 0.3, 1, math.inf), (0, 0.3, 1), "abcd",
                                   np.zeros((2, 2)), (0, 0.3, 1, None)])
def test_the_public_body_class_refuses_planes_the_scene_refuses(plane):
    with quiet_warnings():
        with pytest.raises(SceneError, match="body.plane"):
            TruncatedEllipticCone(1.0, 0.6, 2.0, plane)
    body = TruncatedEllipticCone(1.0, 0.6, 2.0, np.array([0.0, 0.3, 1.0, -1.2], np.float32))
    assert body.plane == tuple(float(np.float32(c)) for c in (0.0, 0.3, 1.0, -1.2))


@pytest.mark.parametrize("kwargs, ok", [
    ({"tolerance": 1e300}, True), ({"tolerance": 1e-200}, False), ({"tolerance": 10 ** 400}, False),
    ({"tolerance": np.float32(0.01)}, True), ({"tolerance": np.array(0.01)}, True), ({"tolerance": -1.0}, False),
    ({"segments": np.int32(8)}, True), ({"segments": np.array(8)}, True), ({"segments": 10 ** 400}, False),
    ({"segments": 8.0}, False), ({"segments": True}, False),
])
def test_tessellate_validates_like_the_scene(default_body, kwargs, ok):
    with quiet_warnings():
        if ok:
            mesh = default_body.tessellate(**kwargs)
            assert np.isfinite(mesh.positions).all() and mesh.segments >= 3
        else:
            with pytest.raises(SceneError, match="tessellation."):
                default_body.tessellate(**kwargs)


def test_probe_record_refuses_a_pixel_outside_the_frame(renderer):
    from shadelab.pipeline.renderer import FrameRequest

    scene = Scene.default().updated({"render.width": 8, "render.height": 6, "tessellation.segments": 8})
    result = renderer.render_frame(renderer.frame_for(scene), FrameRequest(buffers=True))
    for x, y in ((-1, -1), (8, 0), (0, 6), (-1, 3), (1.0, 2), (True, 0)):
        with pytest.raises(SceneError, match="0 <= x < 8 and 0 <= y < 6"):
            probe_record(result, x, y)
    assert probe_record(result, np.int64(7), 5)["pixel"] == [7, 5]


# 9. Every error line stays under about 200 characters ----------------------------------------
@pytest.mark.parametrize("args", [
    ["scene", "--set", "material.model=" + "q" * 20000],
    ["scene", "--set", "body.plane=[" + ", ".join(["1.0"] * 20000) + "]"],
    ["scene", "--set", "x" * 20000 + "=1"],
    ["scene", "--set", "body." + "y" * 20000 + "=1"],
    ["render", "-o", "/no/such/" + "d" * 20000 + "/x.png"],
    ["render", "-o", "x." + "e" * 20000],
    ["info", "/no/such/" + "f" * 20000 + ".toml"],
    ["compare", "--b", "z" * 20000, "-o", "x.png"],
    ["plot", "lobe", "--theta-l", "x" * 20000, "--json"],
    ["render", "-o", "x.png", "--bogus-option-" + "o" * 20000],
])
def test_every_error_line_is_short_with_values_cut_in_the_middle(args):
    r = run_main(*args)
    assert_clean(r)
    assert r.status == 2
    line = r.err.rstrip("\n")
    assert len(line) <= LINE_LIMIT + 10, len(line)
    assert "characters)" in line or "elements)" in line  # said where it was cut


def test_quote_keeps_both_ends_of_a_value():
    text = "/a/very/long/" + "p" * 500 + "/file-name.toml"
    shown = quote(text)
    assert shown.startswith('"/a/very/long/') and shown.endswith('/file-name.toml"')
    assert f"({len(text)} characters)" in shown and len(shown) < 100
    assert quote("short") == '"short"'


# 10. A later --set wins over an earlier one of a key it excludes --------------------------------
def test_a_later_set_wins_for_keys_that_exclude_each_other():
    r = run_main("info", "--json", "--set", "tessellation.tolerance=0.01", "--set", "tessellation.segments=9")
    assert_clean(r)
    assert r.status == 0 and json.loads(r.out)["segments"] == 9
    r = run_main("scene", "--set", "tessellation.segments=9", "--set", "tessellation.tolerance=0.05")
    assert r.status == 0 and "\ntolerance = 0.05" in r.out and "\nsegments =" not in r.out
    r = run_main("scene", "--set", "body.a=2", "--set", "body.a=3")
    assert r.status == 0 and "\na = 3" in r.out
    # In one call (a table, a dict) both at once stay ambiguous and refused.
    with pytest.raises(SceneError, match="not both"):
        Scene({"tessellation.tolerance": 0.01, "tessellation.segments": 9})


@pytest.mark.parametrize("size, refused", [(1e28, False), (1e35, True)])
def test_a_mesh_file_body_too_large_for_float32_is_refused_not_drawn(tmp_path, size, refused):
    """The scene's world-size limit reads body.a, b and height; a mesh file's size is known
    only once it is read, so the frame checks scale x radius against WORLD_MAX itself."""
    import trimesh

    path = tmp_path / "box.obj"
    trimesh.creation.box(extents=(size, size, size)).export(path)
    r = run_main("render", "--set", "body.kind=mesh", "--set", f"body.file={path}", "--set", "render.width=32",
                 "--set", "render.height=24", "--set", "camera.distance=1e30", "-o", str(tmp_path / "x.npz"))
    assert_clean(r)
    if refused:
        assert r.status == 2 and "object.scale x the body's radius" in r.err and "at most 1.73e+30" in r.err, r.err
        assert not (tmp_path / "x.npz").exists()
    else:
        assert r.status == 0, r.err
        with np.load(tmp_path / "x.npz") as buffers:
            for key in buffers.files:
                if buffers[key].dtype.kind == "f":
                    assert np.isfinite(buffers[key][buffers["mask"]]).all(), key


def test_a_refused_choice_lists_every_choice_whole():
    """Fifteen body kinds make a line past LINE_LIMIT; what is allowed is never cut."""
    from shadelab.errors import CHOICES_LINE_LIMIT
    from shadelab.geometry.bodies import KINDS

    r = run_main("info", "--set", "body.kind=" + "n" * 5000)
    assert_clean(r)
    line = r.err.rstrip("\n")
    assert r.status == 2 and len(line) <= CHOICES_LINE_LIMIT, line
    assert "(5,000 characters)" in line  # the value is still cut
    assert all(f'"{kind}"' in line for kind in KINDS), line
