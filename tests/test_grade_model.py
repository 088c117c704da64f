"""shadelab grade with a model file as the submission (grade/model_test.py, issue 34): the
student's file drawn in the rubric's scene in place of the built-in model, and held
against the built-in model's picture and S.

The passing case is the example a student would write (examples/blinn_phong_model.py);
the failing ones are that file with one mistake made, each of which has a closed-form
consequence the test checks the grader's numbers against."""
import json
import math
import shutil
from pathlib import Path

import pytest
from inprocess import COMPILE_NOTICE, assert_clean, run_main

EXAMPLE = Path(__file__).parent.parent / "examples" / "blinn_phong_model.py"
B = 32.0

SCENE = """
[material]
model = "blinn_phong"
preset = "plastic_red"
blinn_shininess = 32.0
[light]
position = [2.5, 1.5, 2.0]
[camera]
distance = 4.2
[render]
width = 160
height = 120
"""

MODEL_TEST = """
[[test]]
name = "Blinn-Phong as a model file"
scene = "scene.toml"
submission = "{file}"
user = {{ b = {b} }}
points = 3
"""


def _grade(tmp_path: Path, source: str, b: float = B, extra: str = "") -> dict:
    (tmp_path / "scene.toml").write_text(SCENE)
    rubric = tmp_path / "rubric.toml"
    rubric.write_text('[grade]\ntitle = "t"\n' + MODEL_TEST.format(file="my_model.py", b=b) + extra)
    submission = tmp_path / "submission"
    submission.mkdir(exist_ok=True)
    (submission / "my_model.py").write_text(source)
    out = tmp_path / "results.json"
    result = run_main("grade", str(rubric), str(submission), "--json", str(out))
    assert result.status in (0, 1) and "Traceback" not in result.err, result.err
    assert result.err.replace(COMPILE_NOTICE, "", 1) == "", result.err
    data = json.loads(out.read_text())
    assert (result.status == 0) == (data["score"] == 3.0)
    return data["tests"][0]


def test_the_example_blinn_phong_file_passes_a_blinn_phong_rubric(tmp_path):
    test = _grade(tmp_path, EXAMPLE.read_text())
    assert test["score"] == 3.0, test["output"]
    assert test["output"].startswith("PASS: share of pixels beyond 1 levels inside the body 0 (<= 0)")
    extra = test["extra_data"]
    # The same pipeline draws both: S agrees to float32 rounding at every pixel of the body.
    assert extra["s_max_difference"] <= 1e-5 * extra["s_peak"] and extra["s_peak"] > 0.1


def test_a_wrong_exponent_fails_and_is_named_phongs_exponent_for_blinn(tmp_path):
    # S = max(0, n.h)^(b/4): Blinn-Phong drawn with a quarter of its exponent, which is the
    # known mistake phong_exponent_for_blinn (the variant draws blinn_shininess / 4).
    wrong = EXAMPLE.read_text().replace("return c ** b", "return c ** (b / 4.0)")
    assert wrong != EXAMPLE.read_text()
    test = _grade(tmp_path, wrong)
    out, extra = test["output"], test["extra_data"]
    assert test["score"] == 0.0 and out.startswith("FAIL"), out
    assert extra["closest_mistake"] == "phong_exponent_for_blinn", out
    assert extra["closest_mistake_distance"] < 0.05 < extra["reference_distance"], out
    # The worst pixel's numbers are the closed forms of its n.h: yours c^(b/4), the reference's c^b.
    at = extra["s_worst_pixel"]
    c = at["n_dot_h"]
    assert at["S"] == pytest.approx(c ** (B / 4), rel=1e-3, abs=1e-6)
    assert at["S_reference"] == pytest.approx(c ** B, rel=1e-3, abs=1e-6)
    assert f"yours {at['S']:.4g}, the reference's {at['S_reference']:.4g}" in out


def test_a_missing_clamp_fails_with_where_and_why(tmp_path):
    # No max(0, .): where n.h < 0 a non-integer power of a negative number is NaN.
    unclamped = EXAMPLE.read_text().replace("c = min(max(n_dot_h, 0.0), 1.0)", "c = n_dot_h")
    assert unclamped != EXAMPLE.read_text()
    test = _grade(tmp_path, unclamped, b=32.5)
    out = test["output"]
    assert test["score"] == 0.0 and out.startswith("FAIL"), out
    # The loader's check names the file, the line of S, and a direction where n.h < 0.
    line = next(i for i, text in enumerate(unclamped.splitlines(), 1) if text.startswith("def S("))
    assert out.startswith(f"FAIL: my_model.py:{line}: S returns nan at ") and "n.h = -" in out, out


def test_a_file_that_does_not_load_fails_with_its_line(tmp_path):
    broken = EXAMPLE.read_text().replace("return c ** b", "return c ** b)")
    line = next(i for i, text in enumerate(broken.splitlines(), 1) if text.strip() == "return c ** b)")
    test = _grade(tmp_path, broken)
    assert test["score"] == 0.0
    assert test["output"].startswith(f"FAIL: my_model.py:{line}: syntax error"), test["output"]


@pytest.mark.parametrize("extra, words", [
    ('user = { b = "x" }', "user.b = 'x': must be a finite number"),
    ("s_rtol = 2.0", "s_rtol = 2.0: must be a finite number >= 0 and <= 1"),
])
def test_bad_model_keys_are_one_line_and_status_2(tmp_path, extra, words):
    (tmp_path / "scene.toml").write_text(SCENE)
    rubric = tmp_path / "rubric.toml"
    rubric.write_text('[[test]]\nname = "a"\nscene = "scene.toml"\nsubmission = "m.py"\npoints = 1\n' + extra + "\n")
    result = run_main("grade", str(rubric), str(tmp_path))
    assert_clean(result)
    assert result.status == 2 and words in result.err, result.err


def test_model_keys_on_an_image_test_are_refused(tmp_path):
    (tmp_path / "scene.toml").write_text(SCENE)
    rubric = tmp_path / "rubric.toml"
    rubric.write_text('[[test]]\nname = "a"\nscene = "scene.toml"\nsubmission = "a.png"\npoints = 1\n'
                      "user = { b = 1.0 }\n")
    result = run_main("grade", str(rubric), str(tmp_path))
    assert result.status == 2 and "is for model tests" in result.err, result.err
