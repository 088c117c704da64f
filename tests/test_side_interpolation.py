"""The side's per-pixel normal runs along the generatrices: no crease at the quad diagonals.

The expected normal is built here from the cone's definition, not from the mesh's
weighted normals: at a point X of side quad i, the line from the apex through X meets the
base chord B_i B_(i+1) at B = (1 - t) B_i + t B_(i+1), and N ~ (1 - t) N_i + t N_(i+1) with
N the gradient of (x/a)^2 + (y/b)^2 - (1 - z/h)^2 on each edge generatrix."""
import json
import math

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings, strategies as st

from conftest import valid_bodies
from shadelab import Scene, TruncatedEllipticCone
from shadelab.pipeline import Renderer
from shadelab.pipeline.frame_record import frame_record
from shadelab.pipeline.setup import ORIG
from pixels import seen_world_points


def analytic_normal(a, b, h, theta):
    n = np.stack([np.cos(theta) / a, np.sin(theta) / b, np.full_like(theta, 1.0 / h)], axis=-1)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def generatrix_normal(a, b, h, theta0, theta1, x_model):
    """(n, 3) unit N ~ (1 - t) N0 + t N1 at model points x (n, 3) of the quad between rim
    angles theta0, theta1 (arrays), t the chord parameter of the point's generatrix."""
    apex = np.array([0.0, 0.0, h])
    base_hit = apex + (x_model - apex) * (h / (h - x_model[:, 2]))[:, None]
    b0 = np.stack([a * np.cos(theta0), b * np.sin(theta0), 0 * theta0], axis=-1)
    b1 = np.stack([a * np.cos(theta1), b * np.sin(theta1), 0 * theta1], axis=-1)
    chord = b1 - b0
    t = np.einsum("ij,ij->i", base_hit - b0, chord) / np.einsum("ij,ij->i", chord, chord)
    n = (1 - t)[:, None] * analytic_normal(a, b, h, theta0) + t[:, None] * analytic_normal(a, b, h, theta1)
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def interpolate_in(mesh, tri, point):
    """The mesh's interpolation normal at ``point`` by barycentric interpolation in triangle
    ``tri`` (renormalised), and the barycentrics."""
    p = mesh.positions[mesh.triangles[tri]]
    # Barycentrics of a point in the triangle's plane (least squares; the point lies in it).
    m = np.stack([p[1] - p[0], p[2] - p[0]], axis=1)
    l12 = np.linalg.lstsq(m, point - p[0], rcond=None)[0]
    lam = np.array([1 - l12.sum(), *l12])
    n = lam @ mesh.interpolation_normals[mesh.triangles[tri]]
    return n / np.linalg.norm(n), lam


@settings(max_examples=25)
@given(valid_bodies(), st.integers(3, 40), st.data())
def test_interpolated_normal_is_the_generatrix_normal(body, n, data):
    a, b, h, plane = body
    mesh = TruncatedEllipticCone(a, b, h, plane).tessellate(segments=n)
    i = data.draw(st.integers(0, n - 1))
    t = data.draw(st.floats(0.0, 1.0))
    theta0, theta1 = mesh.angles[i], mesh.angles[(i + 1) % n] + (2 * math.pi if i == n - 1 else 0.0)
    b0, b1 = mesh.positions[i], mesh.positions[(i + 1) % n]
    t0, t1 = mesh.positions[n + i], mesh.positions[n + (i + 1) % n]
    apex = np.array([0.0, 0.0, h])
    top_of = np.linalg.norm(t0 - apex) / np.linalg.norm(b0 - apex), np.linalg.norm(t1 - apex) / np.linalg.norm(b1 - apex)
    base_point = (1 - t) * b0 + t * b1
    # Where this generatrix crosses the quad: from the base chord to the top rim's chord
    # (apex + mu (base_point - apex) = t0 + u (t1 - t0), solved in the quad's plane).
    mu_top, _ = np.linalg.lstsq(np.stack([base_point - apex, t0 - t1], axis=1), t0 - apex, rcond=None)[0]
    assert min(top_of) > 0
    expected = generatrix_normal(a, b, h, np.array([theta0]), np.array([theta1]), base_point[None])[0]
    normals = []
    for s in np.linspace(0.0, 1.0, 6):
        mu = (1 - s) * mu_top + s * 1.0
        x = apex + mu * (base_point - apex)
        for tri in (i, n + i):  # the quad's two triangles; use the one holding x
            nrm, lam = interpolate_in(mesh, tri, x)
            if lam.min() >= -1e-9:
                normals.append(nrm)
    assert len(normals) >= 6
    # Constant along the line through the apex, and the generatrix normal.
    assert np.abs(np.array(normals) - expected).max() < 1e-9


