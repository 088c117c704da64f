"""Fuzzing the command line (issue 9): random TOML text and bytes as scene files, random
``--set`` values of every type for every key (extremes included), and random valid scenes.

Every run must exit 0, or exit 2 with exactly one line ``shadelab: error: ...``; never a
traceback or a warning line, and an existing output file is unchanged unless the run
succeeded. Valid scenes give strict JSON (no NaN, no Infinity) with finite matrices.
Commands run in this process (``inprocess.run_main``); the subprocess cases (signals,
pipes, the display) are in test_hostile_io.py. SHADELAB_FUZZ_EXAMPLES sets how many
examples each test tries (the README gives the figures of a long run).
"""
import json
import math
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import event, given, settings, strategies as st

from conftest import valid_bodies
from inprocess import assert_clean, run_main
from shadelab.scene import LENGTH_MAX, LENGTH_MIN, SCHEMA, SECTIONS, WORLD_MAX

EXAMPLES = int(os.environ.get("SHADELAB_FUZZ_EXAMPLES", "40"))
fuzz = settings(max_examples=EXAMPLES, deadline=None)
CHEAP = ("--set", "tessellation.segments=8")  # last, so a random accuracy cannot make a run slow
OLD = b"an existing file that a failed run must leave alone"

# ---- TOML value text of every kind ----------------------------------------------------------
_specials = st.sampled_from([
    "0", "-0", "1", "-1", "3", "1.0", "-0.0", "0.5", "1e-30", "1e30", "9.99e-31", "1.01e30", "1e308", "-1e308",
    "5e-324", "2.2250738585072014e-308", "1.7976931348623157e308", "inf", "-inf", "nan", "+nan", "1e999",
    "16384", "16385", "268435456", "1000000", "1000001", "4294967297", "0x7fffffffffffffff", "0o777", "0b101",
    "1_000", "true", "false", '""', '"perspective"', '"gold"', "'phong'", "1979-05-27T07:32:00Z", "07:32:00",
    "{}", "{ x = 1 }", "[]", "[1, 2]", "[0, 0.3, 1, -1.2]", "[0, 0, 0, 0]", "[1e308, 1e308, 1e308]",
    "[1, 2, 3, 4, 5]", "[nan, 0, 0]", "[inf, 0, 0]", "[true, 1, 2]", '["a", "b", "c"]',
])
_ints = st.one_of(st.integers(), st.integers(10 ** 300, 10 ** 400), st.integers(-10 ** 400, -10 ** 300)).map(str)
_huge_digits = st.integers(4290, 4400).map(lambda n: "1" + "0" * n)
_floats = st.floats(allow_nan=True, allow_infinity=True).map(
    lambda x: "nan" if math.isnan(x) else ("inf" if x == math.inf else ("-inf" if x == -math.inf else repr(x))))
_strings = st.text(max_size=30).map(json.dumps)  # JSON escapes are TOML escapes, mostly
_bare = st.text(max_size=30)  # anything at all: TOML, a bare word, or neither
_deep = st.integers(1, 5000).map(lambda n: "[" * n + "]" * n)
_long_list = st.integers(0, 20000).map(lambda n: "[" + ", ".join(["0.5"] * n) + "]")
_scalar = st.one_of(_specials, _ints, _floats, _strings)
_arrays = st.lists(_scalar, max_size=6).map(lambda xs: "[" + ", ".join(xs) + "]")
_nested = st.lists(_arrays, max_size=3).map(lambda xs: "[" + ", ".join(xs) + "]")
VALUES = st.one_of(_specials, _ints, _floats, _strings, _bare, _arrays, _nested, _deep, _long_list, _huge_digits)
KEYS = st.one_of(st.sampled_from(sorted(SCHEMA)), st.sampled_from(["body.radius", "lights.x", "body", "body.",
                                                                   ".a", "a.b.c", "render.width.x"]),
                 st.text(max_size=12))


@st.composite
def edge_assignments(draw):
    """A schema key with a value at, just inside or just outside its range (most are
    accepted, unlike wholly random text), in TOML."""
    key = draw(st.sampled_from(sorted(SCHEMA.values(), key=lambda k: k.name)))
    if key.kind in ("float", "int"):
        lo = key.lo if key.lo is not None else -1e30
        hi = key.hi if key.hi is not None else 1e30
        edges = [lo, hi, lo * (1 + 1e-15) if lo else 1e-300, hi * (1 - 1e-15), math.nextafter(lo, -math.inf),
                 math.nextafter(hi, math.inf), math.sqrt(abs(lo * hi)) if lo > 0 else (lo + hi) / 2]
        x = draw(st.one_of(st.sampled_from(edges), st.floats(lo, hi)))
        text = str(int(x)) if key.kind == "int" and math.isfinite(x) and x == int(x) else repr(x)
        if key.kind == "int" and draw(st.booleans()):
            text = str(int(draw(st.sampled_from([lo, hi, lo - 1, hi + 1]))))
    elif key.kind == "enum":
        text = json.dumps(draw(st.one_of(st.sampled_from(key.choices), st.text(max_size=8))))
    elif key.kind == "bool":
        text = draw(st.sampled_from(["true", "false", "1", '"true"']))
    else:
        n = 4 if key.kind == "plane" else 3
        bound = key.bound if key.bound is not None else (1.0 if key.kind == "rgb" else 1e300)
        lo = 0.0 if key.kind in ("rgb", "rgb_hdr") else -bound
        xs = draw(st.lists(st.one_of(st.floats(lo, bound), st.sampled_from([lo, bound, 0.0, bound * 1.0000001])),
                           min_size=n, max_size=n))
        text = "[" + ", ".join(map(repr, xs)) + "]"
    return key.name, text


