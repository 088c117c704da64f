"""A model file's frame redrawn by plain OpenGL from its frame record alone (issue #34, the
project's standard: the record holds everything needed to redraw the frame): the record's
source translated to GLSL (tests/gl_user_model.py), drawn on Mesa's llvmpipe and held
against shadelab's image at the thresholds the built-in models' records meet
(tests/test_llvmpipe_agreement.py, tests/test_report.py)."""
import json
import math
import shutil

import numpy as np
import pytest

from gl_user_model import FLOAT32_TINY, GLSLRefused, glsl_of, user_from_record
from test_llvmpipe_agreement import agreement_stats

from shadelab import Renderer, Scene
from shadelab.pipeline.frame_record import frame_record
from shadelab.usermodel.compiled import grid_directions

pytestmark = pytest.mark.slow  # OpenGL on llvmpipe beside shadelab

EXAMPLES = __import__("pathlib").Path(__file__).resolve().parents[1] / "examples"


# ---- the translator: GLSL evaluated by OpenGL against Python running the same source --------
_EVALUATE = """
#version 330
in vec4 dots;
out float value;
{glsl}
void main() {{ value = f_{name}(dots.x, dots.y, dots.z, dots.w{extra}); }}
"""


def _gl_values(source: str, name: str, extra: tuple, dots: np.ndarray) -> np.ndarray:
    """f_<name> of the translated source at (4, k) dot products, computed by OpenGL
    (transform feedback: one vertex a direction), float32."""
    import moderngl

    ctx = moderngl.create_standalone_context(backend="egl")
    try:
        ctx.framebuffer(color_attachments=[ctx.renderbuffer((1, 1))]).use()  # surfaceless EGL: none by default
        text = _EVALUATE.format(glsl=glsl_of(source), name=name, extra="".join(f", {x!r}" for x in extra))
        program = ctx.program(vertex_shader=text, varyings=["value"])
        data = ctx.buffer(np.ascontiguousarray(dots.T, np.float32).tobytes())
        out = ctx.buffer(reserve=4 * dots.shape[1])
        ctx.vertex_array(program, [(data, "4f", "dots")], skip_errors=True).transform(out, moderngl.POINTS, vertices=dots.shape[1])
        return np.frombuffer(out.read(), np.float32).astype(np.float64)
    finally:
        ctx.release()


def _python_values(source: str, name: str, extra: tuple, dots: np.ndarray) -> np.ndarray:
    namespace: dict = {}
    exec(compile(source, "<model>", "exec"), namespace)
    f = namespace[name]
    out = []
    for column in dots.T:
        try:
            out.append(float(f(*column, *extra)))
        except (ZeroDivisionError, OverflowError, ValueError):
            out.append(math.nan)
    return np.array(out)


def _close(gl, py, rel=3e-4):
    """float32 against float64: within ``rel`` of the value (or of 1e-6 near 0); the same
    NaN and inf."""
    finite = np.isfinite(py)
    assert np.array_equal(np.isnan(gl), np.isnan(py)) and np.array_equal(np.isinf(gl), np.isinf(py))
    bad = ~(np.abs(gl[finite] - py[finite]) <= rel * np.maximum(np.abs(py[finite]), 1e-6 / rel))
    assert not bad.any(), list(zip(gl[finite][bad][:5], py[finite][bad][:5]))


