"""A lighting model written by the student in a Python file (issue #34, usermodel/).

The Blinn-Phong model file (examples/blinn_phong_model.py) is checked against the built-in
Blinn-Phong, an independent implementation of the same formula (shading/models.py
computes (n.h)^b without normalising h, through its own power function), and against
closed forms: S = max(0, n.h)^b from the directions by NumPy, A = 2 for S = 2 n.l,
Ward's D from the buffers' own n.h. Every error is read from the real CLI.
"""
from __future__ import annotations

import math
import shutil
import textwrap
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, strategies as st

from shadelab.cli import main
from shadelab.scene import Scene, SceneError

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
BLINN = EXAMPLES / "blinn_phong_model.py"
WARD = EXAMPLES / "ward_model.py"
SMALL = {"render.width": 160, "render.height": 120}
B = 51.2  # the gold preset's Blinn-Phong exponent: the built-in draws with it


def _user(path, **values):
    changes = {"material.model": "user", "material.user_model": str(path)}
    changes.update({f"material.user.{k}": v for k, v in values.items()})
    return changes


def _write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.write_text(textwrap.dedent(text))
    return path


# ---- the same formula as the built-in --------------------------------------------------------
@pytest.mark.parametrize("interpolation", ["flat", "gouraud", "phong"])
def test_blinn_phong_file_draws_as_the_builtin(renderer, interpolation):
    base = Scene.default().updated(SMALL | {"render.shading": interpolation})
    mine = renderer.render(base.updated(_user(BLINN, b=B))).astype(int)
    builtin = renderer.render(base.updated({"material.model": "blinn_phong"})).astype(int)
    assert np.abs(mine - builtin).max() <= 1  # one 8-bit level
    assert (mine != base["render.background"][0] * 255).any()  # a body was drawn (not two empty frames)


def test_blinn_phong_probe_equals_the_builtin(renderer):
    from shadelab.probe import probe_pixel

    base = Scene.default().updated(SMALL)
    records = []
    for changes in (_user(BLINN, b=B), {"material.model": "blinn_phong"}):
        scene = base.updated(changes)
        record, _ = probe_pixel(renderer, renderer.frame_for(scene), 80, 50)
        records.append(record)
    mine, builtin = records
    assert mine["hit"] and builtin["hit"]
    for key in ("n_dot_l", "n_dot_v", "n_dot_h", "v_dot_h", "S", "colour", "specular", "L", "V", "H"):
        # Per pixel both light in float32: the same within float32's rounding of a power of b.
        np.testing.assert_allclose(mine[key], builtin[key], rtol=2e-5, atol=1e-7, err_msg=key)
    assert mine["colour_8bit"] == builtin["colour_8bit"]
    assert mine["D"] is None and mine["F"] is None and mine["G"] is None  # the file defines none
    assert "max(0, n.h)^b" in mine["formulas"]["S"] and "blinn_phong_model.py:" in mine["formulas"]["S"]
    # S itself from the record's n.h: the file's formula, evaluated here independently.
    assert mine["S"] == pytest.approx(max(0.0, mine["n_dot_h"]) ** B, rel=1e-4)


def test_blinn_phong_lobe_equals_the_builtin():
    from shadelab.analysis import lobe

    mine = Scene.default().updated(_user(BLINN, b=B)).material()
    builtin = Scene.default().updated({"material.model": "blinn_phong"}).material()
    theta_v = lobe.theta_v_signed_grid(2.0)
    s_mine, s_builtin = lobe.lobe(mine, 30.0, theta_v), lobe.lobe(builtin, 30.0, theta_v)
    np.testing.assert_allclose(s_mine, s_builtin, rtol=1e-12, atol=1e-300)
    # and the closed form: h from l at -30 deg and v at theta_v in the plane, S = (n.h)^b.
    tl, tv = math.radians(30.0), np.radians(theta_v)
    hz = (math.cos(tl) + np.cos(tv)) / np.hypot(np.sin(tv) - math.sin(tl), math.cos(tl) + np.cos(tv))
    np.testing.assert_allclose(s_mine, np.maximum(hz, 0.0) ** B, rtol=1e-12)


@pytest.mark.slow  # compiles the albedo quadrature again over the file's S (10-20 s on the busy VM)
def test_blinn_phong_albedo_equals_the_builtin():
    from shadelab.analysis import albedo

    mine = Scene.default().updated(_user(BLINN, b=B)).material()
    builtin = Scene.default().updated({"material.model": "blinn_phong"}).material()
    theta = np.array([0.0, 30.0, 60.0, 85.0, 89.5])
    # The quadrature's panels start from the lobe width, estimated for a file (0.1405 rad,
    # the built-in's 1 / sqrt(b) = 0.1398): both within 2.1e-5 of the integral.
    np.testing.assert_allclose(albedo.albedo(mine, theta), albedo.albedo(builtin, theta), atol=1e-8)


def test_the_plots_quadrature_is_one_for_every_model_file_and_a_new_text_compiles_only_its_s(tmp_path):
    """The albedo kernel over a file's S (usermodel/analysis.py) is one copy for every
    model file, which calls the file's S through its C function's address: cached on disk
    under a key of its own, no model's. Another text (here the Blinn-Phong file with its
    exponent written otherwise) compiles its functions and its S's C function, and no
    part of the quadrature; its albedo is the built-in Blinn-Phong's."""
    from shadelab.analysis import albedo
    from shadelab.usermodel import analysis, disk_cache
    from shadelab.usermodel.shader import compiled_for

    import uuid

    other = tmp_path / "other_text.py"  # a text no run has compiled before (not in the model cache)
    other.write_text(BLINN.read_text().replace("** b", "** (b + 0.0)") + f"# {uuid.uuid4()}\n")
    assert other.read_text() != BLINN.read_text()
    example, edited = (Scene.default().updated(_user(p, b=B)).material() for p in (BLINN, other))
    theta = [0.0, 45.0, 80.0]
    albedo.albedo(example, theta)
    through = analysis._MADE[albedo._albedo_kernel]
    locator = through._cache._impl.locator  # an uncached dispatcher has a NullCache, without _impl
    assert isinstance(locator, disk_cache.ModelFileLocator)
    assert locator.get_cache_path() == str(disk_cache.cache_root() / disk_cache.cache_key(analysis._THROUGH))
    with _CompileEvents() as seen:
        got = albedo.albedo(edited, theta)
    assert analysis._MADE[albedo._albedo_kernel] is through
    digest = compiled_for(edited).source.model.digest[:16]
    assert seen and all(module.startswith(f"shadelab_user_model_{digest}") for module, _ in seen), seen
    assert not {name for _, name in seen} & {"_albedo_kernel", "_phi_integral", "_phi_panel"}, seen
    assert ("f64", "s_entry") in compiled_for(edited).compiled_kernels()
    builtin = Scene.default().updated({"material.model": "blinn_phong", "material.blinn_shininess": B}).material()
    np.testing.assert_allclose(got, albedo.albedo(builtin, theta), atol=1e-8)


