"""Whole frames: the pipeline's pictures against independent geometry and shading."""
import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings, strategies as st
from PIL import Image

from pixels import seen_world_points

from shadelab import Scene
from shadelab.pipeline import Renderer

GOLDEN = Path(__file__).parent / "golden"


def small(**changes):
    base = {"render.width": 96, "render.height": 72}
    base.update(changes)
    return Scene.default().updated(base)


def inverse_ray(frame, x, y):
    """Eye and unit direction (world) of the ray through window point (x, y), from the
    frame's matrices inverted here."""
    inv = np.linalg.inv(frame.clip_from_world)
    ndc = np.array([2 * x / frame.width - 1, 1 - 2 * y / frame.height])
    a = inv @ [*ndc, -1, 1]
    b = inv @ [*ndc, 1, 1]
    a, b = a[:3] / a[3], b[:3] / b[3]
    d = b - a
    return a, d / np.linalg.norm(d)


def test_interpolation_is_perspective_correct(renderer):
    scene = small(**{"render.width": 120, "render.height": 90, "camera.fov": 60.0, "camera.distance": 3.0})
    renderer.render(scene)
    frame = renderer.frame
    ys, xs = np.nonzero(renderer.framebuffer.vis_tri >= 0)
    rng = np.random.default_rng(1)
    pick = rng.choice(len(xs), 300, replace=False)
    pts = np.full((90, 120, 3), np.nan)
    pts[ys[pick], xs[pick]] = seen_world_points(renderer, ys[pick], xs[pick])
    tm = trimesh.Trimesh(*[np.asarray(a) for a in (
        (renderer.mesh.positions @ frame.world_from_model[:3, :3].T + frame.world_from_model[:3, 3]),
        renderer.mesh.triangles)], process=False)
    off_ray = []
    for k in pick:
        x, y = xs[k], ys[k]
        eye, d = inverse_ray(frame, x + 0.5, y + 0.5)
        p = pts[y, x]
        off_ray.append(np.linalg.norm(np.cross(p - eye, d)))
    # On the ray through the pixel centre, up to the 1/256-pixel vertex snap (a pixel is
    # about 0.04 units here, so 1.5e-4); affine interpolation would miss by ~1e-2.
    assert max(off_ray) < 3e-4
    # ... and on the polyhedron's surface.
    _, dist, _ = trimesh.proximity.closest_point(tm, pts[ys[pick], xs[pick]])
    assert dist.max() < 1e-5


def _ray_frustum_hit(eye_m, d_m, a, b, h, z0):
    """First hit of a ray with the lateral surface of the frustum (model space), analytic:
    (x/a)^2 + (y/b)^2 = (1 - z/h)^2 with 0 <= z <= z0."""
    ex, ey, ez = eye_m
    dx, dy, dz = d_m
    qa = (dx / a) ** 2 + (dy / b) ** 2 - (dz / h) ** 2
    qb = 2 * (ex * dx / a ** 2 + ey * dy / b ** 2 + (1 - ez / h) * dz / h)
    qc = (ex / a) ** 2 + (ey / b) ** 2 - (1 - ez / h) ** 2
    disc = qb * qb - 4 * qa * qc
    if disc < 0:
        return None
    # The nearest cap crossing, if any: a lateral hit behind it is the far side.
    t_cap = math.inf
    for zc in (0.0, z0):
        if dz != 0:
            t = (zc - ez) / dz
            q = eye_m + t * d_m
            if t > 0 and (q[0] / a) ** 2 + (q[1] / b) ** 2 <= (1 - zc / h) ** 2:
                t_cap = min(t_cap, t)
    for t in sorted([(-qb - math.sqrt(disc)) / (2 * qa), (-qb + math.sqrt(disc)) / (2 * qa)]):
        p = eye_m + t * d_m
        if 0 < t < t_cap and 0 <= p[2] <= z0:
            return p
    return None


