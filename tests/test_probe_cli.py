"""`shadelab probe` and `shadelab render -o frame.npz`, through the console script."""
import json

import numpy as np
from PIL import Image

from shadelab.pipeline.buffers import BUFFER_KEYS, DEPTH_OFF_BODY, FLAG_KEYS, TERM_KEYS
from test_cli import assert_user_error, run

SMALL = ["--set", "render.width=80", "--set", "render.height=60", "--set", "tessellation.segments=20",
         "--set", "object.scale=1.6"]


def test_npz_holds_the_buffers_and_the_png_is_their_encoded_colour(tmp_path):
    r = run("render", "-o", str(tmp_path / "f.npz"), *SMALL)
    assert r.returncode == 0, r.stderr
    r = run("render", "-o", str(tmp_path / "f.png"), *SMALL)
    assert r.returncode == 0, r.stderr
    with np.load(tmp_path / "f.npz") as data:
        b = {k: data[k] for k in data.files}
    assert set(b) == set(BUFFER_KEYS) | set(FLAG_KEYS)
    assert b["has_terms"].dtype == bool and b["has_terms"].shape == () and b["has_terms"]  # Cook-Torrance
    assert b["mask"].shape == (60, 80) and b["mask"].dtype == bool
    assert b["triangle"].dtype == np.int32 and b["polygon"].dtype == np.int32
    assert all(b[k].dtype == np.float32 for k in BUFFER_KEYS[3:])
    assert b["colour"].shape == (60, 80, 3) and b["n_dot_l"].shape == (60, 80)
    # Finite in the file too (the default model has D, F and G): off the body depth is the
    # documented sentinel, and the body and the background are both in this frame.
    assert b["mask"].any() and not b["mask"].all()
    assert all(np.isfinite(b[k]).all() for k in BUFFER_KEYS[3:])
    assert (b["depth"][~b["mask"]] == DEPTH_OFF_BODY).all() and (b["depth"][b["mask"]] > 0).all()
    png = np.asarray(Image.open(tmp_path / "f.png").convert("RGB"))
    # linear output, no tone map: clamp, then x * 255 rounded to nearest
    encoded = (np.clip(b["colour"].astype(np.float64), 0, 1) * 255 + 0.5).astype(np.uint8)
    assert np.array_equal(encoded, png)
    assert not list(tmp_path.glob(".*tmp"))  # written atomically: no temporary left behind