def test_the_plots_refuse_a_block_that_is_not_their_texts():
    """A plot's block and its S are read from the file separately: a block of another
    length (the file edited in between) is refused, not read past (S reads its parameters
    by index, unchecked)."""
    from shadelab.analysis.factor import _s_rows
    from shadelab.usermodel.analysis import analysis_params, user_kernel

    material = Scene.default().updated(_user(BLINN, b=B)).material()
    rows = user_kernel(_s_rows, material)
    params = analysis_params(material)
    l = v = np.array([[0.0, 0.0, 1.0]])
    out = np.zeros(1)
    rows(params, l, v, out)
    assert out[0] == 1.0  # n.h = 1: S = 1 ** b
    for wrong in (params[:-1], np.append(params, 2.0)):
        with pytest.raises(SceneError, match="changed while its plots were computed"):
            rows(wrong, l, v, out)


@pytest.mark.slow  # the albedo quadrature over the file's S (a full curve)
def test_an_albedo_over_one_is_flagged(tmp_path, capsys):
    import json

    path = _write(tmp_path, "twice.py", """
        PARAMETERS = {"k": (2.0, 0.0, 4.0, "how many times Lambert's cosine")}

        def S(n_dot_l, n_dot_v, n_dot_h, v_dot_h, k):
            return k * n_dot_l
    """)
    rc = main(["plot", "albedo", "--set", "material.model=user", "--set", f"material.user_model={path}", "--json"])
    assert rc == 0
    payload = json.loads(capsys.readouterr().out)
    (label,) = payload["albedo"]
    # (1/pi) * integral of k cos over the hemisphere = k, at every view angle.
    np.testing.assert_allclose(payload["albedo"][label], 2.0, atol=1e-4)
    assert payload["returns_more_than_it_receives"][label]["max"] == pytest.approx(2.0, abs=1e-4)
    rc = main(["plot", "albedo", "--set", "material.model=user", "--set", f"material.user_model={path}",
               "--set", "material.user.k=1", "--json"])
    payload = json.loads(capsys.readouterr().out)
    assert rc == 0 and payload["returns_more_than_it_receives"] == {}  # A = 1: all it receives, no more


def test_ward_terms_fill_the_buffers(renderer):
    alpha = 0.3
    scene = Scene.default().updated(SMALL | _user(WARD, alpha=alpha))
    buffers = renderer.render_frame(renderer.frame_for(scene), _buffers_request()).buffers
    mask = buffers["mask"]
    c = buffers["n_dot_h"][mask].astype(np.float64)
    d = buffers["D"][mask].astype(np.float64)
    lit = c > 0.2
    expected = np.exp(-(1 - c * c) / (c * c) / alpha ** 2) / (math.pi * alpha ** 2 * c ** 4)
    np.testing.assert_allclose(d[lit], expected[lit], rtol=1e-3, atol=1e-6)
    np.testing.assert_allclose(buffers["F"][mask], 1.0)  # rho_s's default
    for key in ("D", "F", "G", "S", "colour", "specular"):
        assert np.isfinite(buffers[key][mask]).all(), key


def _buffers_request():
    from shadelab.pipeline.renderer import FrameRequest

    return FrameRequest(buffers=True)


def _hole(limit: float) -> str:
    """S NaN where n.h > limit (one text for the tests that draw it at 0.995: compiled once)."""
    return f"""
        import math

        def S(n_dot_l, n_dot_v, n_dot_h, v_dot_h):
            return math.nan if n_dot_h > {limit} else max(n_dot_h, 0.0) ** 40
    """


def test_a_nan_draws_magenta_and_stays_out_of_the_buffers(renderer, tmp_path, monkeypatch):
    from shadelab.probe import probe_record
    from shadelab.usermodel.compiled import CompiledModel

    # The grid check would refuse this file; the pixels' own guard is what is tested.
    monkeypatch.setattr(CompiledModel, "check_directions", lambda self, values: None)
    path = _write(tmp_path, "hole.py", _hole(0.995))
    scene = Scene.default().updated(SMALL | _user(path))
    result = renderer.render_frame(renderer.frame_for(scene), _buffers_request())
    image, buffers = result.colour_image, result.buffers
    mask = buffers["mask"]
    magenta = np.all(image == (255, 0, 255), axis=-1) & mask
    assert magenta.any()
    assert not np.all(image == (255, 0, 255), axis=-1)[~mask].any()
    # Exactly where n.h > 0.995 (the float32 pass's own n.h, but for rounding at the edge).
    nh = buffers["n_dot_h"]
    assert magenta[nh > 0.9951].all() and not magenta[mask & (nh < 0.9949)].any()
    for key in ("S", "specular", "colour"):
        assert np.isfinite(buffers[key][mask]).all(), key
    assert (buffers["S"][magenta] == 0.0).all()
    y, x = np.argwhere(magenta)[0]
    assert "not finite" in probe_record(result, int(x), int(y))["error"]


_BANDS = """
    import math

    def S(n_dot_l, n_dot_v, n_dot_h, v_dot_h):
        if n_dot_h > 0.9:
            return math.nan
        if n_dot_h > 0.8:
            return math.inf
        if n_dot_h > 0.7:
            return -math.inf
        if n_dot_h > 0.6:
            return 1e35
        if n_dot_h > 0.5:
            return -1e35
        return max(n_dot_h, 0.0) ** 4
"""