@pytest.mark.parametrize("model", ["lambert", "blinn_phong", "phong"])
def test_pixels_match_analytic_shading_of_the_true_surface(renderer, model):
    """Per-pixel shading of a finely tessellated frustum against the true cone: the ray is
    intersected with the analytic surface and lit here with the textbook formula."""
    a, b, h, z0 = 1.0, 0.7, 2.0, 1.0
    scene = Scene.default().updated({
        "body.a": a, "body.b": b, "body.height": h, "body.plane": [0, 0, 1, -z0],
        "tessellation.tolerance": 1e-5, "render.width": 160, "render.height": 120,
        "object.rotation": [-70.0, 0.0, 30.0], "material.model": model, "material.preset": "plastic_red",
        "material.shininess": 8.0, "light.position": [2.0, 3.0, 4.0]})
    image = renderer.render(scene).astype(float) / 255
    frame = renderer.frame
    model_from_world = np.linalg.inv(frame.world_from_model)
    mat = scene.material()
    light = np.array(scene["light.position"])
    eye_w = frame.camera.eye_world
    checked = 0
    for y in range(8, 120, 7):
        for x in range(8, 160, 7):
            eye, d = inverse_ray(frame, x + 0.5, y + 0.5)
            e_m = model_from_world[:3, :3] @ eye + model_from_world[:3, 3]
            d_m = model_from_world[:3, :3] @ d
            p_m = _ray_frustum_hit(e_m, d_m, a, b, h, z0)
            if p_m is None or not (0.02 < p_m[2] < z0 - 0.02):
                continue
            n_m = np.array([2 * p_m[0] / a ** 2, 2 * p_m[1] / b ** 2, 2 * (1 - p_m[2] / h) / h])
            n = frame.world_from_model[:3, :3] @ n_m
            n /= np.linalg.norm(n)
            p = frame.world_from_model[:3, :3] @ p_m + frame.world_from_model[:3, 3]
            l = (light - p) / np.linalg.norm(light - p)
            v = (eye_w - p) / np.linalg.norm(eye_w - p)
            nl = n @ l
            if abs(nl) < 0.05:  # too close to the terminator for a tessellated normal
                continue
            s = 0.0
            if nl > 0 and model == "phong":
                s = max(0.0, (2 * nl * n - l) @ v) ** 8
            elif nl > 0 and model == "blinn_phong":
                hv = (l + v) / np.linalg.norm(l + v)
                s = max(0.0, n @ hv) ** 8
            rgb = (np.multiply(mat.ambient, scene["light.ambient"])
                   + np.multiply(mat.diffuse, scene["light.diffuse"]) * max(0.0, nl)
                   + np.multiply(mat.specular, scene["light.specular"]) * s)
            assert np.allclose(image[y, x], np.clip(rgb, 0, 1), atol=2.5 / 255), (x, y)
            checked += 1
    assert checked > 40


def test_lit_side_follows_the_light(renderer):
    base = small(**{"material.model": "lambert", "object.rotation": [-90.0, 0.0, 0.0]})
    def body_brightness(light):
        img = renderer.render(base.updated({"light.position": light})).astype(float).sum(axis=2)
        return np.where(renderer.framebuffer.vis_tri >= 0, img, 0.0)

    left, right = body_brightness([-10.0, 0.0, 3.0]), body_brightness([10.0, 0.0, 3.0])
    half = left.shape[1] // 2
    assert left[:, :half].sum() > 1.5 * left[:, half:].sum()
    assert right[:, half:].sum() > 1.5 * right[:, :half].sum()


def test_triangle_order_does_not_change_the_image(renderer):
    scene = small(**{"render.cull": False, "tessellation.segments": 24})
    mesh = renderer.mesh_for(scene).mesh
    first = renderer.render(scene)
    perm = np.random.default_rng(5).permutation(len(mesh.triangles))
    shuffled = dataclasses.replace(mesh, triangles=mesh.triangles[perm], triangle_polygon=mesh.triangle_polygon[perm])
    other = Renderer().render(scene, mesh=shuffled)
    assert np.array_equal(first, other)


def test_cull_off_gives_the_same_closed_body_from_outside(renderer):
    a = renderer.render(small())
    b = renderer.render(small(**{"render.cull": False}))
    assert np.abs(a.astype(int) - b.astype(int)).max() <= 1


def test_srgb_encodes_the_linear_values(renderer):
    lin = renderer.render(small(**{"render.srgb": False})).astype(float) / 255
    enc = renderer.render(small(**{"render.srgb": True})).astype(float) / 255
    expected = np.where(lin <= 0.0031308, 12.92 * lin, 1.055 * lin ** (1 / 2.4) - 0.055)
    # lin was quantised first: compare where the encoding's slope keeps that error small.
    mask = lin > 0.05
    assert np.abs(enc[mask] - expected[mask]).max() < 1.5 / 255 * 1.055 / 2.4 / 0.05 ** (1 - 1 / 2.4) + 1 / 255


