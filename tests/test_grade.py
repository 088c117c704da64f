"""shadelab grade: the rubric, the fair comparison, the outputs and their formats, and the
polyhedron graded. The diagnosis against an independent renderer is tests/test_grade_corpus.py."""
import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import jsonschema
import numpy as np
import pytest
import trimesh
from hypothesis import given, settings, strategies as st
from inprocess import assert_clean, run_main
from PIL import Image

from shadelab import Renderer, Scene
from shadelab.grade.measure import forgiving_distance, regions_of
from shadelab.grade.mesh_distance import distance_to_body
from shadelab.grade.mistakes import Context, mistake_named
from shadelab.solid import body_of

SCENE = """
[material]
model = "blinn_phong"
preset = "plastic_red"
ambient = [0.3, 0.3, 0.3]
[light]
position = [2.5, 1.5, 2.0]
[camera]
distance = 4.2
[render]
width = 160
height = 120
srgb = true
"""
SCHEMA = json.loads((Path(__file__).parent / "gradescope_results.schema.json").read_text())


def _scene() -> Scene:
    import tomllib

    return Scene.from_dict(tomllib.loads(SCENE))


@pytest.fixture(scope="module")
def reference_image():
    return Renderer().render(_scene()).copy()


def _write_rubric(folder: Path, tests: str) -> Path:
    (folder / "scene.toml").write_text(SCENE)
    path = folder / "rubric.toml"
    path.write_text('[grade]\ntitle = "t"\n' + tests)
    return path


IMAGE_TEST = """
[[test]]
name = "{name}"
scene = "scene.toml"
submission = "{file}"
metric = "{metric}"
threshold = {threshold}
points = 2
visibility = "{visibility}"
"""


def _save(path: Path, image: np.ndarray) -> None:
    Image.fromarray(image).save(path)


# ---- the rubric: bad input is one line and status 2 -------------------------------------
@pytest.mark.parametrize("text, words", [
    ("", "no tests"),
    ('[[test]]\nname = "a"\nscene = "scene.toml"\nsubmission = "a.png"\n', "points is missing"),
    ('[[test]]\nname = "a"\nscene = "scene.toml"\nsubmission = "a.png"\npoints = 1\nmetric = "psnr"\n',
     'metric = \'psnr\': must be one of "flip"'),
    ('[[test]]\nname = "a"\nscene = "scene.toml"\nsubmission = "a.png"\npoints = 1\nthreshold = 2.0\n',
     "threshold = 2.0: must be a finite number >= 0 and <= 1"),
    ('[[test]]\nname = "a"\nscene = "scene.toml"\nsubmission = "a.png"\npoints = 1\nvisibility = "secret"\n',
     'visibility = \'secret\': must be one of "visible", "hidden", "after_due_date", "after_published"'),
    ('[[test]]\nname = "a"\nscene = "scene.toml"\nsubmission = "a.gif"\npoints = 1\n', 'unknown extension ".gif"'),
    ('[[test]]\nname = "a"\nscene = "nope.toml"\nsubmission = "a.png"\npoints = 1\n', "no such file"),
    ('[[test]]\nname = "a"\nscene = { body = { a = -1.0 } }\nsubmission = "a.png"\npoints = 1\n', "body.a"),
    ('[[test]]\nname = "a"\nscene = "scene.toml"\nsubmission = "a.png"\npoints = 1\ncolour = 3\n',
     'unknown key "colour"'),
    ('[[test]]\nname = "a"\nscene = "scene.toml"\nsubmission = "a.obj"\npoints = 1\nmetric = "flip"\n',
     "is for image tests"),
    ('[[test]]\nname = "a"\nscene = "scene.toml"\nsubmission = "../a.png"\npoints = 1\n', "no absolute path, no .."),
    ('[[test]]\nname = "a"\nscene = "scene.toml"\nsubmission = "a.png"\npoints = 1\n' * 2, "given twice"),
    ("[[test]\n", "not valid TOML"),
])
def test_a_bad_rubric_is_one_line_and_status_2(tmp_path, text, words):
    rubric = _write_rubric(tmp_path, text)
    result = run_main("grade", str(rubric), str(tmp_path))
    assert_clean(result)
    assert result.status == 2 and words in result.err, result.err