def test_every_non_finite_s_draws_the_error_colour_and_no_finite_one_does(renderer, tmp_path, monkeypatch):
    """The row kernel finds a sample to mark by its colour alone (NaN where S is not finite):
    S NaN, +inf and -inf at a lit sample draw the error colour; a finite S, however large
    (1e35, capped) or negative, does not. In both precisions: float32 (the per-pixel pass's
    kernel) and float64 (flat polygons and Gouraud's vertices), with normals turned from
    the half vector so that n.h falls in each band of S."""
    from shadelab.shading.models import EYE, LIGHT
    from shadelab.usermodel.compiled import CompiledModel, ERROR_COLOUR

    monkeypatch.setattr(CompiledModel, "check_directions", lambda self, values: None)
    path = _write(tmp_path, "bands.py", _BANDS)
    shader = renderer.frame_for(Scene.default().updated(SMALL | _user(path))).shader
    light, eye = shader.params[LIGHT:LIGHT + 3], shader.params[EYE:EYE + 3]
    l, v = light / np.linalg.norm(light), eye / np.linalg.norm(eye)  # at the point 0
    h = (l + v) / np.linalg.norm(l + v)
    side = np.cross(h, np.cross(l, v))
    side /= np.linalg.norm(side)
    n_dot_h = np.array([0.95, 0.85, 0.75, 0.65, 0.55, 0.3, 0.99, 0.82, 0.72])
    normals = n_dot_h[:, None] * h + np.sqrt(1 - n_dot_h ** 2)[:, None] * side
    assert (normals @ l > 0).all()  # every sample lit
    bad = n_dot_h > 0.7
    error = np.array(ERROR_COLOUR)
    points = np.zeros_like(normals)
    wide = shader.lit_points(normals, points)  # (3, k) float64
    n32, p32 = np.ascontiguousarray(normals.T, np.float32), np.zeros((3, len(normals)), np.float32)
    narrow = np.empty_like(n32)
    shader.made.kernels32["lit_rows"](shader.single_params(np.zeros(3), 1.0), len(normals), n32, p32, narrow)
    for out in (wide, narrow):
        marked = np.all(out.T == error.astype(out.dtype), axis=1)
        assert (marked == bad).all(), (out.T, bad)
        assert np.isfinite(out).all()
        assert (out[:, n_dot_h == 0.65] > 1e20).all()  # the capped 1e35: lit, not an error
    # The terms' S row: 0 where S is not finite, +-S_MAX (as the colour's) for +-1e35; every row
    # finite but D, F and G, which a file without them leaves NaN (the buffers put 0 there).
    from shadelab.shading.models import S_MAX
    from shadelab.shading.term_kernel import N_TERM_ROWS, TERM_ROWS

    row = TERM_ROWS["S"][0]
    narrow_terms = np.empty((N_TERM_ROWS, len(normals)), np.float32)
    shader.made.kernels32["terms_rows"](shader.single_params(np.zeros(3), 1.0), len(normals), n32, p32, narrow_terms)
    kept = [r for r in range(N_TERM_ROWS) if r not in [TERM_ROWS[k][0] for k in ("D", "F", "G")]]
    for terms in (shader.term_points(normals, points), narrow_terms):
        assert np.isfinite(terms[kept]).all()
        expected = np.where(bad, 0.0, np.where(n_dot_h == 0.65, S_MAX, np.where(n_dot_h == 0.55, -S_MAX, 0.0)))
        plain = ~bad & (n_dot_h < 0.5)
        assert (terms[row][~plain] == expected[~plain].astype(terms.dtype)).all(), terms[row]


# ---- errors the student can act on, from the real CLI ------------------------------------------
_GOOD_S = """
    PARAMETERS = {"b": (32.0, 0.0, 10000.0, "exponent")}

    def S(n_dot_l, n_dot_v, n_dot_h, v_dot_h, b):
        return max(0.0, n_dot_h) ** b
"""
ERRORS = {
    "typo": ("""
        PARAMETERS = {"b": (32.0, 0.0, 10000.0, "exponent")}

        def S(n_dot_l, n_dot_v, n_dot_h, v_dot_h, b)
            return max(0.0, n_dot_h) ** b
    """, 4, "syntax error"),
    "not_compilable": ("""
        import math
        PARAMETERS = {"b": (32.0, 0.0, 10000.0, "exponent")}

        def S(n_dot_l, n_dot_v, n_dot_h, v_dot_h, b):
            c = max(0.0, n_dot_h)
            return math.powr(c, b)
    """, 7, "numba cannot compile S"),
    "not_typable": ("""
        PARAMETERS = {"b": (32.0, 0.0, 10000.0, "exponent")}

        def S(n_dot_l, n_dot_v, n_dot_h, v_dot_h, b):
            c = max(0.0, n_dot_h)
            return c + "1"
    """, 6, "numba cannot compile S"),
    "missing": ("""
        PARAMETERS = {"b": (32.0, 0.0, 10000.0, "exponent")}

        def specular(n_dot_l, n_dot_v, n_dot_h, v_dot_h, b):
            return max(0.0, n_dot_h) ** b
    """, 0, "no function S"),
    "unknown_parameter": ("""
        PARAMETERS = {"b": (32.0, 0.0, 10000.0, "exponent")}

        def S(n_dot_l, n_dot_v, n_dot_h, v_dot_h, shininess):
            return max(0.0, n_dot_h) ** shininess
    """, 4, "argument 'shininess' is not in PARAMETERS"),
    "too_few_arguments": ("""
        def S(n_dot_l, n_dot_h):
            return n_dot_h
    """, 2, "S takes 2 argument(s): it must take the four dot products"),
    "unused_parameter": ("""
        PARAMETERS = {"b": (32.0, 0.0, 10000.0, "exponent"), "m": (0.5, 0.0, 1.0, "roughness")}

        def S(n_dot_l, n_dot_v, n_dot_h, v_dot_h, b):
            return max(0.0, n_dot_h) ** b
    """, 2, "parameter 'm' is taken by none of S"),
    "nan_at_grazing": ("""
        import math
        PARAMETERS = {"b": (32.0, 0.0, 10000.0, "exponent")}

        def S(n_dot_l, n_dot_v, n_dot_h, v_dot_h, b):
            return max(0.0, n_dot_h) ** b / math.sqrt(n_dot_l - 0.001)
    """, 5, "S returns"),
    "lo_above_hi": ("""
        PARAMETERS = {
            "b": (32.0, 100.0, 10.0, "exponent"),
        }

        def S(n_dot_l, n_dot_v, n_dot_h, v_dot_h, b):
            return n_dot_h ** b
    """, 3, "lo = 100 > hi = 10"),
    "default_outside": ("""
        PARAMETERS = {"b": (-1.0, 0.0, 10.0, "exponent")}

        def S(n_dot_l, n_dot_v, n_dot_h, v_dot_h, b):
            return n_dot_h ** b
    """, 2, "default -1 outside [0, 10]"),
    "not_finite": ("""
        PARAMETERS = {"b": (1.0, 0.0, 1e999, "exponent")}

        def S(n_dot_l, n_dot_v, n_dot_h, v_dot_h, b):
            return n_dot_h ** b
    """, 2, "must be finite numbers"),
    "some_terms": ("""
        def D(n_dot_l, n_dot_v, n_dot_h, v_dot_h):
            return 1.0

        def S(n_dot_l, n_dot_v, n_dot_h, v_dot_h):
            return n_dot_h
    """, 2, "defines D but not F, G"),
    "returns_a_pair": ("""
        def S(n_dot_l, n_dot_v, n_dot_h, v_dot_h):
            return n_dot_h, n_dot_l
    """, 2, "S returns a UniTuple(float64 x 2): it must return one number"),
}