def test_supersampling_averages_the_edge(renderer):
    one = renderer.render(small(**{"render.ssaa": 1, "material.model": "lambert"}))
    four = renderer.render(small(**{"render.ssaa": 4, "material.model": "lambert"}))
    bg = np.round(np.array(Scene.default()["render.background"]) * 255)
    is_bg1 = (np.abs(one - bg) <= 1).all(axis=2)
    # With 4 x 4 samples some silhouette pixels are partial: neither background nor body.
    edge = np.zeros_like(is_bg1)
    edge[1:-1, 1:-1] = is_bg1[1:-1, 1:-1] != is_bg1[1:-1, 2:]
    assert (np.abs(four[edge].astype(int) - one[edge].astype(int)).max(axis=1) > 10).mean() > 0.3
    # Both estimate the body's area on screen: the covered fraction of samples at 1x and
    # at 16x (samples, not pixels: a partial pixel counts by its share) differ by under 3%.
    renderer.render(small(**{"render.ssaa": 1, "material.model": "lambert"}))
    cov1 = (renderer.framebuffer.vis_tri >= 0).mean()
    renderer.render(small(**{"render.ssaa": 4, "material.model": "lambert"}))
    cov16 = (renderer.framebuffer.vis_tri >= 0).mean()
    assert abs(cov16 - cov1) / cov1 < 0.03


def line_pixels(img, background):
    return ~(np.abs(img.astype(int) - np.round(np.array(background) * 255)) <= 2).all(axis=2)


def test_hidden_line_draws_a_subset_of_the_wireframe(renderer):
    base = small(**{"tessellation.segments": 12, "render.width": 200, "render.height": 150})
    wire = line_pixels(renderer.render(base.updated({"render.mode": "wireframe"})), base["render.background"])
    hidden = line_pixels(renderer.render(base.updated({"render.mode": "hidden_line"})), base["render.background"])
    assert hidden.sum() < 0.85 * wire.sum()
    assert (hidden & ~wire).sum() == 0


def test_hidden_line_hides_back_edges_and_keeps_front_ones(renderer):
    base = small(**{"tessellation.segments": 12, "render.width": 240, "render.height": 180,
                    "render.mode": "hidden_line"})
    img = line_pixels(renderer.render(base), base["render.background"])
    frame = renderer.frame
    mesh = renderer.mesh
    data = renderer.mesh_data
    world_n = data.polygon_normals @ frame.world_from_model[:3, :3].T
    centres = data.polygon_centroids @ frame.world_from_model[:3, :3].T + frame.world_from_model[:3, 3]
    facing = np.einsum("ij,ij->i", world_n, frame.camera.eye_world - centres) > 0
    clip = frame.clip_from_world
    checked = [0, 0]
    for (i, j), (f0, f1) in zip(data.edges, data.edge_faces):
        mid = 0.5 * (mesh.positions[i] + mesh.positions[j])
        pw = frame.world_from_model[:3, :3] @ mid + frame.world_from_model[:3, 3]
        c = clip @ [*pw, 1]
        x, y = int((c[0] / c[3] + 1) / 2 * 240), int((1 - c[1] / c[3]) / 2 * 180)
        near = img[max(0, y - 1):y + 2, max(0, x - 1):x + 2]
        if facing[f0] and facing[f1]:
            assert near.any(), "a visible edge is missing"
            checked[0] += 1
        elif not facing[f0] and not facing[f1]:
            # A back edge whose midpoint is covered by the body is hidden (unless a visible line crosses it).
            if renderer.framebuffer.vis_tri[y, x] >= 0 and not img[y, x]:
                checked[1] += 1
    assert checked[0] >= 5 and checked[1] >= 3


@pytest.mark.slow  # seconds of work: left out of `make test-fast`
@settings(max_examples=25)
@given(st.sampled_from(["lambert", "phong", "blinn_phong", "cook_torrance"]),
       st.sampled_from(["flat", "gouraud", "phong"]),
       st.sampled_from(["shaded", "wireframe", "hidden_line", "shaded_edges"]),
       st.floats(1e-300, 1.0), st.floats(0.0, 1.0), st.floats(0.0, 10000.0),
       st.lists(st.floats(-50, 50), min_size=3, max_size=3), st.lists(st.floats(-1e4, 1e4), min_size=3, max_size=3),
       st.floats(1e-3, 1e3), st.floats(0.05, 50.0), st.booleans(), st.sampled_from(["perspective", "orthographic"]),
       st.sampled_from(["beckmann", "ggx"]), st.sampled_from(["text", "physical"]), st.sampled_from([1, 2]),
       st.sampled_from(["clamp", "reinhard", "aces"]), st.floats(-16, 16), st.sampled_from(["generatrix", "triangle"]))