def test_a_missing_rubric_or_folder_is_status_2(tmp_path):
    for args in (("grade", str(tmp_path / "none.toml"), str(tmp_path)),):
        result = run_main(*args)
        assert_clean(result)
        assert result.status == 2 and "rubric file" in result.err
    rubric = _write_rubric(tmp_path, IMAGE_TEST.format(name="a", file="a.png", metric="flip", threshold=0.05,
                                                       visibility="visible"))
    result = run_main("grade", str(rubric), str(tmp_path / "nothing"))
    assert result.status == 2 and "SUBMISSION_DIR" in result.err
    for flag in ("--json", "--html", "--junit"):  # refused before anything is graded
        result = run_main("grade", str(rubric), str(tmp_path), flag, str(tmp_path / "no" / "out"))
        assert_clean(result)
        assert result.status == 2 and f"{flag} " in result.err and "no such folder" in result.err
    result = run_main("grade", str(rubric), str(tmp_path), "--json", str(tmp_path / "x"), "--junit",
                      str(tmp_path / "x"))
    assert result.status == 2 and "the same file" in result.err


# ---- the fair comparison ---------------------------------------------------------------
def test_the_silhouette_band_costs_nothing_and_the_inside_counts_exactly(tmp_path, reference_image):
    """Closed forms: garbage in the one-pixel band along the silhouette changes nothing;
    k interior pixels off by 100 levels make share_beyond exactly k / inside; every
    interior pixel -10 levels makes the RMS exactly 10."""
    scene = _scene()
    r = Renderer()
    r.render(scene)
    mask = r.framebuffer.vis_tri >= 0
    regions = regions_of(mask)
    band = ~regions.inside & ~regions.outside
    assert band.sum() > 100 and regions.inside.sum() > 2000
    sub = reference_image.copy()
    sub[band] = 255 - sub[band]
    rng = np.random.default_rng(1)
    inside = np.argwhere(regions.inside)
    picked = inside[rng.choice(len(inside), 37, replace=False)]
    sub[picked[:, 0], picked[:, 1]] = (sub[picked[:, 0], picked[:, 1]].astype(int) + 100) % 256
    _save(tmp_path / "a.png", sub)
    darker = reference_image.astype(int)
    assert darker[regions.inside].min() >= 10
    darker[regions.inside] -= 10
    _save(tmp_path / "b.png", darker.astype(np.uint8))
    rubric = _write_rubric(tmp_path, IMAGE_TEST.format(name="share", file="a.png", metric="share_beyond",
                                                       threshold=0.5, visibility="visible")
                           + IMAGE_TEST.format(name="rms", file="b.png", metric="rms", threshold=12,
                                               visibility="hidden"))
    result = run_main("grade", str(rubric), str(tmp_path), "--json", str(tmp_path / "r.json"))
    assert result.status == 0, result.out + result.err
    tests = json.loads((tmp_path / "r.json").read_text())["tests"]
    share, rms = tests[0]["extra_data"], tests[1]["extra_data"]
    assert share["inside"] == pytest.approx(37 / regions.inside.sum(), abs=1e-12)
    assert share["outside"] == 0.0
    assert rms["inside"] == pytest.approx(10.0, abs=1e-9) and rms["outside"] == 0.0


