"""shadelab and Mesa's llvmpipe (OpenGL through moderngl, the benchmark's yardstick) draw
the same frame: the same pixels covered and the same colours, to within a level."""
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

from bench_llvmpipe import base_scene, compare, rotation  # noqa: E402
from gl_reference import GLReference  # noqa: E402

from shadelab import Renderer  # noqa: E402


@pytest.fixture(scope="module")
def gl():
    try:
        return GLReference()
    except Exception as e:  # say what is missing rather than skip
        pytest.fail(f"no OpenGL through EGL here (Mesa's libEGL and llvmpipe are needed): {e}")


@pytest.mark.parametrize("segments, k", [(64, 0), (512, 3), (4096, 7)])
def test_same_frame_same_pixels(gl, segments, k):
    r = Renderer()
    scene = base_scene(320, 240, segments, 3.0).updated({"object.rotation": rotation(k)})
    ours = r.render(scene)
    gl.set_frame(r.frame, r.mesh)
    theirs = gl.draw(scene["render.background"])
    agreement = compare(ours, theirs, scene["render.background"])
    assert agreement["iou"] >= 0.999
    assert agreement["mean_diff"] < 1.0
    # Not a vacuous match: the body is there, lit, and fills a good part of the frame.
    covered = (r.framebuffer.vis_tri >= 0).mean()
    assert covered > 0.2 and ours.max() > 120  # the background is at most 36


def test_every_model_agrees(gl):
    r = Renderer()
    for model, extra in [("lambert", {}), ("phong", {}), ("blinn_phong", {}),
                         ("cook_torrance", {"material.distribution": "ggx", "material.geometry": "smith",
                                            "material.normalization": "physical", "material.fresnel": "schlick_vh"})]:
        scene = base_scene(200, 150, 128, 3.0).updated({"material.model": model, **extra})
        ours = r.render(scene)
        gl.set_frame(r.frame, r.mesh)
        agreement = compare(ours, gl.draw(scene["render.background"]), scene["render.background"])
        assert agreement["iou"] >= 0.999 and agreement["mean_diff"] < 1.0, model