@pytest.mark.parametrize("case", sorted(ERRORS))
def test_each_error_is_one_line_naming_the_file_and_line(tmp_path, capsys, monkeypatch, case):
    text, line, reason = ERRORS[case]
    _write(tmp_path, f"{case}.py", text)
    monkeypatch.chdir(tmp_path)  # the student's folder: the file is named as they named it
    rc = main(["render", "--set", "material.model=user", "--set", f"material.user_model={case}.py",
               "--set", "render.width=16", "--set", "render.height=12", "-o", str(tmp_path / "out.png")])
    captured = capsys.readouterr()
    assert rc == 2
    (shown,) = captured.err.splitlines()  # one line: no traceback, no warning
    assert shown.startswith(f"shadelab: error: {case}.py:{line}: "), shown
    assert reason in shown, shown
    assert not (tmp_path / "out.png").exists()


def test_the_nan_message_names_a_direction_where_it_happens(tmp_path, capsys):
    import re

    text, _, _ = ERRORS["nan_at_grazing"]
    path = _write(tmp_path, "grazing.py", text)
    rc = main(["probe", "--set", "material.model=user", "--set", f"material.user_model={path}", "--pixel", "1,1"])
    assert rc == 2
    shown = capsys.readouterr().err
    nl, nv, nh = (float(re.search(rf"{k} = ([-0-9.e+]+)", shown).group(1)) for k in ("n.l", "n.v", "n.h"))
    # The direction named does make the formula's sqrt(n.l - 0.001) 0 or imaginary.
    assert nl > 0.0 and nl - 0.001 <= 0.0 and nv > 0.0 and -1.0 <= nh <= 1.0


def test_a_missing_file_and_a_folder(tmp_path, capsys):
    for target, reason in ((tmp_path / "nowhere.py", "no such model file"), (tmp_path, "is not a regular file")):
        rc = main(["scene", "--set", "material.model=user", "--set", f"material.user_model={target}"])
        (shown,) = capsys.readouterr().err.splitlines()
        assert rc == 2 and shown == f"shadelab: error: {target}:0: {reason}" + (
            " (a model file is a .py file)" if target == tmp_path else "")


def test_a_float32_literal_that_would_vanish_is_refused(tmp_path):
    from shadelab.usermodel import UserModelError, load_user_model

    path = _write(tmp_path, "tiny.py", """
        def S(n_dot_l, n_dot_v, n_dot_h, v_dot_h):
            return n_dot_h / max(n_dot_v, 1e-300)
    """)
    with pytest.raises(UserModelError) as error:
        load_user_model(path)
    assert error.value.line == 3 and "not a float32 number" in error.value.reason


# ---- the scene keys -------------------------------------------------------------------------------
def test_parameter_values_are_checked_against_the_file(tmp_path, capsys):
    rc = main(["scene", "--set", "material.model=user", "--set", f"material.user_model={BLINN}",
               "--set", "material.user.b=1e9"])
    (shown,) = capsys.readouterr().err.splitlines()
    assert rc == 2
    assert shown == "shadelab: error: material.user.b = 1000000000.0: must be a number in [0, 10000] " \
                    "(blinn_phong_model.py)"
    with pytest.raises(SceneError, match=r"material.user.q: not a parameter of \"blinn_phong_model.py\""):
        Scene.default().updated(_user(BLINN, q=1.0))


def test_the_model_file_is_named_from_the_scene_files_folder(tmp_path, monkeypatch):
    folder = tmp_path / "lab"
    folder.mkdir()
    shutil.copy(BLINN, folder / "mine.py")
    (folder / "scene.toml").write_text('[material]\nmodel = "user"\nuser_model = "mine.py"\n\n'
                                       '[material.user]\nb = 7.5\n')
    monkeypatch.chdir(tmp_path)  # not the scene's folder
    scene = Scene.load(folder / "scene.toml")
    material = scene.material()
    assert Path(material.user_model) == folder / "mine.py"
    assert material.user_values() == {"b": 7.5}
    assert Scene.from_dict(scene.to_dict()).material() == material  # the table round-trips
    # Another file drops the old file's values; the defaults of the new one apply.
    other = scene.updated({"material.user_model": str(WARD)}).material()
    assert other.user_values() == {"alpha": 0.2, "rho_s": 1.0}


@given(default=st.floats(allow_nan=False, allow_infinity=True, width=64),
       lo=st.floats(-1e6, 1e6), hi=st.floats(-1e6, 1e6), value=st.floats(-2e6, 2e6))
def test_parameter_ranges(tmp_path_factory, default, lo, hi, value):
    from shadelab.usermodel import UserModelError, load_user_model

    folder = tmp_path_factory.mktemp("ranges")
    path = folder / "m.py"
    shown = repr(default) if math.isfinite(default) else ("1e999" if default > 0 else "-1e999")  # a literal
    path.write_text(f'PARAMETERS = {{"p": ({shown}, {lo!r}, {hi!r}, "a parameter")}}\n\n'
                    "def S(n_dot_l, n_dot_v, n_dot_h, v_dot_h, p):\n    return p * n_dot_h\n")
    ok = math.isfinite(default) and lo <= default <= hi
    if not ok:
        with pytest.raises(UserModelError) as error:
            load_user_model(path, compile=False)
        assert error.value.line == 1 and "PARAMETERS['p']" in error.value.reason
        return
    (p,) = load_user_model(path, compile=False).parameters
    assert (p.default, p.lo, p.hi) == (default, lo, hi)
    changes = {"material.model": "user", "material.user_model": str(path), "material.user.p": value}
    if lo <= value <= hi:
        assert Scene.default().updated(changes).material().user_values() == {"p": value}
    else:
        with pytest.raises(SceneError, match=r"must be a number in \["):
            Scene.default().updated(changes)