def test_wrong_size_missing_and_broken_files_fail_their_tests_only(tmp_path, reference_image):
    _save(tmp_path / "good.png", reference_image)
    _save(tmp_path / "small.png", reference_image[:100, :150])
    (tmp_path / "broken.png").write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(range(200)))
    tests = "".join(IMAGE_TEST.format(name=n, file=f, metric="flip", threshold=0.05, visibility="visible")
                    for n, f in (("good", "good.png"), ("small", "small.png"), ("broken", "broken.png"),
                                 ("missing", "missing.png")))
    rubric = _write_rubric(tmp_path, tests)
    result = run_main("grade", str(rubric), str(tmp_path), "--json", str(tmp_path / "r.json"),
                      "--junit", str(tmp_path / "r.xml"))
    assert result.status == 1, result.err
    out = {t["name"]: t for t in json.loads((tmp_path / "r.json").read_text())["tests"]}
    assert out["good"]["status"] == "passed" and out["good"]["score"] == 2.0
    assert "150 x 100 pixels; this test's scene is 160 x 120" in out["small"]["output"]
    assert "cannot be read as a PNG" in out["broken"]["output"]
    assert "'missing.png' is missing" in out["missing"]["output"]
    assert all(out[n]["score"] == 0.0 for n in ("small", "broken", "missing"))
    suite = ET.parse(tmp_path / "r.xml").getroot().find("testsuite")
    assert suite.get("tests") == "4" and suite.get("failures") == "3"
    failed = {c.get("name") for c in suite.iter("testcase") if c.find("failure") is not None}
    assert failed == {"small", "broken", "missing"}


def test_results_json_validates_against_gradescopes_format(tmp_path, reference_image):
    _save(tmp_path / "good.png", reference_image)
    tests = "".join(IMAGE_TEST.format(name=f"t{i}", file="good.png", metric=m, threshold=t, visibility=v)
                    for i, (m, t, v) in enumerate((("flip", 0.05, "visible"), ("ciede2000", 2.0, "hidden"),
                                                   ("rms", 3.0, "after_due_date"),
                                                   ("share_beyond", 0.0, "after_published"))))
    tests += IMAGE_TEST.format(name="gone", file="gone.png", metric="flip", threshold=0.05, visibility="visible")
    rubric = _write_rubric(tmp_path, tests)
    result = run_main("grade", str(rubric), str(tmp_path), "--json", str(tmp_path / "results.json"))
    assert result.status == 1
    data = json.loads((tmp_path / "results.json").read_text())
    jsonschema.validate(data, SCHEMA)
    assert data["score"] == 8.0 and [t["visibility"] for t in data["tests"]][:4] == [
        "visible", "hidden", "after_due_date", "after_published"]
    assert [t["max_score"] for t in data["tests"]] == [2.0] * 5
    # The schema can fail: a visibility Gradescope does not know, a test key it does not document.
    for broken in ({**data, "tests": [{**data["tests"][0], "visibility": "secret"}]},
                   {**data, "tests": [{**data["tests"][0], "points": 2}]}, {"output": "no score anywhere"}):
        with pytest.raises(jsonschema.ValidationError):
            jsonschema.validate(broken, SCHEMA)


def test_html_is_self_contained_and_shows_the_four_panels_and_the_probe(tmp_path, reference_image):
    wrong = reference_image.copy()
    wrong[40:80, 60:100] = [0, 255, 0]
    _save(tmp_path / "w.png", wrong)
    rubric = _write_rubric(tmp_path, IMAGE_TEST.format(name="w", file="w.png", metric="flip", threshold=0.01,
                                                       visibility="visible"))
    result = run_main("grade", str(rubric), str(tmp_path), "--html", str(tmp_path / "r.html"))
    assert result.status == 1
    page = (tmp_path / "r.html").read_text()
    assert page.count('<img src="data:image/png;base64,') == 4
    assert "http://" not in page and "https://" not in page and "<script" not in page
    assert "probe" in page and "n_dot_l" in page and "Closest known mistake" in page