@settings(max_examples=25)
@given(valid_bodies(), st.integers(3, 40), st.data())
def test_both_triangles_agree_on_the_diagonal(body, n, data):
    a, b, h, plane = body
    mesh = TruncatedEllipticCone(a, b, h, plane).tessellate(segments=n)
    i = data.draw(st.integers(0, n - 1))
    s = data.draw(st.floats(0.0, 1.0))
    d0, d1 = mesh.triangles[i, 0], mesh.triangles[i, 2]  # the diagonal: base i to top i+1
    assert set(mesh.triangles[n + i]) >= {d0, d1}
    x = (1 - s) * mesh.positions[d0] + s * mesh.positions[d1]
    (na, _), (nb, _) = interpolate_in(mesh, i, x), interpolate_in(mesh, n + i, x)
    assert np.abs(na - nb).max() < 1e-12


def test_exported_and_surface_normals_stay_unit(default_body, tmp_path):
    from shadelab.geometry.export import export_mesh

    mesh = default_body.tessellate(segments=12)
    assert np.allclose(np.linalg.norm(mesh.normals, axis=1), 1.0)
    lengths = np.linalg.norm(mesh.interpolation_normals, axis=1)
    assert (lengths[12:24] < 0.99).all()  # the top rim's side normals are the weighted ones
    export_mesh(mesh, tmp_path / "m.ply")
    loaded = trimesh.load(tmp_path / "m.ply", process=False)
    assert np.allclose(np.linalg.norm(loaded.vertex_normals, axis=1), 1.0, atol=1e-6)


def test_frame_record_carries_the_normals_as_interpolated():
    base = Scene.default().updated({"tessellation.segments": 10, "render.width": 32, "render.height": 24})
    r = Renderer()
    for shading, side, weighted in [("phong", "generatrix", True), ("phong", "triangle", False),
                                    ("gouraud", "generatrix", False), ("flat", "generatrix", False)]:
        scene = base.updated({"render.shading": shading, "render.side_interpolation": side})
        r.render(scene)
        record = json.loads(json.dumps(frame_record(r.frame)))
        normals = np.array(record["mesh"]["normals"])
        assert record["render"]["side_interpolation"] == side
        want = r.mesh.interpolation_normals if weighted else r.mesh.normals
        assert np.array_equal(normals, want)
        assert np.allclose(np.linalg.norm(normals, axis=1), 1.0) != weighted


# ---- the picture: the crease is gone ----------------------------------------------------

def _phong_colour(scene, frame, n_world, p_world):
    """The Phong model (R.V) by hand, clamped, in [0, 1]."""
    mat = scene.material()
    light = np.array(scene["light.position"])
    l = light - p_world
    l /= np.linalg.norm(l, axis=1, keepdims=True)
    v = frame.camera.eye_world - p_world
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    nl = np.einsum("ij,ij->i", n_world, l)
    r = 2 * nl[:, None] * n_world - l
    spec = np.where(nl > 0, np.maximum(0, np.einsum("ij,ij->i", r, v)) ** mat.shininess, 0.0)
    rgb = (np.multiply(mat.ambient, scene["light.ambient"])
           + np.multiply(mat.diffuse, scene["light.diffuse"]) * np.maximum(0, nl)[:, None]
           + np.multiply(mat.specular, scene["light.specular"]) * spec[:, None])
    return np.clip(rgb, 0, 1)