# ---- the cache: by the file's digest -------------------------------------------------------------
def test_an_edit_recompiles_and_an_unchanged_file_does_not(tmp_path):
    from shadelab.usermodel import load_user_model
    from shadelab.usermodel.compiled import compiled_count, compiled_model
    from shadelab.usermodel.model_file import read_model_file

    path = _write(tmp_path, "m.py", _GOOD_S)
    first = load_user_model(path)
    count = compiled_count()
    assert load_user_model(path).digest == first.digest and compiled_count() == count  # unchanged: kept
    made = compiled_model(read_model_file(path))
    dots = np.array([[0.5], [0.5], [0.9], [0.8]])
    assert made.raw_values(np.zeros(38) + 32.0, dots)[0, 0] == pytest.approx(0.9 ** 32)
    path.write_text(path.read_text().replace("** b", "** (2 * b)"))
    second = load_user_model(path)
    assert second.digest != first.digest and compiled_count() == count + 1  # edited: compiled again
    made = compiled_model(read_model_file(path))
    assert made.raw_values(np.zeros(38) + 32.0, dots)[0, 0] == pytest.approx(0.9 ** 64)
    load_user_model(path)
    assert compiled_count() == count + 1


# Finite at the defaults and at every end of b's range, inf at b = 50 only (a scene's value).
_ONE_TEXT = """
    PARAMETERS = {"b": (32.0, 0.0, 100.0, "exponent")}

    def S(n_dot_l, n_dot_v, n_dot_h, v_dot_h, b):
        return max(n_dot_h, 0.0) ** b / (b - 50.0)
"""


class _CompileEvents:
    """numba's own compile events (numba.core.event: a real compile, not a load from the
    disk cache) of the functions of model texts, as (module, function) pairs."""

    def __init__(self):
        from numba.core import event

        outer = self

        class Listener(event.Listener):
            def on_start(self, ev):
                module = getattr(ev.data["dispatcher"].py_func, "__module__", "") or ""
                if module.startswith("shadelab_user_model_"):
                    outer.seen.append((module, ev.data["dispatcher"].py_func.__name__))

            def on_end(self, ev):
                pass

        self.seen: list = []
        self.listener = Listener()
        self.context = event.install_listener("numba:compile", self.listener)

    def __enter__(self):
        self.context.__enter__()
        return self.seen

    def __exit__(self, *exc):
        return self.context.__exit__(*exc)


def test_one_text_compiles_once_whatever_its_path_and_a_per_pixel_frame_needs_no_float64_row_kernel(
        renderer, tmp_path, capsys, monkeypatch):
    """A per-pixel frame of a model file has only the float32 lit kernel (and its C entry)
    and the grid check's raw_values compiled (numba's dispatchers hold no signature of the
    other float64 kernels); the same text at another path, under another name, compiles
    nothing more in this process (numba's compile events) and is the same compiled model,
    while every message names the path it was given from (here b = 50, where S is inf);
    a Gouraud frame then compiles the float64 lit kernel, and only it. (A fresh process
    with the same model cache loading a third path: the disk-cache test below.)"""
    from shadelab.usermodel.compiled import compiled_count, compiled_model
    from shadelab.usermodel.model_file import read_model_file

    first, second = tmp_path / "a" / "model.py", tmp_path / "b" / "another_name.py"
    for path in (first, second):
        path.parent.mkdir()
        path.write_text(textwrap.dedent(_ONE_TEXT))
    scene = Scene.default().updated(SMALL | {"render.shading": "phong"})
    renderer.render(scene.updated(_user(first)))
    made = compiled_model(read_model_file(first))
    compiled = made.compiled_kernels()
    assert {k for k in compiled if k[0] == "f64"} == {("f64", "raw_values")} and ("f32", "lit_entry") in compiled
    assert ("f32", "terms_entry") not in compiled and ("f32", "terms_rows") not in compiled
    count = compiled_count()
    with _CompileEvents() as seen:
        image = renderer.render(scene.updated(_user(second)))
        again = compiled_model(read_model_file(second))
    assert seen == [] and compiled_count() == count, seen
    assert again.model is made.model and again.source.model.path == second
    assert (image != renderer.render(scene.updated({"material.model": "lambert"}))).any()  # S drew something
    capsys.readouterr()  # the first frame's compile notice, where its compile took long enough to say so
    for path in (first, second):
        monkeypatch.chdir(path.parent)
        rc = main(["render", "--set", "material.model=user", "--set", f"material.user_model={path.name}",
                   "--set", "material.user.b=50", "--set", "render.width=8", "--set", "render.height=6",
                   "-o", str(tmp_path / "out.png")])
        err = capsys.readouterr().err
        (shown,) = err.splitlines() or [err]
        assert rc == 2 and shown.startswith(f"shadelab: error: {path.name}:4: S returns "), err
        assert "(b = 50)" in shown, shown
    assert compiled_count() == count
    with _CompileEvents() as seen:
        renderer.render(scene.updated(_user(second) | {"render.shading": "gouraud"}))
    assert {k for k in made.compiled_kernels() if k[0] == "f64"} == {("f64", "raw_values"), ("f64", "lit_rows")}
    assert {name for _, name in seen} <= {"lit_rows"}


# ---- the float32 power the per-pixel pass uses in place of libm's ---------------------------------
@given(x=st.one_of(st.floats(-20.0, 20.0), st.sampled_from([0.0, -0.0, 1.0, -1.0, -2.0, math.nan])),
       y=st.one_of(st.floats(-6.0, 6.0), st.integers(-6, 6).map(float), st.sampled_from([0.0, 0.5, math.nan])))
