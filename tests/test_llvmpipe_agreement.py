"""shadelab and Mesa's llvmpipe (OpenGL through moderngl, the benchmark's yardstick) draw
the same frame: the same pixels covered and the same colours, to within a level."""
import json
import math
from types import SimpleNamespace

import numpy as np
import pytest

from gl_reference import GLReference, as_drawn, from_record

from shadelab import Renderer, Scene
from shadelab.pipeline.frame_record import frame_record

pytestmark = pytest.mark.slow  # OpenGL on llvmpipe beside shadelab, up to 4096 segments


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


# ---- the frame record drawn by OpenGL: the side's weighted normals reproduce the image -----

def agreement_stats(ours, theirs, background) -> dict:
    """PSNR (dB) and the share of pixels within 3 levels, over the pixels either image covers."""
    bg = np.round(np.asarray(background) * 255)
    covered = (np.abs(ours.astype(int) - bg) > 0).any(axis=2) | (np.abs(theirs.astype(int) - bg) > 0).any(axis=2)
    diff = ours[covered].astype(float) - theirs[covered].astype(float)
    mse = float((diff ** 2).mean())
    psnr = math.inf if mse == 0 else 10 * math.log10(255.0 ** 2 / mse)
    within = float((np.abs(diff).max(axis=1) <= 3).mean())
    return {"psnr": psnr, "within3": within, "pixels": int(covered.sum())}


RECORD_CASES = [  # (id, scene changes)
    ("default-cook-torrance-44", {"tessellation.segments": 44}),
    ("default-phong-16", {"tessellation.segments": 16, "material.model": "phong"}),
    ("wide-steep-blinn-11-ortho", {"body.a": 2.0, "body.b": 0.5, "body.plane": [0.3, 0.0, 1.0, -0.9],
                                   "tessellation.segments": 11, "material.model": "blinn_phong",
                                   "camera.projection": "orthographic", "object.rotation": [-100.0, 30.0, 0.0]}),
    ("tall-lambert-24", {"body.a": 0.6, "body.b": 0.9, "body.height": 4.0, "body.plane": [0.0, -0.4, 1.0, -2.5],
                         "tessellation.segments": 24, "material.model": "lambert",
                         "object.rotation": [-50.0, -20.0, 140.0]}),
    ("ggx-smith-physical-32-ortho", {"tessellation.segments": 32, "material.distribution": "ggx",
                                     "material.geometry": "smith", "material.normalization": "physical",
                                     "material.fresnel": "schlick_vh", "camera.projection": "orthographic",
                                     "object.rotation": [-80.0, 10.0, 60.0], "material.preset": "silver"}),
    ("plastic-phong-13-close", {"tessellation.segments": 13, "material.model": "phong",
                                "material.preset": "plastic_red", "camera.distance": 3.2,
                                "object.rotation": [-65.0, 15.0, -30.0], "light.position": [-1.0, 2.0, 2.0]}),
    ("triangle-side-phong-12", {"tessellation.segments": 12, "render.side_interpolation": "triangle",
                                "material.model": "phong", "object.rotation": [-80.0, 0.0, 20.0]}),
    ("reinhard-exposed-20", {"tessellation.segments": 20, "render.tonemap": "reinhard", "render.exposure": 1.5}),
    ("aces-blinn-28-ortho", {"tessellation.segments": 28, "render.tonemap": "aces", "render.exposure": 0.5,
                             "material.model": "blinn_phong", "camera.projection": "orthographic"}),
]


@pytest.mark.parametrize("changes", [c for _, c in RECORD_CASES], ids=[i for i, _ in RECORD_CASES])
def test_frame_record_drawn_by_opengl_matches(gl, changes):
    r = Renderer()
    scene = Scene.default().updated({"render.width": 240, "render.height": 180, "camera.distance": 3.5, **changes})
    ours = r.render(scene)
    record = json.loads(json.dumps(frame_record(r.frame)))  # what --frame-json writes
    frame, mesh, tone = from_record(record)
    gl.set_frame(frame, mesh, **tone)
    theirs = gl.draw(scene["render.background"])
    stats = agreement_stats(ours, theirs, scene["render.background"])
    assert stats["pixels"] > 0.15 * 240 * 180
    assert stats["psnr"] >= 40.0 and stats["within3"] >= 0.998, stats
    # Not a match any normals would give: OpenGL with the other normals (the unit ones
    # draw the crease; the weighted ones remove the crease "triangle" keeps) differs.
    weighted = scene["render.side_interpolation"] == "generatrix"
    other = r.mesh.normals if weighted else r.mesh.interpolation_normals
    gl.set_frame(frame, as_drawn(mesh, other), **tone)
    control = agreement_stats(ours, gl.draw(scene["render.background"]), scene["render.background"])
    assert control["within3"] < 0.95, control


# ---- the torus hull: the record's normal field, which OpenGL's fragment shader evaluates ----

TORUS_RECORD_CASES = [  # (id, scene changes), per pixel
    ("torus-hull-phong-1e-2", {"tessellation.tolerance": 1e-2, "material.model": "phong"}),
    ("torus-hull-cut-cook-torrance-32", {"tessellation.segments": 32, "body.planes": [[0.3, 0.2, 1.0, -0.15]],
                                         "object.rotation": [-70.0, 10.0, 30.0]}),
]


@pytest.mark.parametrize("changes", [c for _, c in TORUS_RECORD_CASES], ids=[i for i, _ in TORUS_RECORD_CASES])
def test_torus_hull_record_drawn_by_opengl_matches(gl, changes):
    """The torus hull per pixel: its tube's normal is evaluated at each pixel's point
    (geometry/normal_field.py), and the frame record holds the field (centre, axis, R,
    the tube's triangles) that gl_reference's fragment shader evaluates: the same dB
    thresholds as the other frames. The control: OpenGL interpolating the record's vertex
    normals instead (the field left out) creases on the diagonals, far from our image."""
    r = Renderer()
    scene = Scene.default().updated({"body.preset": "torus_hull", "render.width": 240, "render.height": 180,
                                     "camera.distance": 3.5, "render.shading": "phong", **changes})
    ours = r.render(scene)
    record = json.loads(json.dumps(frame_record(r.frame)))
    assert record["mesh"]["normal_field"]["kind"] == "torus_tube"
    frame, mesh, tone = from_record(record)
    gl.set_frame(frame, mesh, **tone)
    stats = agreement_stats(ours, gl.draw(scene["render.background"]), scene["render.background"])
    assert stats["pixels"] > 0.15 * 240 * 180
    assert stats["psnr"] >= 40.0 and stats["within3"] >= 0.998, stats
    gl.set_frame(frame, SimpleNamespace(**{**vars(mesh), "normal_field": None}), **tone)
    control_image = gl.draw(scene["render.background"])
    control = agreement_stats(ours, control_image, scene["render.background"])
    assert control["psnr"] < stats["psnr"] - 20.0, (control, stats)
    assert np.abs(ours.astype(int) - control_image.astype(int)).max() >= 8