def _side_pixels(renderer, scene):
    """Image, expected colour and quad index of every side pixel of a 6-segment body."""
    img = renderer.render(scene).astype(float)
    frame, mesh = renderer.frame, renderer.mesh
    vis = renderer.framebuffer.vis_tri
    tri_i = renderer.drawn.setup.tri_i
    orig = np.where(vis >= 0, tri_i[np.maximum(vis, 0), ORIG], 0)
    orig = np.where(orig < 0, -1 - orig, orig)
    n = mesh.segments
    poly = np.where(vis >= 0, mesh.triangle_polygon[orig], -1)
    ys, xs = np.nonzero((poly >= 0) & (poly < n))
    p_world = seen_world_points(renderer, ys, xs)
    m = frame.world_from_model
    p_model = (p_world - m[:3, 3]) @ np.linalg.inv(m[:3, :3]).T
    quad = poly[ys, xs]
    theta0 = mesh.angles[quad]
    theta1 = np.where(quad == n - 1, 2 * math.pi, mesh.angles[(quad + 1) % n])
    body = renderer.mesh.body
    q = body.quadric
    n_model = generatrix_normal(q.a, q.b, q.h, theta0, theta1, p_model)
    n_world = n_model @ m[:3, :3].T
    n_world /= np.linalg.norm(n_world, axis=1, keepdims=True)
    expected = np.full(img.shape, np.nan)
    expected[ys, xs] = _phong_colour(scene, frame, n_world, p_world) * 255
    tri = np.where(vis >= 0, orig, -1)
    return img, expected, poly, tri


def _diagonal_jumps(img, expected, poly, tri, n):
    """|observed - expected| colour step between horizontal neighbours in the same side quad
    but in its two different triangles: the step across a diagonal."""
    same_quad = (poly[:, 1:] == poly[:, :-1]) & (poly[:, 1:] >= 0) & (poly[:, 1:] < n)
    across = same_quad & (tri[:, 1:] != tri[:, :-1])
    step = (img[:, 1:] - img[:, :-1]) - (expected[:, 1:] - expected[:, :-1])
    return np.abs(step[across]), int(across.sum())


SCENE_6 = {"tessellation.segments": 6, "render.width": 240, "render.height": 180, "material.model": "phong",
           "render.shading": "phong", "object.rotation": [-75.0, 0.0, 15.0], "light.position": [1.5, 1.0, 3.0]}


def test_no_crease_at_6_segments(renderer):
    scene = Scene.default().updated(SCENE_6)
    img, expected, poly, tri = _side_pixels(renderer, scene)
    side = np.isfinite(expected[..., 0])
    assert side.sum() > 3000
    # Every side pixel is the generatrix-interpolated shading, to 1 level ...
    assert np.abs(img[side] - np.round(expected[side])).max() <= 1
    # ... so across every diagonal the colour steps exactly as the smooth shading does.
    jumps, pairs = _diagonal_jumps(img, expected, poly, tri, 6)
    assert pairs > 50 and jumps.max() <= 1.5  # two pixels each within the 1-level rounding


def test_triangle_interpolation_brings_the_crease_back(renderer):
    scene = Scene.default().updated(SCENE_6 | {"render.side_interpolation": "triangle"})
    img, expected, poly, tri = _side_pixels(renderer, scene)
    jumps, pairs = _diagonal_jumps(img, expected, poly, tri, 6)
    assert pairs > 50 and jumps.max() > 10


@pytest.mark.parametrize("shading", ["flat", "gouraud"])
def test_side_interpolation_leaves_flat_and_gouraud_alone(renderer, shading):
    scene = Scene.default().updated(SCENE_6 | {"render.shading": shading, "render.width": 96,
                                               "render.height": 72})
    a = renderer.render(scene)
    b = renderer.render(scene.updated({"render.side_interpolation": "triangle"}))
    assert np.array_equal(a, b)