def test_the_float32_power_is_pythons_power(x, y):
    from shadelab.usermodel.fast import pow_f32

    got = float(pow_f32(np.float32(x), np.float32(y)))
    x32, y32 = float(np.float32(x)), float(np.float32(y))
    try:
        want = x32 ** y32
    except ZeroDivisionError:  # Python refuses 0 ** -1; numba's float power gives inf
        want = math.inf
    if isinstance(want, complex):  # a negative base, a fractional exponent
        want = math.nan
    if math.isnan(want):
        assert math.isnan(got)
    elif math.isinf(want) or abs(want) > 1e37 or (want != 0.0 and abs(want) < 1e-36):
        return  # beyond the polynomial's clamped range (2^-126 .. 2^127), as the built-in models
    else:
        # exp2(y log2 x): the error grows with |log2 of the result| (shading/fast_math.py)
        rel = 2e-6 * (1 + abs(math.log2(abs(want)))) if want else 0.0
        assert got == pytest.approx(want, rel=rel, abs=1e-30)


def test_the_written_scene_keeps_the_commented_material_keys_in_material():
    """to_toml writes the file's values inline (user = {b = 8}), so that a commented
    material key after them, uncommented by the student, is read as a material key and
    not as a parameter of the model file (which would be refused)."""
    import re
    import tomllib

    scene = Scene.default().updated({"material.model": "user",
                                     "material.user_model": str(EXAMPLES / "blinn_phong_model.py"),
                                     "material.user.b": 8.0})
    text = re.sub(r"^# (shininess = [^ ]+)  #.*$", r"\1", scene.to_toml(), flags=re.M)
    tables = tomllib.loads(text)
    assert tables["material"]["user"] == {"b": 8.0} and "shininess" in tables["material"]
    again = Scene.from_dict(tables)
    assert again["material.user"] == scene["material.user"] and again.material().user_values() == {"b": 8.0}


# ---- the float32 half vector the per-pixel pass uses ------------------------------------------------
def _unit(v):
    v = np.asarray(v, np.float64)
    return v / np.linalg.norm(v)


_DIRECTION = st.tuples(*[st.floats(-1.0, 1.0, allow_nan=False)] * 3).filter(lambda v: np.linalg.norm(v) > 1e-3)


@given(n=_DIRECTION, l=_DIRECTION, v=_DIRECTION)
def test_the_float32_half_vector_is_normalize_l_plus_v(n, l, v):
    """half_dots_f32 (1 / |l + v| as the CPU's reciprocal square root estimate and one
    Newton step) against h = (l + v) / |l + v| in float64 from the same float32 inputs:
    within 4 units of float32's last place of a unit vector (about 5e-7) for h, n.h, v.h;
    h = n where l = -v."""
    from shadelab.usermodel.fast import half_dots_f32

    n32, l32, v32 = (np.float32(_unit(x)) for x in (n, l, v))
    got = np.array(half_dots_f32(*n32, *l32, *v32), np.float64)
    s = l32.astype(np.float64) + v32.astype(np.float64)
    if np.linalg.norm(s) < 1e-3:  # near l = -v, float32's own sum is what counts: skip
        return
    h = s / np.linalg.norm(s)
    want = np.array([*h, np.dot(n32, h), np.dot(v32, h)])
    assert np.abs(got - want).max() < 4 * 2.0 ** -23 * (1 + 1e-3 / np.linalg.norm(s))
    opposite = half_dots_f32(*n32, *l32, *(-l32))
    assert np.allclose(opposite[:3], n32) and opposite[3] == 1.0


# ---- the disk cache: a second process loads, an edit compiles -----------------------------------------
_CACHE_PROBE = """
import sys
from shadelab.scene import Scene
from shadelab.pipeline.renderer import Renderer
from shadelab.usermodel.compiled import compiled_model
from shadelab.usermodel.model_file import read_model_file
paths = [p for p in sys.argv[1:] if p != "edit"]
for k, path in enumerate(paths):
    edited = "edit" in sys.argv and k == len(paths) - 1
    if edited:  # the file edited, then drawn again
        with open(path) as f:
            text = f.read()
        with open(path, "w") as f:
            f.write(text.replace("** b", "** (b + 1)"))
    scene = Scene.default().updated({"render.width": 24, "render.height": 16, "material.model": "user",
                                     "material.user_model": path})
    for shading in ("phong",) if edited else ("phong", "gouraud", "flat"):  # the edit: per pixel is enough
        Renderer().render(scene.updated({"render.shading": shading}))
    print(*compiled_model(read_model_file(path)).cache_counts(), flush=True)
"""


@pytest.mark.slow  # two processes, one compiling twice (seconds each)
def test_a_second_process_loads_the_model_from_disk_and_an_edit_compiles(tmp_path):
    """numba's own counts of each function's cache hits and misses, in fresh processes
    sharing one model cache folder: the first compiles everything (no hit); the second
    loads everything (no miss) from the same path and from a copy of the text in another
    folder under another name (the cache is the text's, not the path's); and after an
    edit of the file the second compiles it again (no hit for the new text)."""
    import os
    import subprocess
    import sys

    path = _write(tmp_path, "m.py", _GOOD_S)
    elsewhere = tmp_path / "elsewhere" / "renamed.py"
    elsewhere.parent.mkdir()
    elsewhere.write_text(path.read_text())
    env = dict(os.environ, SHADELAB_MODEL_CACHE_DIR=str(tmp_path / "cache"),
               PYTHONPATH=os.pathsep.join(p for p in sys.path if p))

    def counts(*paths, edit=False):
        done = subprocess.run([sys.executable, "-c", _CACHE_PROBE, *map(str, paths)] + (["edit"] if edit else []),
                              capture_output=True, text=True, env=env, timeout=600)
        assert done.returncode == 0, done.stderr
        return [tuple(int(x) for x in line.split()) for line in done.stdout.splitlines()[-len(paths):]]

    ((hits, misses),) = counts(path)
    assert hits == 0 and misses >= 6
    (at_path, at_copy, edited) = counts(path, elsewhere, path, edit=True)
    # loaded: S in float64 and float32, raw_values, the float64 lit_rows, the float32 lit
    # entry point (its kernels inside it)
    assert at_path[1] == 0 and at_path[0] >= 5, at_path
    assert at_copy == at_path  # the same compiled model: nothing more loaded, nothing compiled
    hits, misses = edited
    assert hits == 0 and misses >= 5, edited  # S in both precisions, raw_values, the lit kernels and entry
    assert len([p for p in (tmp_path / "cache").iterdir() if p.is_dir()]) == 2  # a folder per text


