"""The float buffers and the probe against independent computations: the published
formulas in numpy, the ray through the pixel centre from the frame's own matrices, and the
triangle's plane from the mesh. For every model x interpolation."""
import math
from pathlib import Path

import numpy as np
import pytest

from shadelab import Scene
from shadelab.pipeline.buffers import BUFFER_KEYS, DEPTH_OFF_BODY, FLAG_KEYS, TERM_KEYS, encode_colour
from shadelab.probe import probe_record

MODELS = ("lambert", "phong", "blinn_phong", "cook_torrance")
INTERPOLATIONS = ("flat", "gouraud", "phong")
CT_VARIANTS = [("beckmann", "v_cavity", "schlick", "text"), ("ggx", "smith", "schlick_vh", "physical"),
               ("beckmann", "smith", "simple", "physical"), ("ggx", "v_cavity", "simple", "text")]


def scene_of(model, interpolation, variant=CT_VARIANTS[0], **more):
    d, g, f, n = variant
    return Scene.default().updated({"material.model": model, "render.shading": interpolation,
                                    "material.distribution": d, "material.geometry": g, "material.fresnel": f,
                                    "material.normalization": n, "render.width": 96, "render.height": 72,
                                    "tessellation.segments": 24, "object.scale": 1.6, **more})


# ---- the published formulas, written again in numpy -------------------------------------
def d_formula(c, m, distribution, normalization):
    c = np.asarray(c, float)
    if distribution == "ggx":  # Walter et al. 2007, eq. 33
        return np.where(c > 0, m * m / (np.pi * ((m * m - 1) * c * c + 1) ** 2), 0.0)
    norm = 4.0 if normalization == "text" else np.pi  # Cook & Torrance 1982; Walter et al. eq. 25
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        d = np.exp((c * c - 1) / (m * m * c * c)) / (norm * m * m * c ** 4)
    return np.where(c > 0, d, 0.0)