def test_probe_json_matches_the_npz_and_the_png(tmp_path):
    run("render", "-o", str(tmp_path / "f.npz"), *SMALL)
    run("render", "-o", str(tmp_path / "f.png"), *SMALL)
    b = np.load(tmp_path / "f.npz")
    png = np.asarray(Image.open(tmp_path / "f.png").convert("RGB"))
    ys, xs = np.nonzero(b["mask"])
    x, y = int(xs[len(xs) // 2]), int(ys[len(ys) // 2])
    r = run("probe", "--pixel", f"{x},{y}", "--json", *SMALL)
    assert r.returncode == 0, r.stderr
    rec = json.loads(r.stdout)
    assert rec["hit"] is True and rec["pixel"] == [x, y]
    for key in BUFFER_KEYS[1:]:
        assert np.array_equal(np.asarray(rec[key], np.float32 if key not in ("triangle", "polygon") else np.int32),
                              b[key][y, x]), key
    assert rec["colour_8bit"] == png[y, x].tolist()
    for key in ("R", "theta_l", "theta_v", "theta_h", "theta_d", "formulas"):
        assert key in rec
    n, l = np.array(rec["normal"]), np.array(rec["L"])
    np.testing.assert_allclose(rec["R"], 2 * rec["n_dot_l"] * n - l, atol=1e-9)  # from the printed n.l
    assert abs(np.cos(np.radians(rec["theta_l"])) - rec["n_dot_l"]) < 1e-6
    assert abs(np.cos(np.radians(rec["theta_d"])) - np.dot(l, rec["H"])) < 1e-6
    assert abs(np.cos(np.radians(rec["theta_d"])) - rec["v_dot_h"]) < 1e-5  # l.h = v.h: h bisects them
    assert rec["formulas"]["D"].startswith("D = exp((c^2 - 1) / (m^2 c^2)) / (4 m^2 c^4)")  # the default


def test_at_ssaa_above_one_colour_8bit_is_the_one_sample_pixel_not_the_pngs(tmp_path):
    """The probe's numbers come from the one-sample pass its buffers were read from, and so
    does colour_8bit (docs/instruments.md): at render.ssaa = 3 it is the pixel of the
    one-sample image, where the PNG's averaged pixel differs (the silhouette, the highlight)."""
    three = ["--set", "render.ssaa=3"]
    for name, extra in (("one", []), ("three", three)):
        assert run("render", "-o", str(tmp_path / f"{name}.png"), *SMALL, *extra).returncode == 0
    assert run("render", "-o", str(tmp_path / "three.npz"), *SMALL, *three).returncode == 0
    one, png = (np.asarray(Image.open(tmp_path / f"{n}.png").convert("RGB")) for n in ("one", "three"))
    with np.load(tmp_path / "three.npz") as b:
        mask = b["mask"]
    ys, xs = np.nonzero(mask & (one != png).any(axis=-1))
    assert len(xs) > 0  # not vacuous: the averaged image differs somewhere on the body
    for x, y in list(zip(xs, ys))[::max(1, len(xs) // 3)][:3]:
        r = run("probe", "--pixel", f"{x},{y}", "--json", *SMALL, *three)
        assert r.returncode == 0, r.stderr
        rec = json.loads(r.stdout)
        assert rec["colour_8bit"] == one[y, x].tolist() != png[y, x].tolist()


def test_probe_off_the_body_says_only_so_and_json_has_no_nan():
    r = run("probe", "--pixel", "0,0", "--json", *SMALL)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout) == {"pixel": [0, 0], "hit": False}
    r = run("probe", "--pixel", "40,30", "--json", "--set", "material.model=phong", *SMALL)
    assert "NaN" not in r.stdout
    rec = json.loads(r.stdout)
    assert rec["hit"] and rec["D"] is None and rec["F"] is None and rec["G"] is None
    assert rec["formulas"]["S"].startswith("S = min(max(0, r.v), 1)^a")
    text = run("probe", "--pixel", "40,30", *SMALL).stdout
    assert "colour_8bit" in text and "formula S" in text


def test_npz_of_a_model_without_terms_is_finite_and_says_so(tmp_path):
    """Phong has no D, F, G: in the file they are 0 on every pixel (finite, like every
    buffer) and ``has_terms`` is false, so a reader can tell the 0 from a value."""
    r = run("render", "-o", str(tmp_path / "f.npz"), "--set", "material.model=phong", *SMALL)
    assert r.returncode == 0, r.stderr
    with np.load(tmp_path / "f.npz") as data:
        assert set(data.files) == set(BUFFER_KEYS) | set(FLAG_KEYS)
        assert data["has_terms"].shape == () and not data["has_terms"]
        assert all(np.isfinite(data[k]).all() for k in BUFFER_KEYS[3:])
        assert all((data[k] == 0.0).all() for k in TERM_KEYS)
        assert data["mask"].any() and (data["S"][data["mask"]] > 0).any()  # the body is there and lit


def test_bad_pixel_and_bad_term_view_are_user_errors(tmp_path):
    for bad in ("80,0", "-1,3", "3", "a,b", "1,2,3", "0,60"):
        assert_user_error(run("probe", f"--pixel={bad}", *SMALL), "--pixel", "0 <= X < 80")
    assert_user_error(run("render", "-o", str(tmp_path / "x.png"), "--set", "render.show=nope"), "render.show",
                      '"clipped"')
    assert_user_error(run("render", "-o", str(tmp_path / "x.npz"), "--set", "render.show_scale=cubic"),
                      "render.show_scale")