def _fresh_dir():
    return tempfile.mkdtemp(prefix="shadelab-fuzz-")


def _check(result, folder, outputs=()):
    """The run was clean; on failure every existing output is as it was; no stray files."""
    assert_clean(result)
    event(f"exit status {result.status}")  # --hypothesis-show-statistics shows the mix
    if result.status != 0:
        for name in outputs:
            with open(os.path.join(folder, name), "rb") as f:
                assert f.read() == OLD, name
    assert sorted(os.listdir(folder)) == sorted({"scene.toml", *outputs} & set(os.listdir(folder))), \
        os.listdir(folder)


def _strict_and_finite(text: str):
    data = json.loads(text, parse_constant=lambda c: (_ for _ in ()).throw(AssertionError(c)))
    for name in ("model", "view", "projection"):
        if name in data:
            assert np.isfinite(np.array(data[name], dtype=float)).all()
    return data


@pytest.mark.slow  # seconds of work: left out of `make test-fast`
@fuzz
@given(st.lists(st.one_of(st.tuples(KEYS, VALUES), edge_assignments()), min_size=1, max_size=4))
def test_random_set_values_for_every_key(assignments):
    sets = [a for name, value in assignments for a in ("--set", f"{name}={value}")]
    r = run_main("scene", *sets)
    assert_clean(r)
    event(f"scene: exit status {r.status}")
    r = run_main("info", "--json", *sets, *CHEAP)
    assert_clean(r)
    event(f"info: exit status {r.status}")
    if r.status == 0:
        _strict_and_finite(r.out)


def _as_tables(assignments):
    tables = {}
    for name, text in assignments:
        section, leaf = name.split(".", 1)
        tables.setdefault(section, {})[leaf] = text
    return [(section, list(items.items())) for section, items in tables.items()]


_random_tables = st.lists(st.tuples(
    st.one_of(st.sampled_from(SECTIONS), st.text(max_size=8)),
    st.lists(st.tuples(st.one_of(st.sampled_from(sorted({k.leaf for k in SCHEMA.values()})), st.text(max_size=8)),
                       VALUES), max_size=5)), max_size=5)
_edge_tables = st.lists(edge_assignments(), max_size=8).map(_as_tables)  # mostly valid documents


@pytest.mark.slow  # seconds of work: left out of `make test-fast`
@fuzz
@given(st.one_of(_random_tables, _edge_tables), st.sampled_from(["", "\ufeff", "\n\n", "# comment\n"]))
def test_random_toml_documents(tables, prefix):
    lines = [prefix]
    for section, items in tables:
        lines.append(f"[{section}]")
        lines.extend(f"{leaf} = {value}" for leaf, value in items)
    folder = _fresh_dir()
    try:
        path = os.path.join(folder, "scene.toml")
        with open(path, "w", encoding="utf-8", errors="surrogatepass") as f:
            f.write("\n".join(lines) + "\n")
        _check(run_main("scene", path), folder)
        out = os.path.join(folder, "out.ply")
        with open(out, "wb") as f:
            f.write(OLD)
        _check(run_main("mesh", path, "-o", out, *CHEAP), folder, ["out.ply"])
    finally:
        shutil.rmtree(folder)


@pytest.mark.slow  # seconds of work: left out of `make test-fast`
@fuzz
@given(st.one_of(st.binary(max_size=400),
                 st.tuples(st.integers(0, 200), st.binary(min_size=1, max_size=4)).map(
                     lambda t: (b"[body]\na = 1.5\n[render]\nwidth = 64\n" * 4)[:t[0]] + t[1]
                     + b"\nb = 0.6\n")))
def test_random_bytes_as_a_scene_file(data):
    folder = _fresh_dir()
    try:
        path = os.path.join(folder, "scene.toml")
        with open(path, "wb") as f:
            f.write(data)
        _check(run_main("scene", path), folder)
        r = run_main("info", path, "--json", *CHEAP)
        _check(r, folder)
    finally:
        shutil.rmtree(folder)


# ---- random valid scenes ---------------------------------------------------------------------
_lengths = st.floats(math.log10(LENGTH_MIN), math.log10(LENGTH_MAX)).map(lambda e: 10.0 ** e)
_vec = st.lists(st.floats(-LENGTH_MAX, LENGTH_MAX), min_size=3, max_size=3)
_unit3 = st.lists(st.floats(0, 1), min_size=3, max_size=3)