# ---- a function that never returns; the grid check at the ends of the ranges ------------------------
_ENDLESS = """
    PARAMETERS = {"b": (32.0, 1.0, 100.0, "exponent")}

    def S(n_dot_l, n_dot_v, n_dot_h, v_dot_h, b):
        x = n_dot_h
        while n_dot_l < 0.5:  # never ends once the light is below 60 degrees
            x = x + 1.0
        return max(0.0, x) ** b
"""


@pytest.mark.slow  # a process of its own (the check's thread spins until it exits), 2 s limit
def test_an_s_that_never_returns_is_one_error_line_naming_a_direction(tmp_path):
    """The CLI in a child process, with the check's limit at 1 s: exit 2 within the time,
    one line naming the file, S's line and the first direction of the grid with n.l < 0.5
    (the grid runs n.l from 1 down: 0.4); and the viewer's child check says the same (the
    two children share the suite's model cache: the second loads what the first compiled)."""
    import os
    import re
    import subprocess
    import sys
    import time

    from shadelab.top_level_check import run_top_level

    path = _write(tmp_path, "endless.py", _ENDLESS)
    env = dict(os.environ, SHADELAB_MODEL_CHECK_S="1", PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    start = time.monotonic()
    done = subprocess.run([sys.executable, "-c", "from shadelab.cli import main; raise SystemExit(main())", "render",
                           "--set", "material.model=user", "--set", "material.user_model=endless.py",
                           "-o", str(tmp_path / "out.png")], capture_output=True, text=True, env=env, cwd=tmp_path,
                          timeout=300)
    assert done.returncode == 2 and time.monotonic() - start < 290
    (shown,) = done.stderr.splitlines()
    assert re.fullmatch(r"shadelab: error: endless\.py:4: S did not return within 1 s at n\.l = 0\.4, n\.v = [-0-9.e]+, "
                        r"n\.h = [-0-9.e]+, v\.h = [-0-9.e]+ \(b = 32\): an endless loop\?", shown), shown
    assert not (tmp_path / "out.png").exists()
    os.environ["SHADELAB_MODEL_CHECK_S"] = "1"  # the child of run_top_level reads it
    try:
        reason = run_top_level(path, compile=True)
    finally:
        del os.environ["SHADELAB_MODEL_CHECK_S"]
    assert reason.startswith(f"{path}:4: S did not return within 1 s at n.l = 0.4"), reason


def test_the_grid_check_runs_at_each_parameters_ends(tmp_path, capsys, monkeypatch):
    """S = n.h ** (b - 1) / b is finite at the default b = 2 and at b's hi, but at b's lo
    (0) it divides by zero. S = n.h ** (1 - max(0, 1 - c) (b - 2)) has a positive exponent
    at the defaults, at each end of b or c alone, all at lo, all at hi and the corner b =
    lo, c = hi, but a negative one (inf where n.h = 0) at the corner b = hi, c = lo. Each
    message names the values."""
    import re

    path = _write(tmp_path, "ends.py", """
        PARAMETERS = {"b": (2.0, 0.0, 8.0, "b"), "c": (1.0, 0.5, 100.0, "c")}

        def S(n_dot_l, n_dot_v, n_dot_h, v_dot_h, b, c):
            return max(n_dot_h, 0.0) ** (b - 1.0) / b + c * 0.0
    """)
    monkeypatch.chdir(tmp_path)  # the file named short: the message is cut to one line's room
    render = ["render", "--set", "material.model=user", "--set", "material.user_model=ends.py", "--set",
              "render.width=8", "--set", "render.height=6", "-o", str(tmp_path / "out.png")]
    rc = main(render)
    shown = capsys.readouterr().err
    assert rc == 2 and "b = 0 (its lo)" in shown and ": S returns" in shown, shown
    path.write_text(path.read_text().replace("** (b - 1.0) / b + c * 0.0", "** (1.0 - max(0.0, 1.0 - c) * (b - 2.0))"))
    rc = main(render)
    shown = capsys.readouterr().err
    assert rc == 2 and not (tmp_path / "out.png").exists() and re.search(r"S returns inf at .*\(b = 8 \(its hi\), c = 0\.5 \(its lo\)\)", shown), shown


@pytest.mark.parametrize("interpolation", ["phong", "gouraud", "flat"])
def test_the_probe_notes_a_non_finite_s_in_every_interpolation(renderer, tmp_path, monkeypatch, interpolation):
    """S is NaN where n.h > T (0.995; flat 0.9: no face of the default tessellation turns
    nearer the half vector than n.h = 0.92). The probe's error note must be exactly where what lit
    the pixel had n.h > T: per pixel the pixel's own n.h, flat its face's (the buffers
    hold the face's values), Gouraud any of its triangle's vertices with a weight > 0 (the
    probe's vertex rows): judged from the n.h values, never from the colour. Pixels
    within 1e-4 of the edge are left out (float32 against float64 rounding)."""
    from shadelab.probe import probe_record
    from shadelab.usermodel.compiled import CompiledModel

    monkeypatch.setattr(CompiledModel, "check_directions", lambda self, values: None)
    limit = 0.9 if interpolation == "flat" else 0.995
    path = _write(tmp_path, "hole.py", _hole(limit))
    scene = Scene.default().updated({"render.width": 64, "render.height": 48, "render.shading": interpolation}
                                    | _user(path))
    result = renderer.render_frame(renderer.frame_for(scene), _buffers_request())
    mask, nh = result.buffers["mask"], result.buffers["n_dot_h"]
    noted = clear = 0
    for y, x in np.argwhere(mask & (nh > limit - 0.1)):
        record = probe_record(result, int(x), int(y))
        lit = [v for v in record["vertices"] if v["weight"] > 0.0] if interpolation == "gouraud" else [record]
        if any(abs(v["n_dot_h"] - limit) < 1e-4 for v in lit):
            continue
        want = any(v["n_dot_h"] > limit and v["n_dot_l"] > 0.0 for v in lit)
        assert ("error" in record) == want, (x, y, [v["n_dot_h"] for v in lit])
        noted += "error" in record
        clear += "error" not in record
    assert noted > 0 and clear > 0


def test_the_frame_record_holds_the_model_file_and_redraws_without_it(renderer, tmp_path):
    """The record (through JSON) of a frame of the Blinn-Phong file at b = 8: its sha256 is
    hashlib's of the file's bytes and of the recorded text, the values are the scene's (and
    the file's defaults for the rest), and the recorded text, written to another file once
    the original is gone, compiles to an S equal to max(0, n.h)^8 by NumPy over the grid."""
    import hashlib
    import json

    from shadelab.pipeline.frame_record import frame_record
    from shadelab.shading.models import N_PARAMS
    from shadelab.usermodel.compiled import compiled_model, grid_directions
    from shadelab.usermodel.model_file import read_model_file

    original = tmp_path / "mine.py"
    shutil.copy(BLINN, original)
    scene = Scene.default().updated(SMALL | _user(original, b=8.0))
    record = json.loads(json.dumps(frame_record(renderer.frame_for(scene))))
    entry = record["model_file"]
    assert entry["sha256"] == hashlib.sha256(original.read_bytes()).hexdigest()
    assert hashlib.sha256(entry["source"].encode("utf-8")).hexdigest() == entry["sha256"]
    assert entry["parameters"]["b"] == {"value": 8.0, "default": 32.0, "lo": 0.0, "hi": 10000.0}
    original.unlink()
    again = tmp_path / "from_record.py"
    again.write_text(entry["source"], encoding="utf-8")
    made = compiled_model(read_model_file(again))
    params = np.zeros(N_PARAMS + 1)
    params[N_PARAMS] = entry["parameters"]["b"]["value"]
    dots = grid_directions()
    s = made.raw_values(params, dots)[0]
    want = np.clip(dots[2], 0.0, 1.0) ** 8.0
    assert np.allclose(s, want, rtol=1e-12, atol=0.0)
    assert "model_file" not in frame_record(renderer.frame_for(Scene.default().updated(SMALL)))


def test_the_disk_cache_keeps_the_most_recently_used_folders(tmp_path, monkeypatch):
    """register() of a new key removes the least recently used key folders beyond
    MAX_MODELS (by their times, set here), and an existing key's folder is touched."""
    import os

    from shadelab.usermodel import disk_cache

    monkeypatch.setenv(disk_cache.ENV, str(tmp_path))
    monkeypatch.setattr(disk_cache, "MAX_MODELS", 3)
    for age, name in enumerate(["old", "older", "oldest"]):
        (tmp_path / name).mkdir()
        os.utime(tmp_path / name, (1e9 - age * 1e6, 1e9 - age * 1e6))
    digest = "0" * 64
    disk_cache.register("shadelab_user_model_test_a", digest)  # a new key: room made for it
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old", "older"]
    (tmp_path / disk_cache.cache_key(digest)).mkdir()
    os.utime(tmp_path / disk_cache.cache_key(digest), (1.0, 1.0))
    disk_cache.register("shadelab_user_model_test_a", digest)  # known: touched, nothing removed
    assert (tmp_path / disk_cache.cache_key(digest)).stat().st_mtime > 1e9
    assert len(list(tmp_path.iterdir())) == 3


# ---- Ctrl-C while a kernel never returns (a loop the grid check does not meet) ---------------
_LOOPS_OFF_GRID = """
    PARAMETERS = {"b": (32.0, 0.0, 100.0, "exponent")}

    def S(n_dot_l, n_dot_v, n_dot_h, v_dot_h, b):
        x = 0.0
        while 0.5 < n_dot_l < 0.6:  # the grid's n.l are 1, 0.95, 0.8, 0.6, 0.4, ...: never met there
            x += 1.0
        return max(n_dot_h, 0.0) ** b + x
"""

# The CLI in a child, saying "drawing" on stdout as the per-pixel pass starts (the frame's
# kernels then run the file's S at every pixel, and loop where 0.5 < n.l < 0.6). A tiny
# built-in frame first, so that the pass's kernels are compiled (or loaded) before: a
# compile after the line would take the Ctrl-C in Python, as it should, and the watcher
# would not be what ends the command.
_ANNOUNCED = """
import sys
from shadelab import Renderer, Scene
Renderer().render(Scene.default().updated({"render.width": 16, "render.height": 12, "render.shading": "phong"}))
import shadelab.pipeline.shade_pass as shade_pass
original = shade_pass.run_shared
def announced(*args):
    print("drawing", flush=True)
    return original(*args)
shade_pass.run_shared = announced
from shadelab.cli import main
raise SystemExit(main(sys.argv[1:]))
"""


@pytest.mark.slow  # a child process that compiles the file and then spins until Ctrl-C
def test_ctrl_c_ends_a_frame_whose_kernel_never_returns(tmp_path):
    """The grid check passes the file (it never tries 0.5 < n.l < 0.6), the frame then
    loops in the file's S inside the per-pixel kernel, where Python's own Ctrl-C handler
    never runs: SIGINT still ends the command, with status 130 and one line, and writes
    no image. Without the watcher (usermodel/interrupt.py) the child is still there at
    the end of the wait, and the test fails on it."""
    import os
    import signal
    import subprocess
    import sys

    from shadelab.usermodel.interrupt import GRACE_S, MESSAGE

    _write(tmp_path, "loops.py", _LOOPS_OFF_GRID)
    env = dict(os.environ, SHADELAB_MODEL_CACHE_DIR=str(tmp_path / "cache"),
               PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    child = subprocess.Popen([sys.executable, "-c", _ANNOUNCED, "render", "--set", "material.model=user",
                              "--set", "material.user_model=loops.py", "--set", "render.shading=phong",
                              "-o", str(tmp_path / "out.png")], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True, env=env, cwd=tmp_path)
    try:
        assert child.stdout.readline() == "drawing\n"
        # The pass's kernel is entered a few bytecodes after the line; then Ctrl-C.
        try:
            child.wait(1.0)
        except subprocess.TimeoutExpired:
            pass
        assert child.poll() is None, child.stderr.read()  # still in the loop
        child.send_signal(signal.SIGINT)
        status = child.wait(GRACE_S + 60)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
    assert status == 130
    lines = child.stderr.read().splitlines()  # the first frame's compile notice, then one line
    assert [x for x in lines if not x.startswith("shadelab: compiling the rendering kernels")] == [MESSAGE], lines
    assert not (tmp_path / "out.png").exists()