def test_references_are_cached_by_scene_hash(tmp_path, reference_image):
    _save(tmp_path / "good.png", reference_image)
    refs = tmp_path / "refs"
    rubric = _write_rubric(tmp_path, IMAGE_TEST.format(name="a", file="good.png", metric="flip", threshold=0.05,
                                                       visibility="visible"))
    assert run_main("grade", str(rubric), str(tmp_path), "--references", str(refs)).status == 0
    cached = list(refs.glob("*.npz"))
    assert len(cached) == 1
    with np.load(cached[0]) as data:
        assert np.array_equal(data["image"], reference_image)  # the cache holds the reference itself
    cached[0].write_bytes(b"damaged")  # a damaged entry is rendered again, not trusted
    assert run_main("grade", str(rubric), str(tmp_path), "--references", str(refs)).status == 0
    with np.load(cached[0]) as data:
        assert np.array_equal(data["image"], reference_image)


# ---- the mistake library's post-processes are faithful where the mistake changes nothing --
def test_a_post_process_that_changes_nothing_redraws_the_reference():
    """With the light at the eye every visible point has N.L = N.V > 0 (but for grazing
    silhouette pixels), so a missing max(0, N.L) changes nothing there: the colour
    recomputed from the buffers and encoded must be the image (within a level: the
    buffers' float32 against the recomputation's float64)."""
    scene = Scene.default().updated({"render.width": 120, "render.height": 90, "light.position": [0.0, 0.0, 5.0],  # the eye
                                     "render.srgb": True, "material.model": "blinn_phong"})
    r = Renderer()
    image = r.render(scene).copy()
    ctx = Context(scene, r, r.frame, r.render_buffers(scene))
    lit = ctx.buffers["n_dot_l"] > 0
    assert (ctx.buffers["mask"] & ~lit).sum() < 0.01 * ctx.buffers["mask"].sum()
    again = mistake_named("n_dot_l_unclamped").make(ctx)
    assert np.abs(again.astype(int) - image)[lit | ~ctx.buffers["mask"]].max() <= 1
    # ... while a mistake that does change it does not (the check can fail).
    assert forgiving_distance(image, mistake_named("h_not_normalised").make(ctx)) > 5


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 7), st.integers(1, 7), st.sampled_from([1, 3, 4]), st.integers(0, 2**32 - 1))
def test_forgiving_distance_is_the_mean_of_the_best_neighbour_pixel_by_pixel(h, w, channels, seed):
    """Against the definition written out pixel by pixel: for each pixel of b, the least
    over a's 3 x 3 neighbourhood (edges repeated) of the largest channel difference."""
    rng = np.random.default_rng(seed)
    a = rng.integers(0, 256, (h, w, channels), dtype=np.uint8)
    b = np.where(rng.random((h, w, 1)) < 0.5, a, rng.integers(0, 256, (h, w, channels), dtype=np.uint8))
    total = 0
    for y in range(h):
        for x in range(w):
            total += min(max(abs(int(a[min(max(y + dy, 0), h - 1), min(max(x + dx, 0), w - 1), c]) - int(b[y, x, c]))
                             for c in range(channels))
                         for dy in (-1, 0, 1) for dx in (-1, 0, 1))
    assert forgiving_distance(a, b) == total / (h * w)


# ---- the polyhedron graded ---------------------------------------------------------------
MESH_TEST = """
[[test]]
name = "{name}"
scene = "scene.toml"
submission = "{file}"
tolerance = {tol}
points = 1
"""


