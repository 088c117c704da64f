"""`shadelab render` and its frame record, through the console script."""
import json
import sys

import numpy as np
import pytest
from PIL import Image

from test_cli import SCRIPT, assert_user_error, run, run_script


@pytest.mark.slow  # seconds of work: left out of `make test-fast`
def test_render_writes_a_png_and_a_frame_record(tmp_path):
    out, record = tmp_path / "f.png", tmp_path / "f.json"
    r = run_script("render", "-o", str(out), "--frame-json", str(record),
            "--set", "render.width=160", "--set", "render.height=120", "--set", "tessellation.segments=20")
    assert r.returncode == 0, r.stderr
    img = np.asarray(Image.open(out).convert("RGB"))
    assert img.shape == (120, 160, 3)
    frame = json.loads(record.read_text())
    for key in ("width", "height", "model", "view", "projection", "eye", "light", "material", "render", "mesh"):
        assert key in frame
    for key in ("positions", "normals", "triangles", "polygons", "triangle_polygon"):
        assert key in frame["mesh"]
    assert frame["material"]["preset"] == "gold" and frame["material"]["roughness"] == 0.25
    assert len(frame["mesh"]["polygons"]) == 22 and len(frame["mesh"]["triangles"]) == 76

    # Reproduce the silhouette from the record alone: project the vertices with its matrices.
    m = np.array(frame["projection"]) @ np.array(frame["view"]) @ np.array(frame["model"])
    p = np.array(frame["mesh"]["positions"])
    clip = np.c_[p, np.ones(len(p))] @ m.T
    x = (clip[:, 0] / clip[:, 3] + 1) / 2 * frame["width"]
    y = (1 - clip[:, 1] / clip[:, 3]) / 2 * frame["height"]
    bg = np.round(np.array(frame["render"]["background"]) * 255)
    ys, xs = np.nonzero((np.abs(img - bg) > 1).any(axis=2))
    assert abs(xs.min() - x.min()) <= 1.5 and abs(xs.max() + 1 - x.max()) <= 1.5
    assert abs(ys.min() - y.min()) <= 1.5 and abs(ys.max() + 1 - y.max()) <= 1.5


def test_render_errors(tmp_path):
    assert_user_error(run("render", "-o", str(tmp_path / "x.jpg")), ".jpg", ".png")
    assert_user_error(run("render", "-o", str(tmp_path / "x.png"), "--set", "render.ssaa=9"), "render.ssaa")
    assert_user_error(run("render", "-o", str(tmp_path / "x.png"), "--set", "material.roughness=0"),
                      "material.roughness", "> 0")
    assert not list(tmp_path.iterdir())


def _first_runs_into_an_empty_cache(folder):
    """The processes test_first_ever_compile_says_so reads: a first render into an empty
    cache, a second one, then the notice's own probe. Started with the session (conftest.py).
    A wireframe frame: it compiles the stages without the shading kernels (the say-so does
    not depend on which kernels): 24 s here against 32 for the default frame."""
    import os
    import subprocess

    env = dict(os.environ, NUMBA_CACHE_DIR=str(folder / "cache"))
    frame = ["--set", "render.width=32", "--set", "render.height=24", "--set", "render.mode=wireframe"]
    renders = [subprocess.run([SCRIPT, "render", "-o", str(folder / name), *frame], env=env, capture_output=True,
                              text=True, timeout=600) for name in ("a.png", "b.png")]
    # Quiet however long loading takes (on a busy machine it took 1.5-2.5 s, more than the
    # notice's delay): loading the cached kernels is not compiling; a real compile is.
    # Kernels cached on disk (a module file: numba caches nothing made by -c or a lambda),
    # and an uncached one, which is compiled on every run and so must not say "first run only".
    (folder / "probe_kernels.py").write_text(
        "from numba import njit\n"
        + "".join(f"@njit(cache=True)\ndef {name}(x):\n    return x {op}\n" for name, op in
                  (("plus_one", "+ 1"), ("twice", "* 2"), ("thrice", "* 3"))))
    probe = ("import sys\n"
             f"sys.path.insert(0, {str(folder)!r})\n"
             "from numba import njit\n"
             "from probe_kernels import plus_one, twice, thrice\n"
             "from shadelab import Scene\n"
             "from shadelab.pipeline import renderer\n"
             "notice = renderer._CompileNotice(delay=3600.0)\n"
             "renderer.Renderer().render(Scene.default().updated({'render.width': 32, 'render.height': 24,\n"
             "                                                    'render.mode': 'wireframe'}))\n"
             "loaded = notice.compiled\n"
             "njit(lambda x: x + 1)(1)\n"
             "uncached = notice.compiled\n"
             "plus_one(1)\n"
             "print(loaded, uncached, notice.compiled)\n"
             "notice.stop()\n"
             # A compile that starts after the delay has passed is announced then, once.
             "import time\n"
             "late = renderer._CompileNotice(delay=0.0)\n"
             "time.sleep(0.1)\n"
             "twice(3)\n"
             "thrice(3)\n"
             "late.stop()\n")
    return renders + [subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True,
                                     timeout=600)]


@pytest.mark.slow  # every kernel compiled into an empty cache
@pytest.mark.early(job=_first_runs_into_an_empty_cache)
def test_first_ever_compile_says_so(early):
    """With an empty kernel cache the first frame compiles for a while, and says so."""
    first, second, probe = early
    assert first.returncode == 0, first.stderr
    assert "compiling the rendering kernels" in first.stderr
    # The second process finds them cached and is quiet.
    assert second.returncode == 0 and second.stderr == ""
    assert probe.returncode == 0 and probe.stdout.split() == ["False", "False", "True"], probe.stdout + probe.stderr
    assert probe.stderr.count("compiling the rendering kernels") == 1, probe.stderr