@st.composite
def valid_scenes(draw):
    a, b, h, plane = draw(valid_bodies())
    m = 10.0 ** draw(st.integers(-24, 24))  # the same body at another scale
    fields = {
        "body.a": a * m, "body.b": b * m, "body.height": h * m, "body.plane": [*plane[:3], plane[3] * m],
        "tessellation.segments": draw(st.integers(3, 40)),
        "object.rotation": draw(st.lists(st.floats(-1e6, 1e6), min_size=3, max_size=3)),
        # The body's world size (scale x its largest size) within the schema's WORLD_MAX.
        "object.scale": min(draw(_lengths), WORLD_MAX / (max(a, b, h) * m) * (1 - 1e-12)),
        "object.translation": draw(_vec),
        "camera.projection": draw(st.sampled_from(SCHEMA["camera.projection"].choices)),
        "camera.fov": draw(st.floats(1, 170)), "camera.distance": draw(_lengths),
        "light.position": draw(_vec),
        "light.ambient": draw(st.lists(st.floats(0, 1e30), min_size=3, max_size=3)),
        "light.diffuse": draw(_unit3), "light.specular": draw(_unit3),
        "material.preset": draw(st.sampled_from(SCHEMA["material.preset"].choices)),
        "material.model": draw(st.sampled_from(SCHEMA["material.model"].choices)),
        "material.shininess": draw(st.floats(0, 10000)), "material.roughness": draw(st.floats(1e-9, 1)),
        "material.f0": draw(st.floats(0, 1)), "material.distribution": draw(st.sampled_from(("beckmann", "ggx"))),
        "material.normalization": draw(st.sampled_from(("text", "physical"))),
        "render.shading": draw(st.sampled_from(("flat", "gouraud", "phong"))),
        "render.mode": draw(st.sampled_from(SCHEMA["render.mode"].choices)),
        "render.ssaa": draw(st.integers(1, 3)), "render.srgb": draw(st.booleans()),
        "render.tonemap": draw(st.sampled_from(SCHEMA["render.tonemap"].choices)),
        "render.side_interpolation": draw(st.sampled_from(SCHEMA["render.side_interpolation"].choices)),
        "render.exposure": draw(st.floats(-16, 16)),
        "render.cull": draw(st.booleans()),
        "render.width": draw(st.integers(1, 24)), "render.height": draw(st.integers(1, 24)),
        # Term views and their legends (issue 33): at these sizes the legend is burnt into
        # frames from 1 x 1 up.
        "render.show": draw(st.sampled_from(SCHEMA["render.show"].choices)),
        "render.show_scale": draw(st.sampled_from(SCHEMA["render.show_scale"].choices)),
        "render.legend": draw(st.booleans()),
    }
    if fields["material.model"] == "user":  # a model file (issue #34): the example with D, F and G
        fields["material.user_model"] = str(Path(__file__).resolve().parents[1] / "examples" / "ward_model.py")
    return fields


def _toml(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return repr(value)


@pytest.mark.slow  # seconds of work: left out of `make test-fast`
@fuzz
@given(valid_scenes(), st.sampled_from(["png", "npz"]))
def test_random_valid_scenes_give_strict_finite_frame_records(fields, kind):
    """Every valid scene renders (the image or, with -o frame.npz, the float buffers) with
    a strict, finite frame record: no NaN or infinity anywhere in any buffer (D, F, G are 0
    where the model has none, and has_terms says so), no warning, both files or neither."""
    folder = _fresh_dir()
    try:
        image, record = os.path.join(folder, f"out.{kind}"), os.path.join(folder, "out.json")
        for path in (image, record):
            with open(path, "wb") as f:
                f.write(OLD)
        sets = [a for name, value in fields.items() for a in ("--set", f"{name}={_toml(value)}")]
        r = run_main("render", "-o", image, "--frame-json", record, *sets)
        _check(r, folder, [f"out.{kind}", "out.json"])
        assert r.status == 0, r.err  # every value drawn is in range and the body is valid
        event(f"show {fields['render.show']}")
        with open(record, encoding="utf-8") as f:
            data = _strict_and_finite(f.read())
        assert 0 < data["camera"]["near"] < data["camera"]["far"]
        assert np.isfinite(np.array(data["mesh"]["positions"])).all()
        assert np.isfinite(np.array(data["mesh"]["normals"])).all()
        if kind == "npz":
            with np.load(image) as buffers:
                for key in buffers.files:
                    if buffers[key].dtype.kind != "f":
                        continue
                    assert np.isfinite(buffers[key]).all(), key
                # The example model file (ward_model.py) defines D, F and G.
                assert bool(buffers["has_terms"]) == (fields["material.model"] in ("cook_torrance", "user"))
                assert np.isfinite(buffers["colour"]).all()
    finally:
        shutil.rmtree(folder)