@pytest.mark.slow  # 4-17 s in a warm-cache `make test-fast` (loaded VM): left out of it
def test_student_meshes_twice_and_half_the_tolerance_and_with_a_hole(tmp_path):
    """A fine polyhedron (within eps / 20 of the body) moved by d along z is between d and
    d + eps / 20 from the true body (a convex body and its translate by t are |t| apart;
    the base's centre realises it), so 2 eps fails and eps / 2 passes; a mesh with three
    triangles removed fails as not watertight."""
    eps = 0.004
    body = body_of(_scene())
    fine = body.tessellate(tolerance=eps / 20)
    pos, tri = fine.merged()
    for name, shift in (("twice.stl", 2 * eps), ("half.stl", eps / 2)):
        trimesh.Trimesh(pos + [0.0, 0.0, shift], tri, process=False).export(tmp_path / name)
    trimesh.Trimesh(pos, tri[3:], process=False).export(tmp_path / "hole.ply")
    tests = "".join(MESH_TEST.format(name=n, file=n, tol=eps) for n in ("twice.stl", "half.stl", "hole.ply"))
    rubric = _write_rubric(tmp_path, tests)
    result = run_main("grade", str(rubric), str(tmp_path), "--json", str(tmp_path / "r.json"))
    assert result.status == 1, result.err
    out = {t["name"]: t for t in json.loads((tmp_path / "r.json").read_text())["tests"]}
    assert out["twice.stl"]["status"] == "failed" and out["half.stl"]["status"] == "passed"
    for name, shift in (("twice.stl", 2 * eps), ("half.stl", eps / 2)):
        measured = out[name]["extra_data"]["two_sided_distance"]
        assert shift - 1e-9 <= measured <= shift + eps / 20, (name, measured)
    assert out["half.stl"]["extra_data"]["watertight"] and out["half.stl"]["extra_data"]["convex"]
    assert out["half.stl"]["extra_data"]["euler_characteristic"] == 2
    v = out["half.stl"]["extra_data"]["volume"]
    assert v == pytest.approx(body.volume(), rel=1e-3)  # a translate keeps the volume
    assert out["hole.ply"]["status"] == "failed" and "not watertight" in out["hole.ply"]["output"]


def test_distance_to_the_body_agrees_with_closed_forms():
    """Within the stand-in polyhedron's 1e-5: below the base's interior, |z|; beyond the
    base rim along the radius in z = 0, the gap to the rim; on the apex's side of the cut
    along the axis, the distance to the cut plane; inside near the side, the distance to
    the cone's generatrix."""
    body = body_of(Scene.default().updated({"body.a": 1.0, "body.b": 1.0, "body.plane": [0.0, 0.0, 1.0, -1.0]}))
    p = np.array([[0.1, 0.2, -0.3], [1.5, 0.0, 0.0], [0.0, 0.0, 1.25], [0.6, 0.0, 0.5]])
    d = distance_to_body(body, p)
    # The circular cone r = 1 - z/2 leans inwards, so (1.5, 0, 0) is nearest the rim point (1, 0, 0).
    assert d[0] == pytest.approx(0.3, abs=2e-5)
    assert d[1] == pytest.approx(0.5, abs=2e-5)
    assert d[2] == pytest.approx(0.25, abs=2e-5)
    # (0.6, 0, 0.5), inside: the side is (r(z) - 0.6) cos(alpha) away, tan(alpha) = 1/2,
    # nearer than the base and the cap (0.5 each).
    side = (1 - 0.5 / 2 - 0.6) * math.cos(math.atan(0.5))
    assert d[3] == pytest.approx(side, abs=2e-5)


def test_warmup_draws_every_kernel_key_interpolation_mode_and_term_view():
    """What `shadelab warmup` draws covers the scene schema's every choice: each kernel
    key (shading.models.KERNEL_KEYS) under each interpolation, each mode, each term view."""
    from shadelab.grade.warmup import warmup_scenes
    from shadelab.pipeline.frame import INTERPOLATIONS, MODES
    from shadelab.scene import SCHEMA
    from shadelab.shading.models import KERNEL_KEYS, kernel_key

    scenes = warmup_scenes()
    drawn = {(kernel_key(s.material()), s["render.shading"])
             for _, s, buffers in scenes if buffers}
    assert drawn == {(k, i) for k in KERNEL_KEYS for i in INTERPOLATIONS}
    assert {s["render.mode"] for _, s, _ in scenes} == set(MODES)
    assert {s["render.show"] for _, s, _ in scenes} == set(SCHEMA["render.show"].choices)
    assert any(s["render.ssaa"] > 1 and s["render.srgb"] for _, s, _ in scenes)