# Every construct of the subset, in one file: Python runs it, OpenGL runs its translation.
_SUBSET = '''
"""A file of every construct the translator takes."""
import math
from math import sqrt as root, pi

NAME = "subset"
PARAMETERS = {"k": (2.0, 0.0, 10.0, "a parameter")}
OFFSET = 0.25
SCALE = -3


def helper(x, y):
    if x > y:
        return x - y + y ** 2 + 1
    elif y == -1.0:
        return 0.5
    else:
        return y ** 2 + 1


def S(nl, nv, nh, vh, k):
    """docstring"""
    c = min(max(nh, 0.0), 1.0, 0.75)
    t = 0.0
    t += c * k
    t -= OFFSET
    flag = 0.1234 < nv <= 0.8765 and not nl < 0.0567
    u: float = (abs(nv) + 0.0123) % 0.3 + ((vh + 0.0123) // 0.25) * 0.01
    w = math.exp(-t) + math.log(1.0 + nl) + math.log(2.0 + nl, 3.0) + math.log10(2.0 + vh) + math.log2(2.0 + nh)
    w = w + math.atan2(nv, 1.0 + nl) + math.hypot(nl, nv) + math.copysign(1.5, nv) + root(nl + 1.0) + pi
    w = w + math.sin(nh) * math.cos(vh) + math.tanh(nv) + math.floor(k * nh + 0.0123) + math.ceil(nl)
    w = w + math.fabs(SCALE) + math.pow(c + 0.5, k) + (c + 0.5) ** k + (nv - 0.5) ** 3 + (nv - 0.5) ** 2.0 + float(3)
    if flag or nv > 0.9567:
        w = w * 2.0 if c > 0.5123 else w - helper(nl, nv)
    if nl:
        w += -u
    return w + helper(nh, vh) + max(u, t)
'''


def test_the_translation_computes_what_python_computes():
    """Every construct of the subset, evaluated by OpenGL over the grid the loader checks
    model files on (7,332 directions, n.v through 0 to -1), against Python itself running
    the same source in float64: within float32's rounding, the same NaN and inf."""
    dots = grid_directions()
    for k in (0.0, 2.0, 7.5):
        _close(_gl_values(_SUBSET, "S", (k,), dots), _python_values(_SUBSET, "S", (k,), dots))


@pytest.mark.parametrize("example, extra", [("blinn_phong_model.py", {"S": (51.2,)}),
                                            ("ward_model.py", {"S": (0.2, 1.0), "D": (0.2,), "F": (1.0,), "G": ()})])
def test_the_examples_translate_to_their_own_values(example, extra):
    """The two example files, S and their D, F, G, over the grid, against Python running
    the file; not where n.h is so near 0 (1e-17: rounding, where l = -v) that float32
    cannot hold (n.h)^4, and Ward's D is 0 / 0 in float32 (shadelab's float32 pass shows
    such a D as 0; its S is 0 there, n.v < 0)."""
    source = (EXAMPLES / example).read_text()
    dots = grid_directions()
    dots = dots[:, ~((dots[2] != 0) & (dots[2] ** 4 < FLOAT32_TINY))]
    for name, values in extra.items():
        _close(_gl_values(source, name, values, dots), _python_values(source, name, values, dots), rel=1e-3)


def test_pythons_power_special_cases():
    """x ** y as Python's float power where GLSL's pow is undefined (x <= 0, 0 ** 0)."""
    source = "def S(a, b, c, d):\n    return a ** b\n"
    x = np.array([0.0, 0.0, 0.0, -2.0, -2.0, -2.0, 1.0, 2.0, 0.5, -0.5])
    y = np.array([0.0, 2.5, -1.0, 3.0, 2.0, 0.5, 7.3, -1.5, 10.0, 4.0])
    dots = np.stack([x, y, np.zeros_like(x), np.zeros_like(x)])
    got = _gl_values(source, "S", (), dots)
    want = np.array([1.0, 0.0, math.inf, -8.0, 4.0, math.nan, 1.0, 2.0 ** -1.5, 0.5 ** 10, 0.0625])
    _close(got, want, rel=1e-5)


@pytest.mark.parametrize("text, line, what", [
    ("def S(a, b, c, d):\n    x = 0.0\n    while x < 1.0:\n        x += a\n    return x\n", 3, "while"),
    ("def S(a, b, c, d):\n    for i in range(3):\n        a += 1.0\n    return a\n", 2, "for"),
    ("def S(a, b, c, d):\n    return [a, b][0]\n", 2, "Subscript"),
    ("def S(a, b, c, d):\n    return helper(x=a)\n\ndef helper(x):\n    return x\n", 2, "keyword"),
    ("def S(a, b, c, d):\n    return S(a, b, c, d)\n", 1, "recursion"),
    ("def S(a, b, c, d):\n    return a + 'x'\n", 2, "numbers only"),
    ("def S(a, b, c, d):\n    return numpy.exp(a)\n", 2, "numpy.exp"),
    ("import numpy\n\ndef S(a, b, c, d):\n    return a\n", 1, "top-level import"),
    ("def S(a, b, c, d):\n    return math.erf(a)\n", 2, "math.erf"),
    ("def S(a, b, c, d, e=1.0):\n    return a\n", 1, "positional"),
    ("def S(a, b, c, d):\n    x = a > b\n    x = 1.0\n    return x\n", 1, "truth value"),
    ("def F(a, b, c, d):\n    return a\n", 0, "no function S"),
])
def test_what_is_not_translated_is_refused_with_its_line(text, line, what):
    with pytest.raises(GLSLRefused) as refused:
        glsl_of(text)
    assert refused.value.line == line and what in refused.value.what, str(refused.value)


