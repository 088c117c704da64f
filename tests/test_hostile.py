"""Issue 9, cause by cause: what a careless or hostile user types must give a clean answer
(status 0, or status 2 and one line), never a traceback, a warning line, NaN or a lost file.
Each test is a class of inputs, the issue's example among them."""
import json
import math
import os
import warnings

import numpy as np
import pytest

from inprocess import assert_clean, run_main
from shadelab import MAX_SEGMENTS, Renderer, Scene, SceneError, TruncatedEllipticCone
from shadelab.camera import fit_near_far
from shadelab.pipeline.frame_record import frame_record
from shadelab.scene import LENGTH_MAX, LENGTH_MIN, MAX_SAMPLES, SCHEMA
from shadelab.scene_io import MAX_SCENE_BYTES, MAX_SET_CHARACTERS

FLOAT_KEYS = [k for k in SCHEMA.values() if k.kind == "float"]
LIST_KEYS = [k for k in SCHEMA.values() if k.kind in ("vec3", "rgb", "rgb_hdr", "plane")]
SMALL = ("--set", "render.width=24", "--set", "render.height=18", "--set", "tessellation.segments=12")


def error_line(*args):
    r = run_main(*args)
    assert_clean(r)
    assert r.status == 2, r.out
    return r.err


# 1. Huge integers --------------------------------------------------------------------------
@pytest.mark.parametrize("key", FLOAT_KEYS, ids=lambda k: k.name)
def test_a_huge_integer_for_a_float_key_is_refused_naming_it(key):
    line = error_line("scene", "--set", f"{key.name}=1{'0' * 400}")
    assert line.startswith(f"shadelab: error: {key.name} = ") and "401 digits" in line
    with pytest.raises(SceneError, match=key.name.replace(".", r"\.")):
        Scene.default().updated({key.name: 10 ** 400})


@pytest.mark.parametrize("key", LIST_KEYS, ids=lambda k: k.name)
def test_a_huge_integer_in_a_list_is_refused_naming_the_key(key):
    n = 4 if key.kind == "plane" else 3
    value = [0.5] * (n - 1) + [10 ** 400]
    with pytest.raises(SceneError, match=key.name.replace(".", r"\.")):
        Scene.default().updated({key.name: value})
    assert key.name in error_line("scene", "--set", f"{key.name}=[{', '.join(map(str, value))}]")


# 2. Parser failures other than syntax errors -----------------------------------------------------
@pytest.mark.parametrize("text, words", [
    (f"[body]\na = 1{'0' * 5000}\n", ["more than 4300 digits", "line 2"]),
    ("[body]\nplane = " + "[" * 3000 + "]" * 3000 + "\n", ["nested too deeply", "line 2"]),
    ("[body]\na = 1.0\nb = 0.6\nb = 0.7\n", ["not valid TOML", "line 4"]),
])
def test_every_parser_failure_in_a_file_is_one_line_naming_the_file(tmp_path, text, words):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    for command in ("scene", "info", "view"):  # view reads the file before it opens a window
        line = error_line(command, str(path))
        assert "bad.toml" in line and all(w in line for w in words), line
    with pytest.raises(SceneError):
        Scene.load(path)


def test_parser_failures_in_set_values_name_the_key():
    assert "body.a" in error_line("scene", "--set", "body.a=" + "9" * 5000)
    assert "nested too deeply" in error_line("scene", "--set", "body.plane=" + "[" * 3000 + "]" * 3000)
    # More than one value is not smuggled in after a newline.
    assert "not one TOML value" in error_line("scene", "--set", "body.a=1\n[camera]\nfov = 90")


def test_undecodable_bytes_are_placed(tmp_path):
    path = tmp_path / "latin1.toml"
    path.write_bytes(b"[body]\na = 1.0\n# caf\xe9\n")
    line = error_line("info", str(path))
    assert "not UTF-8" in line and "0xe9" in line and "line 3" in line


