"""plot lobe, plot albedo and compare through the console script: files, JSON, errors,
and the compare numbers recomputed from two `shadelab render` outputs."""
import json
import math
from types import SimpleNamespace

import flip_evaluator
import numpy as np
import pytest
from PIL import Image
from skimage.color import deltaE_ciede2000, rgb2lab

from shadelab.cli import main

from test_cli import assert_user_error, run

SMALL = ["--set", "render.width=96", "--set", "render.height=72", "--set", "tessellation.segments=24"]


def strict_json(text):
    def refuse(name):
        raise ValueError(f"non-strict JSON constant {name}")
    return json.loads(text, parse_constant=refuse)


def render(tmp_path, name, *sets):
    out = tmp_path / name
    r = run("render", "-o", str(out), *SMALL, *sets)
    assert r.returncode == 0, r.stderr
    return np.asarray(Image.open(out).convert("RGB"))


@pytest.mark.slow  # seconds of work: left out of `make test-fast`
@pytest.mark.parametrize("b", [["material.model=blinn_phong"], ["material.roughness=0.6", "light.position=[2,1,3]"]])
def test_compare_numbers_equal_those_recomputed_from_two_renders(tmp_path, b):
    sets_b = [a for x in b for a in ("--set", x)]
    a_img = render(tmp_path, "a.png", "--set", "material.model=phong")
    b_img = render(tmp_path, "b.png", "--set", "material.model=phong", *sets_b)
    r = run("compare", "-o", str(tmp_path / "cmp.png"), "--json", *SMALL, "--set", "material.model=phong",
            *[a for x in b for a in ("--b", x)])
    assert r.returncode == 0, r.stderr
    got = strict_json(r.stdout)
    assert set(got) == {"psnr", "max_diff", "mean_diff", "delta_e_mean", "delta_e_max", "flip_mean",
                        "pixels_differing"}
    a, bb = a_img.astype(np.float64), b_img.astype(np.float64)
    d = np.abs(a - bb)
    assert got["psnr"] == pytest.approx(10 * math.log10(255 ** 2 / np.mean(d ** 2)), rel=1e-12)
    assert got["max_diff"] == d.max() and got["mean_diff"] == pytest.approx(d.max(axis=2).mean(), rel=1e-12)
    assert got["pixels_differing"] == int((d.max(axis=2) > 0).sum()) > 0
    de = deltaE_ciede2000(rgb2lab(a_img / 255.0), rgb2lab(b_img / 255.0))
    assert got["delta_e_mean"] == pytest.approx(de.mean(), rel=1e-9)
    assert got["delta_e_max"] == pytest.approx(de.max(), rel=1e-9)
    _, flip_mean, _ = flip_evaluator.evaluate(a_img.astype(np.float32) / 255, b_img.astype(np.float32) / 255,
                                              "LDR")
    assert got["flip_mean"] == pytest.approx(flip_mean, rel=1e-6)
    picture = np.asarray(Image.open(tmp_path / "cmp.png").convert("RGB"))
    assert picture.shape[1] >= 3 * 96  # A | B | difference side by side


@pytest.mark.slow  # seconds of work: left out of `make test-fast`
def test_compare_of_identical_images_reports_null_psnr(tmp_path):
    r = run("compare", "-o", str(tmp_path / "same.png"), "--json", *SMALL)
    assert r.returncode == 0, r.stderr
    got = strict_json(r.stdout)
    assert got["psnr"] is None and got["max_diff"] == got["pixels_differing"] == 0
    assert got["delta_e_max"] == got["flip_mean"] == 0.0
    r = run("compare", "-o", str(tmp_path / "same.png"), *SMALL)  # the human line says so too
    assert r.returncode == 0 and "identical" in r.stdout


@pytest.mark.slow  # seconds of work: left out of `make test-fast`
def test_compare_flip_map_and_svg(tmp_path):
    r = run("compare", "-o", str(tmp_path / "f.svg"), "--map", "flip", *SMALL, "--b", "material.model=phong")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "f.svg").read_text().lstrip().startswith("<?xml")