def test_fuzzed_scenes_render_finite(model, shading, mode, m, f0, shin, light, rotation, obj_scale, distance, cull,
                                     projection, dist, norm, ssaa, tonemap, exposure, side):
    r = Renderer()
    scene = small(**{"material.model": model, "render.shading": shading, "render.mode": mode,
                     "material.roughness": m, "material.f0": f0, "material.shininess": shin,
                     "light.position": light, "object.rotation": rotation, "object.scale": obj_scale,
                     "camera.distance": distance, "render.cull": cull, "camera.projection": projection,
                     "material.distribution": dist, "material.normalization": norm,
                     "render.width": 40, "render.height": 30, "render.ssaa": ssaa, "render.tonemap": tonemap,
                     "render.exposure": exposure, "render.side_interpolation": side,
                     "render.srgb": True})  # keeps the float colours, to look at them before 8 bits
    img = r.render(scene, light_marker=True)
    assert img.shape == (30, 40, 3) and img.dtype == np.uint8
    colour = r.framebuffer.colour
    assert colour.shape == (30 * ssaa, 40 * ssaa, 3) and np.isfinite(colour).all()


@pytest.mark.parametrize("changes, expect", [
    ({"camera.distance": 0.2, "render.cull": False}, "inside"),   # the eye inside the body
    ({"object.translation": [0.0, 0.0, 30.0]}, "empty"),          # wholly behind the camera
    ({"object.translation": [0.0, 0.0, 4.6], "render.cull": False}, "some"),  # around the eye
    ({"object.translation": [1.2, 0.0, 4.7], "camera.fov": 120.0}, "some"),  # beside the eye, partly behind
    ({"object.scale": 1e-6, "camera.distance": 1e-5}, "some"),    # tiny
    ({"object.scale": 1e6, "camera.distance": 5e6}, "some"),      # huge
])
def test_clipping_scenes(renderer, changes, expect):
    scene = small(**changes, **{"render.srgb": True})  # float colours kept: checked finite
    renderer.render(scene)
    assert np.isfinite(renderer.framebuffer.colour).all() and renderer.framebuffer.colour.shape[0] == 72
    covered = (renderer.framebuffer.vis_tri >= 0).mean()
    if expect == "empty":
        assert covered == 0
    elif expect == "inside":
        assert covered > 0.9
    else:
        assert covered > 0


# ---- golden images ---------------------------------------------------------------------

GOLDEN_CASES = [(m, s) for m in ("lambert", "phong", "blinn_phong", "cook_torrance")
                for s in ("flat", "gouraud", "phong")] + [("cook_torrance", mode) for mode in
                                                          ("wireframe", "hidden_line", "shaded_edges")]


@pytest.mark.parametrize("model, variant", GOLDEN_CASES)
def test_golden_images(renderer, update_golden, model, variant):
    """Small reference images, looked at when made (tests/golden/README.md). Run pytest
    with --update-golden to rewrite them after an intended change."""
    changes = {"material.model": model, "tessellation.segments": 16, "render.width": 64, "render.height": 48}
    if variant in ("flat", "gouraud", "phong"):
        changes["render.shading"] = variant
    else:
        changes["render.mode"] = variant
    img = renderer.render(Scene.default().updated(changes))
    path = GOLDEN / f"{model}_{variant}.png"
    if update_golden:
        GOLDEN.mkdir(exist_ok=True)
        Image.fromarray(img).save(path)
    ref = np.asarray(Image.open(path).convert("RGB")).astype(int)
    diff = np.abs(img.astype(int) - ref).max(axis=2)
    assert diff.mean() < 0.5 and (diff > 3).mean() < 0.005, f"{path.name} differs"


def test_tiled_frames_match_whole_frames(renderer, monkeypatch):
    import shadelab.pipeline.renderer as rmod

    scene = small(**{"render.width": 150, "render.height": 110, "render.mode": "shaded_edges"})
    whole = renderer.render(scene)
    calls = []
    monkeypatch.setattr(rmod, "TILE_SAMPLES", 1000)
    monkeypatch.setattr(rmod, "TILE_SIDE", 64)
    tiled = Renderer().render(scene, progress=lambda d, t: calls.append((d, t)))
    assert calls[-1] == (6, 6)
    differ = (np.abs(whole.astype(int) - tiled.astype(int)).max(axis=2) > 2).mean()
    assert differ < 0.002
    # Cancelling stops early: the result says so.
    result = Renderer().render_frame(renderer.frame_for(scene), rmod.FrameRequest(progress=lambda d, t: False))
    assert result.cancelled and result.image is None