def g1_formula(x, m, distribution):
    x = np.asarray(x, float)
    if distribution == "ggx":  # Walter et al. 2007, eq. 34
        return np.where(x > 0, 2 * x / (x + np.sqrt(m * m + (1 - m * m) * x * x)), 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        a = x / (m * np.sqrt(1 - x * x))  # Walter et al. 2007, eq. 27
        g = np.where(a < 1.6, (3.535 * a + 2.181 * a * a) / (1 + 2.276 * a + 2.577 * a * a), 1.0)
    return np.where(x > 0, g, 0.0)


def g_formula(nh, nv, nl, vh, m, geometry, distribution):
    if geometry == "smith":
        return g1_formula(nl, m, distribution) * g1_formula(nv, m, distribution)
    return np.minimum(1.0, np.minimum(2 * nh * nv / vh, 2 * nh * nl / vh))  # Blinn 1977


def f_formula(nv, vh, f0, fresnel):
    if fresnel == "simple":
        return 1.0 / (1.0 + nv)
    c = nv if fresnel == "schlick" else vh  # Schlick 1994
    return f0 + (1 - f0) * (1 - c) ** 5


def s_formula(b, material, r_dot_v):
    """S of the model from the buffers' dot products (and R.V for Phong)."""
    nl, nv, nh, vh = (b[k].astype(float) for k in ("n_dot_l", "n_dot_v", "n_dot_h", "v_dot_h"))
    model = material.model
    if model == "lambert":
        return np.zeros_like(nl)
    if model == "phong":
        return np.where(nl > 0, np.maximum(r_dot_v, 0) ** material.shininess, 0.0)
    if model == "blinn_phong":
        return np.where(nl > 0, np.maximum(nh, 0) ** material.blinn_shininess, 0.0)
    d, f, g = b["D"].astype(float), b["F"].astype(float), b["G"].astype(float)
    if material.normalization == "text":
        s = f * g * d / (nv * nl)
    else:
        s = np.pi * f * g * d / (4 * nv)
    return np.where((nl > 0) & (nv > 0), s, 0.0)


# ---- helpers ------------------------------------------------------------------------------
def body_pixels(mask, count=40, seed=1):
    """Pixels spread over the whole body: a fixed-seed sample of the covered ones."""
    ys, xs = np.nonzero(mask)
    pick = np.random.default_rng(seed).choice(len(ys), size=min(count, len(ys)), replace=False)
    return list(zip(xs[pick], ys[pick]))


def pixel_ray(frame, x, y):
    """World-space origin and unit direction of the ray through pixel (x, y)'s centre, by
    unprojecting two NDC points with the frame's clip_from_world (README's window map)."""
    x_ndc, y_ndc = 2 * (x + 0.5) / frame.width - 1, 1 - 2 * (y + 0.5) / frame.height
    inv = np.linalg.inv(frame.clip_from_world)
    a, b = (inv @ [x_ndc, y_ndc, z, 1.0] for z in (-1.0, 1.0))
    a, b = a[:3] / a[3], b[:3] / b[3]
    return a, (b - a) / np.linalg.norm(b - a)


def world_triangle(frame, t):
    mesh = frame.mesh.mesh
    p = mesh.positions[mesh.triangles[t]]
    return (np.c_[p, np.ones(3)] @ frame.world_from_model.T)[:, :3]


@pytest.fixture(scope="module")
def rendered():
    """(scene, image, buffers, frame) per case, rendered once for the module."""
    from shadelab.pipeline import FrameRequest, Renderer

    r, cache = Renderer(), {}

    def get(model, interpolation, variant=CT_VARIANTS[0]):
        key = (model, interpolation, variant)
        if key not in cache:
            scene = scene_of(model, interpolation, variant)
            image = r.render(scene)
            result = r.render_frame(r.frame_for(scene), FrameRequest(buffers=True))
            cache[key] = (scene, image, result.buffers, result.frame, result)
        return cache[key]
    return get


CASES = [(m, i, CT_VARIANTS[0]) for m in MODELS for i in INTERPOLATIONS] + \
        [("cook_torrance", i, v) for v in CT_VARIANTS[1:] for i in ("phong", "gouraud")]


@pytest.mark.parametrize("model, interpolation, variant", CASES)
def test_probe_equals_buffers_and_png(rendered, model, interpolation, variant):
    scene, image, b, frame, result = rendered(model, interpolation, variant)
    assert set(b) == set(BUFFER_KEYS) | set(FLAG_KEYS)
    assert b["mask"].sum() > 300
    # The whole PNG is the encoded colour buffer, exactly (shaded mode, ssaa 1).
    assert np.array_equal(encode_colour(b["colour"], b["mask"], frame.settings), image)
    for x, y in body_pixels(b["mask"]):
        record = probe_record(result, int(x), int(y))
        assert record["hit"] and record["pixel"] == [x, y]
        assert record["colour_8bit"] == list(image[y, x])
        for key in BUFFER_KEYS[1:]:
            value = b[key][y, x]
            got = record[key]
            if isinstance(got, list):
                assert np.array_equal(np.float32(got), value), key
            elif got is None:  # a term the model has not: null in the probe, 0 in its buffer
                assert key in TERM_KEYS and model != "cook_torrance" and value == 0.0, key
            else:
                assert got == value, key


@pytest.mark.parametrize("model, interpolation, variant", CASES)
def test_position_on_the_pixel_ray_and_the_triangle_plane(rendered, model, interpolation, variant):
    scene, image, b, frame, _ = rendered(model, interpolation, variant)
    radius = frame.mesh.radius * 1.6
    for x, y in body_pixels(b["mask"], seed=2):
        p = b["position"][y, x].astype(float)
        origin, direction = pixel_ray(frame, x, y)
        off_ray = np.linalg.norm(np.cross(p - origin, direction))
        # The rasterizer snaps vertices to 1/256 pixel (README), so the point is the
        # triangle's at barycentrics up to 1/512 pixel off in x and y: 1/256 of a pixel's
        # world size at that depth bounds it (a pixel is ~1/25 of the body's radius here).
        pixel_world = 2 * b["depth"][y, x] * math.tan(math.radians(frame.camera.fov) / 2) / frame.height
        assert off_ray < pixel_world / 256
        a, bb, c = world_triangle(frame, b["triangle"][y, x])
        n = np.cross(bb - a, c - a)
        assert abs(np.dot(p - a, n / np.linalg.norm(n))) < 2e-6 * radius
        assert frame.mesh.mesh.triangle_polygon[b["triangle"][y, x]] == b["polygon"][y, x]
        # depth: distance from the eye's plane (the camera looks down -z from z = distance)
        eye_z = frame.camera.eye_world[2]
        assert abs(b["depth"][y, x] - (eye_z - p[2])) < 1e-5 * eye_z
    assert np.all(b["depth"][~b["mask"]] == DEPTH_OFF_BODY) and np.all(b["triangle"][~b["mask"]] == -1)


def _independent_terms(b, material, sel):
    """D, F, G, S, ambient, diffuse and specular from dot products by the formulas above."""
    m, f0 = material.roughness, material.f0
    dots = {k: b[k][sel].astype(float) for k in ("n_dot_l", "n_dot_v", "n_dot_h", "v_dot_h")}
    n, l, v = (b[k][sel].astype(float) for k in ("normal", "L", "V"))
    r_dot_v = np.einsum("ij,ij->i", 2 * dots["n_dot_l"][:, None] * n - l, v)
    out = {}
    if material.model == "cook_torrance":
        d, g, f, norm = (getattr(material, k) for k in ("distribution", "geometry", "fresnel", "normalization"))
        out["D"] = d_formula(dots["n_dot_h"], m, d, norm)
        out["F"] = f_formula(dots["n_dot_v"], dots["v_dot_h"], f0, f)
        out["G"] = g_formula(dots["n_dot_h"], dots["n_dot_v"], dots["n_dot_l"], dots["v_dot_h"], m, g, d)
    sub = {k: b[k][sel] for k in ("n_dot_l", "n_dot_v", "n_dot_h", "v_dot_h", "D", "F", "G")}
    out["S"] = s_formula(sub, material, r_dot_v)
    return out


@pytest.mark.parametrize("model, interpolation, variant", CASES)
def test_terms_equal_the_formulas_of_the_dot_products(rendered, model, interpolation, variant):
    scene, image, b, frame, _ = rendered(model, interpolation, variant)
    material, mask = frame.material, b["mask"]
    # Cosines near 0 lose their relative precision in float32; S divides by them.
    sel = mask & (b["n_dot_l"] > 0.02) & (b["n_dot_v"] > 0.02)
    if interpolation == "gouraud":
        return check_gouraud_is_interpolated(b, frame, sel)
    want = _independent_terms(b, material, sel)
    for key, value in want.items():
        np.testing.assert_allclose(b[key][sel], value, rtol=3e-4, atol=1e-6, err_msg=key)
    assert bool(b["has_terms"]) == (model == "cook_torrance")
    if model != "cook_torrance":
        assert all((b[k] == 0.0).all() for k in TERM_KEYS)
    light = frame.light
    np.testing.assert_allclose(b["ambient"][mask], np.broadcast_to(np.multiply(material.ambient, light.ambient),
                                                                   b["ambient"][mask].shape), rtol=1e-6)
    np.testing.assert_allclose(b["diffuse"][mask], np.multiply(material.diffuse, light.diffuse)
                               * np.maximum(0, b["n_dot_l"][mask])[:, None], rtol=1e-5, atol=1e-7)
    np.testing.assert_allclose(b["specular"][mask], np.multiply(material.specular, light.specular)
                               * b["S"][mask][:, None], rtol=1e-5, atol=1e-7)
    np.testing.assert_allclose(b["colour"][mask], b["ambient"][mask] + b["diffuse"][mask] + b["specular"][mask],
                               rtol=1e-5, atol=1e-6)
    # The vectors: unit, and L, V towards the light and the eye from the shading point
    # (the pixel's point per pixel; the polygon's centroid when flat).
    point = b["position"][mask].astype(float)
    if interpolation == "flat":
        centroids = (np.c_[frame.mesh.polygon_centroids, np.ones(len(frame.mesh.polygon_centroids))]
                     @ frame.world_from_model.T)[:, :3]
        point = centroids[b["polygon"][mask]]
    unit = lambda a: a / np.linalg.norm(a, axis=-1, keepdims=True)  # noqa: E731
    np.testing.assert_allclose(b["L"][mask], unit(light.position - point), atol=2e-6)
    np.testing.assert_allclose(b["V"][mask], unit(frame.camera.eye_world - point), atol=2e-6)
    np.testing.assert_allclose(b["H"][mask], unit(b["L"][mask] + b["V"][mask].astype(float)), atol=2e-6)
    np.testing.assert_allclose(np.einsum("ij,ij->i", b["normal"][mask], b["L"][mask]), b["n_dot_l"][mask], atol=2e-6)


def check_gouraud_is_interpolated(b, frame, sel):
    """Gouraud lights the vertices: each pixel's terms are its triangle's vertex terms
    (formulas at the vertices, computed here from the mesh) weighted by the pixel's
    barycentrics of its world position (equal to the perspective-correct ones)."""
    material, light, mesh = frame.material, frame.light, frame.mesh.mesh
    ys, xs = np.nonzero(sel)
    pick = np.random.default_rng(3).choice(len(ys), size=min(40, len(ys)), replace=False)
    for y, x in zip(ys[pick], xs[pick]):
        t = b["triangle"][y, x]
        corners = world_triangle(frame, t)
        rot = frame.world_from_model[:3, :3]
        n = mesh.normals[mesh.triangles[t]] @ rot.T
        n = n / np.linalg.norm(n, axis=1, keepdims=True)
        l = light.position - corners
        v = frame.camera.eye_world - corners
        l, v = (a / np.linalg.norm(a, axis=1, keepdims=True) for a in (l, v))
        h = (l + v) / np.linalg.norm(l + v, axis=1, keepdims=True)
        vertex = {"n_dot_l": np.sum(n * l, 1), "n_dot_v": np.sum(n * v, 1), "n_dot_h": np.sum(n * h, 1),
                  "v_dot_h": np.sum(v * h, 1), "normal": n, "L": l, "V": v}
        if material.model == "cook_torrance":
            d, g, f, norm = (getattr(material, k) for k in ("distribution", "geometry", "fresnel", "normalization"))
            m = material.roughness
            vertex["D"] = d_formula(vertex["n_dot_h"], m, d, norm)
            vertex["F"] = f_formula(vertex["n_dot_v"], vertex["v_dot_h"], material.f0, f)
            vertex["G"] = g_formula(vertex["n_dot_h"], vertex["n_dot_v"], vertex["n_dot_l"], vertex["v_dot_h"],
                                    m, g, d)
        else:
            vertex.update(D=np.zeros(3), F=np.zeros(3), G=np.zeros(3))  # no such terms: 0 (has_terms false)
        r_dot_v = np.sum((2 * vertex["n_dot_l"][:, None] * n - l) * v, 1)
        vertex["S"] = s_formula(vertex, material, r_dot_v)
        # barycentrics of the pixel's world position in its triangle
        p = b["position"][y, x].astype(float)
        a, bb, c = corners
        area = np.cross(bb - a, c - a)
        w1 = np.dot(np.cross(p - a, c - a), area) / np.dot(area, area)
        w2 = np.dot(np.cross(bb - a, p - a), area) / np.dot(area, area)
        w = np.array([1 - w1 - w2, w1, w2])
        for key in ("n_dot_l", "n_dot_v", "n_dot_h", "v_dot_h", "D", "F", "G", "S"):
            want = float(w @ vertex[key])
            assert abs(b[key][y, x] - want) <= 2e-4 * abs(want) + 2e-5, (key, b[key][y, x], want)


@pytest.mark.parametrize("interpolation", INTERPOLATIONS)
@pytest.mark.parametrize("tonemap, exposure, srgb", [("clamp", 0.0, True), ("clamp", 1.5, False),
                                                     ("reinhard", 0.0, False), ("reinhard", 2.0, True),
                                                     ("aces", 1.0, False)])
def test_png_is_the_encoded_colour_under_every_tone_map(renderer, interpolation, tonemap, exposure, srgb):
    scene = scene_of("cook_torrance", interpolation, **{"render.tonemap": tonemap, "render.exposure": exposure,
                                                       "render.srgb": srgb})
    image = renderer.render(scene)
    b = renderer.render_buffers(scene)
    settings = renderer.frame.settings
    assert np.array_equal(encode_colour(b["colour"], b["mask"], settings), image)
    if interpolation != "gouraud":  # linear colour: the tone map is applied by the encoding, not before
        np.testing.assert_allclose(b["colour"][b["mask"]], (b["ambient"] + b["diffuse"] + b["specular"])[b["mask"]],
                                   rtol=1e-5, atol=1e-6)
    # An independent encoding for the plain clamp: min(1, 2^e x), sRGB (IEC 61966-2-1), x 255 rounded.
    if tonemap == "clamp" and interpolation != "gouraud":
        x = np.clip(b["colour"].astype(np.float64) * 2.0 ** exposure, 0, 1)
        x[~b["mask"]] = np.clip(b["colour"][~b["mask"]], 0, 1)  # the background is not exposed
        if srgb:
            x = np.where(x <= 0.0031308, 12.92 * x, 1.055 * x ** (1 / 2.4) - 0.055)
        assert np.abs((x * 255 + 0.5).astype(np.uint8).astype(int) - image).max() <= 1


def test_buffers_at_ssaa_are_one_sample_per_pixel(renderer):
    scene = scene_of("cook_torrance", "phong", **{"render.ssaa": 3})
    b = renderer.render_buffers(scene)
    assert b["mask"].shape == (72, 96) and b["colour"].shape == (72, 96, 3)
    one = renderer.render_buffers(scene.updated({"render.ssaa": 1}))
    assert all(np.array_equal(b[k], one[k]) for k in BUFFER_KEYS + FLAG_KEYS)


def test_buffers_are_finite_and_missing_terms_are_zero_and_flagged(renderer):
    b = renderer.render_buffers(scene_of("phong", "phong"))
    assert b["mask"].any() and not b["mask"].all()  # body and background both in the frame
    for key in BUFFER_KEYS:
        assert np.isfinite(b[key]).all(), key
    assert b["has_terms"].dtype == bool and b["has_terms"].shape == () and not b["has_terms"]
    assert all((b[k] == 0.0).all() for k in TERM_KEYS)
    # depth off the body is its finite sentinel, which no pixel of the body can hold: the
    # body is beyond the near plane, so its depths exceed 0 (the sentinel) and the mask
    # and the sentinel say the same.
    assert DEPTH_OFF_BODY == 0.0
    assert np.array_equal(b["depth"] != DEPTH_OFF_BODY, b["mask"])
    near = renderer.frame.camera.near
    assert b["depth"][b["mask"]].min() >= near * (1 - 1e-6)
    assert b["mask"].dtype == bool and b["triangle"].dtype == np.int32 and b["position"].dtype == np.float32
    np.testing.assert_allclose(np.linalg.norm(b["normal"][b["mask"]], axis=1), 1.0, atol=1e-6)


from hypothesis import given, settings, strategies as st  # noqa: E402


@pytest.mark.slow  # seconds of work: left out of `make test-fast`
@settings(max_examples=12)
@given(rotation=st.tuples(*[st.floats(-180, 180)] * 3), light=st.tuples(st.floats(-3, 3), st.floats(-3, 3),
                                                                       st.floats(0.5, 4)),
       model=st.sampled_from(MODELS), interpolation=st.sampled_from(INTERPOLATIONS),
       roughness=st.floats(0.05, 1.0), cull=st.booleans())
def test_any_view_and_light_the_png_is_the_encoded_colour_and_the_buffers_are_finite(
        renderer, rotation, light, model, interpolation, roughness, cull):
    scene = scene_of(model, interpolation, **{"object.rotation": list(rotation), "light.position": list(light),
                                              "material.roughness": roughness, "render.cull": cull,
                                              "render.width": 48, "render.height": 36})
    image = renderer.render(scene)
    b = renderer.render_buffers(scene)
    assert np.array_equal(encode_colour(b["colour"], b["mask"], renderer.frame.settings), image)
    for key in BUFFER_KEYS:
        assert np.isfinite(b[key]).all(), key
    assert bool(b["has_terms"]) == (model == "cook_torrance")


# ---- finite always: every buffer of every model, and the flag ------------------------------
_EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
# name -> (scene changes, whether the model has D, F and G: by its definition, the lab's
# formulas and the two example files' source, not by what the code says)
_ALL_MODELS = {
    "lambert": ({"material.model": "lambert"}, False),
    "phong": ({"material.model": "phong"}, False),
    "blinn_phong": ({"material.model": "blinn_phong"}, False),
    "cook_torrance": ({"material.model": "cook_torrance"}, True),
    "ward_model.py": ({"material.model": "user", "material.user_model": str(_EXAMPLES / "ward_model.py")}, True),
    "blinn_phong_model.py": ({"material.model": "user",
                              "material.user_model": str(_EXAMPLES / "blinn_phong_model.py")}, False),
}


@pytest.mark.parametrize("interpolation", INTERPOLATIONS)
@pytest.mark.parametrize("name", list(_ALL_MODELS))
def test_every_buffer_of_every_model_is_finite_and_the_flag_is_the_models(renderer, name, interpolation):
    changes, terms = _ALL_MODELS[name]
    scene = Scene.default().updated({"render.width": 48, "render.height": 36, "tessellation.segments": 16,
                                     "object.scale": 1.6, "render.shading": interpolation, **changes})
    from shadelab.pipeline import FrameRequest

    result = renderer.render_frame(renderer.frame_for(scene), FrameRequest(buffers=True))
    b = result.buffers
    assert set(b) == set(BUFFER_KEYS) | set(FLAG_KEYS)
    mask = b["mask"]
    assert mask.any() and not mask.all()  # the body and the background: both fills are checked
    for key in BUFFER_KEYS:
        assert np.isfinite(b[key]).all(), key  # on the body and off it
    assert b["has_terms"].dtype == bool and b["has_terms"].shape == () and bool(b["has_terms"]) is terms
    if terms:  # the terms are values: D >= 0 (far from the highlight it underflows float32 to 0)
        lit = mask & (b["n_dot_l"] > 0.1) & (b["n_dot_v"] > 0.1)
        assert (b["D"][lit] >= 0).all() and all((b[k][lit] > 0).any() for k in TERM_KEYS)
    else:
        assert all((b[k] == 0.0).all() for k in TERM_KEYS)
    # Off the body every term is 0 (the flag says nothing about the background).
    assert all((b[k][~mask] == 0.0).all() for k in TERM_KEYS)
    x, y = (int(v[len(v) // 2]) for v in np.nonzero(mask)[::-1])
    record = probe_record(result, x, y)  # the probe: null for a term the model has not, else the buffer's value
    for key in TERM_KEYS:
        assert (record[key] == b[key][y, x]) if terms else (record[key] is None), key
    for vertex in record.get("vertices", ()):  # Gouraud: the three vertices say the same
        assert all((vertex[k] is None) is not terms for k in TERM_KEYS)