@pytest.mark.slow  # seconds of work: left out of `make test-fast`
def test_plot_lobe_json_and_files(tmp_path):
    r = run("plot", "lobe", "--json", "--models", "all", "--theta-l", "30", "-o", str(tmp_path / "l.pdf"),
            "--set", "material.normalization=physical")
    assert r.returncode == 0, r.stderr
    got = strict_json(r.stdout)
    assert got["theta_l"] == 30.0
    assert got["theta_v"][0] == -90.0 and got["theta_v"][-1] == 90.0
    assert list(got["S"]) == ["lambert", "phong", "blinn_phong", "cook_torrance/physical", "blinn_phong/b=4a"]
    assert all(len(v) == len(got["theta_v"]) for v in got["S"].values())
    i = got["theta_v"].index(30.0)
    assert got["S"]["phong"][i] == pytest.approx(1.0) and got["S"]["blinn_phong"][i] == pytest.approx(1.0)
    # The gold preset's a = 51.2: Blinn-Phong at b = 4a is as wide as Phong near the mirror
    # direction (both ~ exp(-a d^2 / 2) for a view d off it), Blinn-Phong at b = a twice as wide.
    a, d = 51.2, math.radians(6.0)
    j = got["theta_v"].index(36.0)
    assert got["S"]["phong"][j] == pytest.approx(math.cos(d) ** a)
    assert got["S"]["blinn_phong/b=4a"][j] == pytest.approx(math.cos(d / 2) ** (4 * a))
    assert got["S"]["blinn_phong/b=4a"][j] == pytest.approx(got["S"]["phong"][j], rel=0.01)
    k = got["theta_v"].index(50.0)  # 20 degrees off the mirror: b = a is ten times Phong's value
    assert got["S"]["blinn_phong"][k] == pytest.approx(math.cos(math.radians(10.0)) ** a)
    assert got["S"]["blinn_phong"][k] > 10 * got["S"]["phong"][k]
    assert (tmp_path / "l.pdf").read_bytes().startswith(b"%PDF")


@pytest.mark.slow  # seconds of work: left out of `make test-fast`
def test_plot_albedo_json_labels_and_png(tmp_path):
    out = tmp_path / "a.png"
    r = run("plot", "albedo", "--json", "-o", str(out))
    assert r.returncode == 0, r.stderr
    got = strict_json(r.stdout)
    assert list(got["albedo"]) == ["cook_torrance", "cook_torrance/physical"]
    assert got["theta_v"][0] == 0.0 and got["theta_v"][-1] == 89.5 and "Gauss-Legendre" in got["method"]
    assert Image.open(out).size[0] > 400


@pytest.mark.parametrize("args,words", [
    (["plot", "lobe", "-o", "x.jpg"], [".jpg", ".png", ".svg", ".pdf"]),
    (["plot", "lobe", "--json", "--theta-l", "90"], ["--theta-l", "90", "[0, 90)"]),
    (["plot", "lobe", "--json", "--theta-l", "nan"], ["--theta-l", "[0, 90)"]),
    (["plot", "lobe", "--json", "--theta-l", "x"], ["--theta-l", "x"]),
    (["plot", "albedo", "--json", "--models", "phong,torrance"], ["--models", "torrance", "blinn_phong"]),
    (["plot", "albedo"], ["-o", "--json"]),
    (["plot"], ["KIND"]),
    (["compare", "-o", "c.png", "--b", "nothing"], ["--b", "nothing", "section.key=value"]),
    (["compare", "-o", "c.png", "--b", "render.width=10"], ["render.width", "same size"]),
    (["compare", "-o", "c.png", "--b", "material.model=toon"], ["material.model", "toon", "blinn_phong"]),
    (["compare", "-o", "c.gif", "--b", "material.model=phong"], [".gif", ".png"]),
    (["compare", "-o", "c.png", "--map", "heat"], ["--map", "heat", "flip"]),
])
def test_bad_input_is_one_line_and_status_2(tmp_path, monkeypatch, capsys, args, words):
    # In-process (main() is what the console script calls): a dozen interpreter starts
    # with matplotlib and numba would cost more than the checks.
    monkeypatch.chdir(tmp_path)
    try:
        status = main(args)
    except SystemExit as e:  # argparse's own refusals
        status = e.code
    captured = capsys.readouterr()
    assert_user_error(SimpleNamespace(returncode=status, stderr=captured.err), *words)
    assert captured.out == "" and not any(tmp_path.iterdir())  # nothing written
