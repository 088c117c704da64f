"""``shadelab report`` of a scene whose model is a model file (report/user_model.py, issue
34): every number equals what ``info``, ``render --frame-json``, ``probe``, ``plot`` and
``compare`` print for the same scene, the file's formula line, parameters and code are
shown, its row of the grid is drawn, and it is compared with the built-in model of its name."""
from __future__ import annotations

import base64
import html
import json
import re
import tomllib
from pathlib import Path

import pytest

from inprocess import assert_clean, run_main
from test_report import _json, _path, _png_array, _shown, _spans, _versions, cli_frames

EXAMPLE = Path(__file__).parent.parent / "examples" / "blinn_phong_model.py"
SCENE = ("--set", "render.width=120", "--set", "render.height=90", "--set", "material.model=user",
         "--set", f"material.user_model={EXAMPLE}", "--set", "material.user.b=40")

pytestmark = pytest.mark.slow  # a report draws about twenty frames: tens of seconds


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("report_user")


@pytest.fixture(scope="module")
def report(folder):
    path = folder / "report.html"
    result = run_main("report", *SCENE, "-o", str(path))
    assert_clean(result)
    assert result.status == 0, result.err
    return path.read_text("utf-8")


@pytest.fixture(scope="module")
def commands(folder):
    frame_json = folder / "frame.json"
    assert run_main("render", *SCENE, "-o", str(folder / "frame.png"), "--frame-json", str(frame_json)).status == 0
    return {
        "info": _json("info", *SCENE, "--json"),
        "frame": json.loads(frame_json.read_text()),
        "scene": tomllib.loads(run_main("scene", *SCENE).out),
        "lobe": _json("plot", "lobe", *SCENE, "--models", "all", "--json"),
        "albedo": _json("plot", "albedo", *SCENE, "--models", "all", "--json"),
        # The file against the built-in model of its NAME ("Blinn-Phong (model file)").
        "compare": _json("compare", *SCENE, "--b", "material.model=blinn_phong", "-o", str(folder / "cmp.png"),
                         "--json"),
    }


@pytest.fixture(scope="module")
def frames(report, folder):
    """`render --set KEYS --frame-json` of each picture's keys (test_report.cli_frames)."""
    return cli_frames(report, folder, SCENE)


def _expected(src: str, commands: dict, probes: dict, frames: dict):
    head, _, rest = src.partition(".")
    if head == "versions":
        return _versions()[rest]
    if head == "frames":  # a picture's own frame record (the grid's size)
        name, _, rest = rest.partition(".")
        return _path(frames[f"frame_{name}.json"]["record"], rest)
    if head == "scene":
        section, key = rest.split(".", 1)
        return commands["scene"][section][key]
    if head.startswith("probe["):
        return _path(probes[int(head[6:-1])], rest)
    return _path(commands[head], rest)


def test_every_number_is_the_commands_and_the_files_values_are_shown(report, commands, frames):
    nums = _spans(report).nums
    probes = {}
    for src, value, _ in nums:
        m = re.fullmatch(r"probe\[(\d+)\]\.pixel", src)
        if m:
            probes[int(m.group(1))] = _json("probe", *SCENE, "--pixel", f"{value[0]},{value[1]}", "--json")
    assert probes
    for src, value, text in nums:
        expected = _expected(src, commands, probes, frames)
        assert value == expected, (src, value, expected)
        # None: a term the file does not define (the probe's D, F, G of a file without them): a dash.
        assert text == ("—" if expected is None else _shown(expected, "en")), (src, text)
    sources = {src for src, _, _ in nums}
    # The file's parameter, as the frame record holds it (its value 40 given by --set).
    assert commands["frame"]["material"]["user"] == [["b", 40.0]]
    assert "frame.material.user[0][1]" in sources
    # The model file's own curves, as plot lobe / albedo --models all label them.
    user_curves = [k for k in commands["lobe"]["S"] if k.startswith("user")]
    assert user_curves and all(any(s.startswith(f"lobe.S.{k}[") for s in sources) for k in user_curves)
    assert any(s.startswith(f"albedo.albedo.{user_curves[0]}[") for s in sources)
    assert {f"compare.{k}" for k, v in commands["compare"].items() if v is not None} <= sources


def test_the_files_formula_parameters_and_code_are_in_the_report(report):
    text = html.unescape(re.sub(r"<[^>]+>", "", report))
    source = EXAMPLE.read_text()
    assert source.strip() in text  # the code section: the file as it is
    assert "S = max(0, n.h)^b" in text
    assert "Blinn-Phong exponent b in (n.h)^b" in text and "[0, 10000]" in text
    assert "Blinn-Phong (model file) against the built-in Blinn-Phong" in text
    # The compare command the report lists is the one this test ran.
    assert "--b material.model=blinn_phong -o compare.png --json" in text


def test_the_grid_has_the_files_row_drawn_as_render_draws_it(report, folder):
    images = _spans(report).images
    ours = _png_array(base64.b64decode(images["grid_user_phong"].split(",", 1)[1]))
    out = folder / "grid.png"
    assert run_main("render", *SCENE, "--set", "render.width=40", "--set", "render.height=30", "--set",
                    "render.shading=phong", "--set", "render.mode=shaded", "-o", str(out)).status == 0
    assert (ours == _png_array(out.read_bytes())).all()
