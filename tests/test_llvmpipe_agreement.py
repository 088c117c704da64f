"""shadelab and Mesa's llvmpipe (OpenGL through moderngl, the benchmark's yardstick) draw
the same frame: the same pixels covered and the same colours, to within a level."""
import numpy as np
import pytest

from gl_reference import GLReference

from shadelab import Renderer, Scene


@pytest.fixture(scope="module")
def gl():
    try:
        return GLReference()
    except Exception as e:  # say what is missing rather than skip
        pytest.fail(f"no OpenGL through EGL here (Mesa's libEGL and llvmpipe are needed): {e}")


def scene_of(width, height, segments, distance, k=0, **changes):
    return Scene.default().updated({
        "render.width": width, "render.height": height, "tessellation.segments": segments,
        "render.shading": "phong", "material.model": "cook_torrance", "render.cull": True,
        "camera.projection": "perspective", "camera.distance": distance, "render.mode": "shaded",
        "render.ssaa": 1, "render.srgb": False, "object.rotation": [-60.0 + 7.0 * k, 13.0 * k, 20.0 + 5.0 * k],
        **changes})


def agreement(ours, theirs, background):
    """Coverage IoU (a pixel differs from the background) and the mean difference in levels."""
    bg = np.round(np.asarray(background) * 255)
    a, b = (np.abs(ours.astype(int) - bg) > 0).any(axis=2), (np.abs(theirs.astype(int) - bg) > 0).any(axis=2)
    both = a & b
    mean = float(np.abs(ours.astype(float) - theirs.astype(float))[both].mean()) if both.any() else 0.0
    return (a & b).sum() / max(1, (a | b).sum()), mean


@pytest.mark.parametrize("segments, k", [(64, 0), (512, 3), (4096, 7)])
def test_same_frame_same_pixels(gl, segments, k):
    r = Renderer()
    scene = scene_of(320, 240, segments, 3.0, k)
    ours = r.render(scene)
    gl.set_frame(r.frame)
    iou, mean_diff = agreement(ours, gl.draw(scene["render.background"]), scene["render.background"])
    assert iou >= 0.999
    assert mean_diff < 1.0
    # Not a vacuous match: the body is there, lit, and fills a good part of the frame.
    covered = (r.framebuffer.vis_tri >= 0).mean()
    assert covered > 0.2 and ours.max() > 120  # the background is at most 36


@pytest.mark.parametrize("model, extra", [
    ("lambert", {}), ("phong", {}), ("blinn_phong", {}),
    ("cook_torrance", {"material.distribution": "ggx", "material.geometry": "smith",
                       "material.normalization": "physical", "material.fresnel": "schlick_vh"}),
    ("cook_torrance", {"material.distribution": "beckmann", "material.geometry": "smith",
                       "material.fresnel": "simple"})])
def test_every_model_agrees(gl, model, extra):
    r = Renderer()
    scene = scene_of(200, 150, 128, 3.0, **{"material.model": model, **extra})
    ours = r.render(scene)
    gl.set_frame(r.frame)
    iou, mean_diff = agreement(ours, gl.draw(scene["render.background"]), scene["render.background"])
    assert iou >= 0.999 and mean_diff < 1.0, model