# ---- the frame record of a model file's frame, drawn by OpenGL alone ----------------------------
CASES = [  # (example file, its parameters, a wrong value for the control, scene changes)
    ("blinn_phong_model.py", {"b": 20.0}, {"b": 5.0}, {}),
    ("blinn_phong_model.py", {"b": 8.0}, {"b": 32.0}, {"camera.projection": "orthographic",
                                                      "object.rotation": [-100.0, 30.0, 0.0]}),
    ("ward_model.py", {"alpha": 0.2, "rho_s": 1.0}, {"alpha": 0.4, "rho_s": 1.0}, {}),
    ("ward_model.py", {"alpha": 0.35, "rho_s": 0.6}, {"alpha": 0.35, "rho_s": 0.2},
     {"render.tonemap": "reinhard", "render.exposure": 1.0, "object.rotation": [-65.0, 15.0, -30.0]}),
    # the torus hull: per pixel, its tube's normal field (gl_reference's, set by UserModelGL too)
    ("blinn_phong_model.py", {"b": 20.0}, {"b": 5.0}, {"body.preset": "torus_hull", "tessellation.tolerance": 1e-2,
                                                      "tessellation.segments": None}),
]


@pytest.mark.parametrize("shading", ["phong", "gouraud", "flat"])
@pytest.mark.parametrize("example, values, wrong, changes", CASES,
                         ids=[f"{c[0].removesuffix('_model.py')}-{i}" for i, c in enumerate(CASES)])
def test_a_model_files_record_is_redrawn_by_opengl(tmp_path, example, values, wrong, changes, shading):
    """shadelab draws the scene with the model file (a copy, deleted before OpenGL draws:
    only the record is left), its record goes through JSON as --frame-json writes it, and
    OpenGL draws the record's source, translated, at the record's parameter values: PSNR
    at least 40 dB and 99.8% of the covered pixels within 3 levels, as the built-in models'
    records. Not a match any parameters would give: the record with one value changed
    (a four times wider Blinn-Phong lobe, Ward's alpha doubled, rho_s a third) misses."""
    model = tmp_path / example
    shutil.copy(EXAMPLES / example, model)
    scene = Scene.default().updated({
        "render.width": 240, "render.height": 180, "camera.distance": 3.5, "tessellation.segments": 32,
        "render.shading": shading, "material.model": "user", "material.user_model": str(model),
        **{f"material.user.{k}": v for k, v in values.items()}, **changes})
    r = Renderer()
    ours = r.render(scene)
    record = json.loads(json.dumps(frame_record(r.frame)))
    model.unlink()  # the record alone from here on
    assert record["model_file"]["sha256"] and {k: v["value"] for k, v in record["model_file"]["parameters"].items()} \
        == values
    gl, frame, mesh, options = user_from_record(record)
    gl.set_frame(frame, mesh, **options)
    background = record["render"]["background"]
    stats = agreement_stats(ours, gl.draw(background), background)
    assert stats["pixels"] > 0.15 * 240 * 180
    assert stats["psnr"] >= 40.0 and stats["within3"] >= 0.998, stats
    # Not a vacuous match: the specular term shows (the lit image differs from Lambert's).
    lambert = Renderer().render(scene.updated({"material.model": "lambert"}))
    plain = agreement_stats(ours, lambert, background)
    gl.set_frame(frame, mesh, **dict(options, parameters=wrong))
    control = agreement_stats(ours, gl.draw(background), background)
    assert plain["within3"] < 0.99, plain
    assert control["within3"] < 0.99, control