def test_renderer_re_tessellates_only_when_the_body_changes():
    r = Renderer()
    scene = small()
    r.render(scene)
    mesh = r.mesh
    r.render(scene.updated({"object.rotation": [10.0, 20.0, 30.0], "material.model": "phong",
                            "render.width": 50, "render.height": 40}))
    assert r.mesh is mesh
    r.render(scene.updated({"body.a": 1.1}))
    assert r.mesh is not mesh and r.mesh.body.quadric.a == 1.1
    mesh = r.mesh
    r.render(scene.updated({"body.a": 1.1, "tessellation.segments": 10}))
    assert r.mesh is not mesh and r.mesh.segments == 10


_FRAME_CHANGES = st.fixed_dictionaries({
    "render.shading": st.sampled_from(["flat", "gouraud", "phong"]),
    "render.mode": st.sampled_from(["shaded", "shaded_edges", "wireframe", "hidden_line"]),
    "render.ssaa": st.sampled_from([1, 2]),
    "render.srgb": st.booleans(),
    "render.background": st.lists(st.floats(0.0, 1.0), min_size=3, max_size=3),
    "object.rotation": st.lists(st.floats(-180.0, 180.0), min_size=3, max_size=3),
    "object.scale": st.floats(0.2, 4.0),
})


@pytest.mark.slow  # seconds of work: left out of `make test-fast`
@settings(max_examples=25)
@given(st.lists(st.tuples(_FRAME_CHANGES, st.sampled_from([(64, 48), (40, 70), (23, 17)])), min_size=2, max_size=5))
def test_a_renderer_reused_across_frames_draws_each_as_a_fresh_one(frames):
    """Buffers are kept between frames, and only the last frame's spans cleared
    (framebuffer.VisBuffer); a new size reuses their memory (the viewer's reduced frames):
    each frame must come out as from a new Renderer. Where nothing is drawn, a shaded
    frame is the background's 8 bits exactly."""
    reused = Renderer()
    for changes, size in frames:
        scene = small(**changes, **{"render.width": size[0], "render.height": size[1]})
        image = reused.render(scene)
        assert np.array_equal(image, Renderer().render(scene))
        if changes["render.ssaa"] == 1 and changes["render.mode"] == "shaded" and not changes["render.srgb"]:
            # (A body scaled up may cover the whole frame: then there is no background to check.)
            empty = reused.framebuffer.vis_tri < 0
            expected = np.floor(np.float32(changes["render.background"]).astype(np.float64) * 255 + 0.5)
            assert (image[empty] == expected.astype(np.uint8)).all()


def test_a_smaller_frame_reuses_the_buffers_memory_and_a_larger_one_grows_it():
    """Framebuffer.resize: a frame size the memory holds draws into it (no fresh pages to
    fault in on the frame's time); one it does not hold gets new memory of its size."""
    r = Renderer()
    r.render(small(**{"render.width": 64, "render.height": 48}))
    depth, tri = r.framebuffer.depth, r.framebuffer.vis_tri
    r.render(small(**{"render.width": 40, "render.height": 30}))
    assert r.framebuffer.depth.shape == (30, 40) and r.framebuffer.vis_tri.shape == (30, 40)
    assert np.shares_memory(depth, r.framebuffer.depth) and np.shares_memory(tri, r.framebuffer.vis_tri)
    r.render(small(**{"render.width": 80, "render.height": 60}))
    assert r.framebuffer.depth.shape == (60, 80) and not np.shares_memory(depth, r.framebuffer.depth)


@pytest.mark.parametrize("changes", [{}, {"render.ssaa": 2}, {"render.show": "n_dot_l"}])
def test_each_frame_is_a_new_array_that_later_frames_leave_alone(renderer, changes):
    """The viewer keeps the frame on screen without copying it (reference.compose): a
    Renderer must never write into an image it has returned."""
    first = renderer.render(small(**changes))
    kept = first.copy()
    second = renderer.render(small(**changes, **{"object.rotation": [40.0, 70.0, 10.0]}))
    assert second is not first and not np.shares_memory(first, second)
    assert np.array_equal(first, kept) and not np.array_equal(second, kept)
