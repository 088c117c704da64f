"""The compile steps the viewer runs before its first frame (pipeline/warmup.py)."""
import json
import os
import subprocess
import sys

import pytest

from shadelab import Scene
from shadelab.pipeline.warmup import compile_steps

from cold_cache import first_frames_into_an_empty_cache

_PROBE = r"""
import json, sys
from shadelab import Scene
from shadelab.pipeline import Renderer
from shadelab.pipeline.warmup import cache_is_warm, cached_kernels, compile_steps
scene = Scene.default().updated(json.loads(sys.argv[1]))
renderer = Renderer()
for _, step in compile_steps(scene, renderer):
    step()
count = lambda: {k.py_func.__qualname__: len(k.signatures) for k in cached_kernels()}
after_steps = count()
# What the viewer then draws: full frames with the marker, refinements at 2 x 2 and 3 x 3.
renderer.render(scene, 160, 120, light_marker=True)
renderer.render(scene.updated({"render.ssaa": 3}), 160, 120, light_marker=True)
renderer.render_tile(scene.updated({"render.ssaa": 2}), 160, 120, (0, 32, 160, 64), 1.0)
print(json.dumps({"steps": after_steps, "frames": count(), "warm": cache_is_warm()}))
"""


def test_steps_come_in_the_order_a_first_frame_needs_them():
    names = [name for name, _ in compile_steps(Scene.default())]
    assert names == ["vertex stage, rasterizer and shading: cook-torrance, phong interpolation", "light marker",
                     "supersampling"]
    wire = [name for name, _ in compile_steps(Scene.default().updated({"render.mode": "wireframe"}))]
    assert wire == ["vertex stage, rasterizer and edges (wireframe)", "light marker", "supersampling"]
    both = [name for name, _ in compile_steps(Scene.default().updated({"render.mode": "shaded_edges",
                                                                        "render.shading": "gouraud"}))]
    assert both[:2] == ["vertex stage, rasterizer and shading: cook-torrance, gouraud interpolation",
                        "edges (shaded edges)"]


def test_every_step_draws_a_real_frame_through_render_frame(monkeypatch):
    """No hand replay of the stages: each step is one Renderer.render_frame of a tiny
    frame, and the steps' frames differ as their names say."""
    from shadelab.pipeline.renderer import Renderer

    seen = []
    real = Renderer.render_frame

    def spy(self, frame, request=None):
        seen.append((frame.width, frame.height, frame.settings.mode, frame.settings.ssaa, frame.light_marker))
        return real(self, frame, request) if request is not None else real(self, frame)

    monkeypatch.setattr(Renderer, "render_frame", spy)
    r = Renderer()
    for _, step in compile_steps(Scene.default().updated({"render.mode": "shaded_edges"}), r):
        step()
    assert seen == [(8, 6, "shaded", 1, 0.0), (8, 6, "shaded_edges", 1, 0.0), (8, 6, "shaded_edges", 1, 1.0),
                    (8, 6, "shaded_edges", 2, 1.0)]
    assert r.last.image.shape == (6, 8, 3)


@pytest.mark.parametrize("changes", [{}, {"render.mode": "shaded_edges", "render.shading": "gouraud",
                                          "material.model": "lambert", "render.srgb": True}])
@pytest.mark.slow  # a subprocess compiles the steps
def test_after_the_steps_the_viewers_frames_compile_nothing_more(changes):
    """In a fresh process (so nothing is compiled yet): every kernel signature the viewer's
    frames use was already made by the steps."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    r = subprocess.run([sys.executable, "-c", _PROBE, json.dumps(changes)], capture_output=True, text=True,
                       env=env, timeout=600)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out["frames"] == out["steps"]
    assert sum(out["steps"].values()) >= 5  # not vacuous: the top-level kernels are there
    assert out["warm"] is True  # this checkout's cache holds them now


@pytest.mark.slow  # a subprocess, in the empty cache of tests/cold_cache.py (its step 0)
@pytest.mark.early(job=first_frames_into_an_empty_cache)
def test_an_empty_cache_is_cold(early):
    r, files = early["cold"]
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "False"
    assert files == []  # asking compiled and cached nothing


@pytest.mark.slow  # processes that compile a first frame into an empty cache
@pytest.mark.early(job=first_frames_into_an_empty_cache)
def test_after_the_viewers_first_frame_the_cache_reads_warm(early):
    """The viewer's first frame (its steps, the supersampling left to later as the viewer
    leaves it) into a kernel cache that was empty (tests/cold_cache.py's step 4: after the
    companion's work and the other cold-cache readers' frames, none of which draws a torus
    or an instrument); then a new process asks cache_is_warm, as the next start does:
    True, or every start would begin a companion and show the first run's overlay (a
    kernel module the default body never draws, the torus hull's tube field, once made
    it False)."""
    r = early["viewer_first_frame"]
    assert r.returncode == 0, r.stderr
    r = early["warm_after"]
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "True"
