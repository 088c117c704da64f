"""`shadelab render` and its frame record; its compile notice through the console script."""
import json

import numpy as np
import pytest
from PIL import Image

from cold_cache import first_frames_into_an_empty_cache
from test_cli import assert_user_error, run


@pytest.mark.slow  # a frame and its record: left out of `make test-fast`
def test_render_writes_a_png_and_a_frame_record(tmp_path):
    """In this process (test_cli.run: the command's main, as the console script runs it;
    the console script itself renders in test_first_ever_compile_says_so's step)."""
    out, record = tmp_path / "f.png", tmp_path / "f.json"
    r = run("render", "-o", str(out), "--frame-json", str(record),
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


@pytest.mark.slow  # processes that compile kernels into a cache of their own
@pytest.mark.early(job=first_frames_into_an_empty_cache)
def test_first_ever_compile_says_so(early):
    """A first frame whose kernels are not in the cache compiles for a while, and says
    so: tests/cold_cache.py's third step, ``shadelab render`` of a wireframe frame into its
    cache, filled from empty by shaded frames only (the line kernels are compiled there)."""
    first, second, probe = early["notice"]
    assert first.returncode == 0, first.stderr
    assert "compiling the rendering kernels" in first.stderr
    # The second process finds them cached and is quiet.
    assert second.returncode == 0 and second.stderr == ""
    assert probe.returncode == 0 and probe.stdout.split() == ["False", "False", "True"], probe.stdout + probe.stderr
    assert probe.stderr.count("compiling the rendering kernels") == 1, probe.stderr