def test_a_utf8_bom_is_accepted(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf[body]\na = 1.5\n")
    assert Scene.load(path)["body.a"] == 1.5


def test_size_cap_is_enforced_and_said(tmp_path):
    at_cap = tmp_path / "big.toml"
    body = b"[body]\na = 1.5\n"
    at_cap.write_bytes(body + b"#" * (MAX_SCENE_BYTES - len(body) - 1) + b"\n")
    assert Scene.load(at_cap)["body.a"] == 1.5  # exactly 1 MiB is read
    with open(at_cap, "ab") as f:
        f.write(b"\n")
    line = error_line("scene", str(at_cap))
    assert "1 MiB" in line and "big.toml" in line


@pytest.mark.parametrize("kind", ["folder", "fifo", "device"])
def test_non_regular_files_are_refused_without_blocking(tmp_path, kind):
    if kind == "folder":
        path = tmp_path
    elif kind == "fifo":
        path = tmp_path / "pipe.toml"
        os.mkfifo(path)  # nobody writes: opening it for reading would wait for ever
    else:
        path = "/dev/zero"  # endless: reading it whole would never end
    line = error_line("scene", str(path))
    assert {"folder": "a folder", "fifo": "FIFO", "device": "character device"}[kind] in line


# 3. The sample limit -----------------------------------------------------------------------
def test_the_sample_limit_is_enforced_everywhere():
    big = {"render.width": 16384, "render.height": 16384, "render.ssaa": 8}
    for make in (lambda: Scene(big), lambda: Scene.default().updated(big),
                 lambda: Scene.from_dict({"render": {"width": 16384, "height": 16384, "ssaa": 8}})):
        with pytest.raises(SceneError, match="2\\^28"):
            make()
    line = error_line("scene", "--set", "render.width=16384", "--set", "render.height=16384",
                      "--set", "render.ssaa=8")
    assert "render.width x render.height x render.ssaa^2" in line and "17,179,869,184" in line
    # The limit itself is allowed: 16384 x 16384 x 1, and 8192 x 8192 x 2^2.
    assert Scene({"render.width": 16384, "render.height": 16384})["render.width"] == 16384
    Scene({"render.width": 8192, "render.height": 8192, "render.ssaa": 2})
    assert 16384 * 16384 == MAX_SAMPLES


# 4 and 5. Near and far, finite matrices at every scale ----------------------------------------
@pytest.mark.parametrize("exponent", range(-60, 61, 6))
@pytest.mark.parametrize("ratio", [0.0, 1e-30, 1e-7, 0.5, 1.0, 3.0, 1e7, -0.5, -1.0, -1e7])
def test_near_and_far_are_apart_at_any_scale(exponent, ratio):
    # radius 10**exponent, the sphere's centre at ratio * ... in front of (or behind) the eye
    radius = 10.0 ** exponent
    depth = ratio * radius if ratio else 0.0
    near, far = fit_near_far(depth if abs(ratio) < 1e6 else ratio * radius, radius)
    assert 0.0 < near < far < math.inf
    assert far - near >= 0.99e-6 * far
    assert near >= 0.99e-4 * far
    if ratio >= 3.0:  # the whole sphere in front of the eye: both planes enclose it
        assert near <= depth - radius and far >= depth + radius


@pytest.mark.parametrize("changes", [
    {"object.scale": 1e-20}, {"camera.distance": 1e17}, {"camera.distance": 1e-30},
    {"object.scale": 5e29}, {"camera.distance": 1e30, "object.scale": 1e29},  # 5e29 x 2: the WORLD_MAX
    {"object.scale": 1e-30, "camera.distance": 1e-30}, {"object.translation": [1e30, -1e30, 1e30]},
    {"light.position": [1e30, 1e30, -1e30]}, {"camera.projection": "orthographic", "camera.distance": 1e-30},
])
def test_extreme_valid_values_give_a_finite_strict_frame_record(renderer, changes):
    scene = Scene.default().updated({"render.width": 24, "render.height": 18, "tessellation.segments": 12,
                                     **changes})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        image = renderer.render(scene)
        record = frame_record(renderer.frame)
    assert image.shape == (18, 24, 3)
    text = json.dumps(record, allow_nan=False)  # strict JSON: raises on NaN or Infinity
    for name in ("model", "view", "projection"):
        assert np.isfinite(np.array(record[name])).all()
    assert 0 < record["camera"]["near"] < record["camera"]["far"]
    assert "NaN" not in text and "Infinity" not in text


@pytest.mark.parametrize("exponent", [-27, -12, 0, 12, 27])
@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
def test_the_same_frame_at_any_scale_covers_the_same_pixels(renderer, exponent, projection):
    """A scene whose every length is multiplied by 10^e is the same picture: its coverage
    must match the unit-scale frame (the issue's distance 1e200 / scale 1e199 drew nothing)."""
    def scene(m):
        return Scene.default().updated({
            "render.width": 64, "render.height": 48, "tessellation.segments": 24, "camera.projection": projection,
            "object.scale": m, "camera.distance": 5.0 * m, "object.translation": [0.3 * m, -0.2 * m, 0.5 * m],
            "light.position": [0.8 * m, 0.6 * m, 2.5 * m]})

    background = np.array([31, 31, 36])

    def covered(image):
        return np.abs(image.astype(int) - background).sum(axis=2) > 0

    unit = covered(renderer.render(scene(1.0)))
    scaled = covered(renderer.render(scene(10.0 ** exponent)))
    assert unit.mean() > 0.1
    iou = (unit & scaled).sum() / (unit | scaled).sum()
    assert iou > 0.98, iou


# 6. The plane's scale does not matter ------------------------------------------------------------
@pytest.mark.parametrize("factor", [1e-300, 1e-150, 1e-20, -1.0, 1e20, 1e150, 1e300, -1e300])
def test_the_plane_is_classified_after_normalising(factor):
    plane = (0.0, 0.3, 1.0, -1.2)
    reference = TruncatedEllipticCone(1.0, 0.6, 2.0, plane).tessellate(segments=24)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        scaled = TruncatedEllipticCone(1.0, 0.6, 2.0, [c * factor for c in plane]).tessellate(segments=24)
    np.testing.assert_allclose(scaled.positions, reference.positions, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(scaled.normals, reference.normals, rtol=1e-12, atol=1e-12)
    # A plane that misses the cone is refused for that reason at any scale, never as degenerate.
    with pytest.raises(SceneError, match="above the apex"):
        TruncatedEllipticCone(1.0, 0.6, 2.0, [c * factor for c in (0.0, 0.0, 1.0, -3.0)])


# 7. No warnings, finite normals, convex at any size ------------------------------------------------
@pytest.mark.parametrize("size", [LENGTH_MIN / 0.6, 1e-20, 1e-8, 1e8, 1e20, LENGTH_MAX / 2])
def test_a_body_of_any_size_is_finite_convex_and_silent(size):
    r = run_main("info", "--json", "--set", f"body.a={size!r}", "--set", f"body.b={0.6 * size!r}",
                 "--set", f"body.height={2 * size!r}", "--set", f"body.plane=[0, {0.3 / size!r}, {1 / size!r}, -1.2]",
                 "--set", "tessellation.segments=32")
    assert_clean(r)
    assert r.status == 0
    stats = json.loads(r.out)
    assert stats["convex"] and stats["watertight"] and stats["euler_characteristic"] == 2
    # Measures scale as the size cubed / squared: compare with the unit body.
    unit = json.loads(run_main("info", "--json", "--set", "tessellation.segments=32").out)
    assert stats["volume"] == pytest.approx(unit["volume"] * size ** 3, rel=1e-9)
    assert stats["true_area"] == pytest.approx(unit["true_area"] * size ** 2, rel=1e-9)


@pytest.mark.parametrize("value", ["1e308", "5e-324", "1e-100", "1e31", "9.9e-31"])
def test_sizes_outside_the_range_are_refused_with_it(value):
    line = error_line("info", "--set", f"body.a={value}")
    assert line.startswith("shadelab: error: body.a = ") and ">= 1e-30 and <= 1e30" in line


def test_lateral_normals_are_unit_at_extreme_proportions():
    for a, b, h in [(1e-30, 1e-24, 1e-30), (1e30, 1e24, 1e30), (1e-30, 1e-30, 1e-24)]:
        body = TruncatedEllipticCone(a, b, h, (0.0, 0.0, 1.0, -0.5 * h))
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            n = body.lateral_normal(np.linspace(0, 2 * math.pi, 50))
        assert np.isfinite(n).all()
        np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, rtol=1e-14)
        # Closed form: proportional to (cos t / a, sin t / b, 1 / h), checked at t = 0.
        expected = np.array([1 / a, 0.0, 1 / h]) / math.hypot(1 / a, 1 / h)
        np.testing.assert_allclose(n[0], expected, rtol=1e-12, atol=1e-300)


def test_needles_and_sheets_are_refused_naming_the_sizes():
    line = error_line("info", "--set", "body.b=1e-7")
    assert "body.a, body.b, body.height = 1, 1e-07, 2" in line and "1000000 times" in line


# 8. Threads sharing a Renderer ----------------------------------------------------------------
@pytest.mark.slow  # seconds of work: left out of `make test-fast`
def test_threads_sharing_a_renderer_get_the_single_threaded_frames():
    from concurrent.futures import ThreadPoolExecutor

    scenes = [Scene.default().updated({"render.width": 48, "render.height": 36, "tessellation.segments": n,
                                       "object.rotation": [10.0 * n, 5.0, -3.0 * n], "body.a": 0.8 + 0.05 * n})
              for n in (5, 9, 17, 33, 65, 129)]
    alone = [Renderer().render(s) for s in scenes]  # each on its own renderer, one thread
    shared = Renderer()
    jobs = [i % len(scenes) for i in range(36)]
    with ThreadPoolExecutor(max_workers=6) as pool:
        frames = list(pool.map(lambda i: (i, shared.render(scenes[i]), frame_record(shared.frame_for(scenes[i]))), jobs))
    for i, image, record in frames:
        np.testing.assert_array_equal(image, alone[i])
        assert len(record["mesh"]["polygons"]) == scenes[i]["tessellation.segments"] + 2


# 9. Long file names ------------------------------------------------------------------------
@pytest.mark.parametrize("stem", ["x" * 251, "é" * 125 + "x"])  # 255 bytes with ".png"
def test_names_of_255_bytes_are_written(tmp_path, stem):
    name = stem + ".png"
    assert len(os.fsencode(name)) == 255
    r = run_main("render", "-o", str(tmp_path / name), *SMALL)
    assert_clean(r)
    assert r.status == 0 and os.listdir(tmp_path) == [name]


# 10. Segments bound in the schema ----------------------------------------------------------------
def test_segments_bound_is_in_the_schema_and_documented():
    assert SCHEMA["tessellation.segments"].hi == MAX_SEGMENTS
    with pytest.raises(SceneError, match="<= 1000000"):
        Scene({"tessellation.segments": MAX_SEGMENTS + 1})
    assert "<= 1000000" in error_line("scene", "--set", f"tessellation.segments={MAX_SEGMENTS + 1}")
    text = run_main("scene").out
    assert "an integer >= 3 and <= 1000000" in text and "limit: width x height x ssaa^2 <= 268435456" in text


# Debatable items, decided (README: "Choices made where the issues are silent") ---------------------
def test_numpy_values_are_taken():
    scene = Scene({"render.width": np.int64(64), "render.height": np.int32(48), "body.a": np.float32(1.5),
                   "body.plane": np.array([0.0, 0.3, 1.0, -1.2]), "render.srgb": np.bool_(True),
                   "light.position": np.arange(3.0)})
    assert scene["render.width"] == 64 and type(scene["render.width"]) is int
    assert scene["body.plane"] == (0.0, 0.3, 1.0, -1.2) and scene["render.srgb"] is True
    with pytest.raises(SceneError, match="render.width"):
        Scene({"render.width": np.float64(64.5)})
    with pytest.raises(SceneError, match="body.plane"):
        Scene({"body.plane": np.zeros((2, 2))})


def test_the_constructor_validates():
    with pytest.raises(SceneError, match="body.a"):
        Scene({"body.a": -1.0})
    with pytest.raises(SceneError, match="unknown key"):
        Scene({"body.radius": 1.0})
    with pytest.raises(SceneError, match="nothing is left|crosses the base|misses"):
        Scene({"body": {"plane": [0, 0, 1, 5]}})
    assert Scene({"body": {"a": 2.0}}).values == Scene.default().updated({"body.a": 2.0}).values


@pytest.mark.slow  # seconds of work: left out of `make test-fast`
def test_error_lines_quote_at_most_about_80_characters():
    big = "[" + ", ".join(["1.0"] * 1_000_000) + "]"
    line = error_line("scene", "--set", f"body.plane={big}")
    assert len(line) < 300 and "1,000,000 elements" in line
    assert line.startswith('shadelab: error: --set body.plane="[1.0, 1.0') and f"{MAX_SET_CHARACTERS:,}" in line
    # The same list given to the library (no --set text to refuse unparsed): cut where shown.
    with pytest.raises(SceneError, match="1,000,000 elements") as refused:
        Scene.default().updated({"body.plane": [1.0] * 1_000_000})
    assert len(str(refused.value)) < 300
    line = error_line("scene", "--set", "material.model=" + "q" * 100_000)
    assert len(line) < 300 and "100,000 characters" in line
    line = error_line("scene", "--set", 'material.model="a\nb\u2028c"')  # line breaks are escaped
    assert "\\n" in line and "\\u2028" in line


def test_a_set_value_up_to_the_limit_is_parsed_and_a_longer_one_refused_unparsed():
    """At MAX_SET_CHARACTERS the value is parsed and checked as any other (the key's own
    refusal); one character more and it is refused for its length, before parsing, with
    its elements counted only where it is one flat list (a string could hold commas)."""
    def plane(n):  # a flat list of n TOML values written with n - 1 commas, exactly that long
        text = "[" + ", ".join(["1.0"] * ((n - 2) // 5)) + "]"
        return text[:-1] + " " * (n - len(text)) + "]"

    at, over = plane(MAX_SET_CHARACTERS), plane(MAX_SET_CHARACTERS + 1)
    assert (len(at), len(over)) == (MAX_SET_CHARACTERS, MAX_SET_CHARACTERS + 1)
    line = error_line("scene", "--set", f"body.plane={at}")
    assert line.startswith("shadelab: error: body.plane = [1.0, ") and "must be a list of 4 finite numbers" in line
    line = error_line("scene", "--set", f"body.plane={over}")
    assert f"a list of {(MAX_SET_CHARACTERS - 2) // 5:,} elements, longer than the" in line
    line = error_line("scene", "--set", "material.model=" + '["a,b", ' * 20_000 + '"c"]')
    assert f"longer than the {MAX_SET_CHARACTERS:,} characters" in line and "elements" not in line


# The last lines of defence: should a non-finite number still arise, it is refused, not written.
def test_a_non_finite_matrix_is_refused_not_drawn(monkeypatch):
    from shadelab.camera import Camera

    monkeypatch.setattr(Camera, "clip_from_view", lambda self: np.full((4, 4), np.nan))
    with pytest.raises(SceneError, match="not finite"):
        Renderer().render(Scene.default().updated({"render.width": 8, "render.height": 8}))


def test_a_non_finite_number_never_reaches_a_json_file(tmp_path, monkeypatch):
    import shadelab.pipeline.frame_record as fr

    monkeypatch.setattr(fr, "frame_record", lambda frame: {"near": math.nan})
    image, record = tmp_path / "x.png", tmp_path / "x.json"
    r = run_main("render", "-o", str(image), "--frame-json", str(record), *SMALL)
    assert_clean(r)
    assert r.status == 2 and "not finite" in r.err and os.listdir(tmp_path) == []
