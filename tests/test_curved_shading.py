"""Smooth shading on the doubly curved bodies, measured as for the cone
(tests/test_side_interpolation.py): the image against the Phong model evaluated by hand with
the *analytic* normal of the true surface at each pixel's surface point (the seen point
pushed onto the sphere along its radius). No crease on triangle edges: across every pair of
horizontal neighbours in different triangles the colour steps as the analytic shading does,
to within the rounding of two pixels. The torus hull's tube: its normal field
(geometry/normal_field.py), per pixel only, in the float buffers as in the image."""
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, strategies as st

from shadelab import Scene
from shadelab.geometry.normal_field import TorusTube
from shadelab.pipeline.attribute_planes import plane_keys
from shadelab.pipeline.buffers import encode_colour
from pixels import seen_world_points
from test_side_interpolation import _phong_colour
from shadelab.pipeline.setup import ORIG

SCENE = {"body.preset": "sphere", "render.width": 200, "render.height": 150, "material.model": "phong",
         "render.shading": "phong", "light.position": [1.5, 1.0, 3.0]}


def _against_analytic(renderer, img, scene, pixels, n_world, p_world):
    """(|image - analytic| at the body's pixels, steps across triangle edges beyond the
    analytic ones, count of such pairs) for the image the renderer just drew, the analytic
    one being the Phong model with unit normals n_world at surface points p_world (world
    space) of the pixels (ys, xs)."""
    ys, xs = pixels
    vis = renderer.framebuffer.vis_tri
    expected = np.full(img.shape, np.nan)
    expected[ys, xs] = _phong_colour(scene, renderer.frame, n_world, p_world) * 255
    diff = np.abs(img[ys, xs] - expected[ys, xs])
    tri_i = renderer.drawn.setup.tri_i
    orig = np.where(vis >= 0, tri_i[np.maximum(vis, 0), ORIG], -1)
    across = (orig[:, 1:] != orig[:, :-1]) & (vis[:, 1:] >= 0) & (vis[:, :-1] >= 0)
    step = (img[:, 1:] - img[:, :-1]) - (expected[:, 1:] - expected[:, :-1])
    return diff, np.abs(step[across]), int(across.sum())


@pytest.mark.parametrize("tol", [1e-2, 1e-3])
def test_sphere_per_pixel_normal_follows_the_true_surface(renderer, tol):
    scene = Scene.default().updated(SCENE | {"tessellation.tolerance": tol})
    img = renderer.render(scene).astype(float)
    frame = renderer.frame
    vis = renderer.framebuffer.vis_tri
    ys, xs = np.nonzero(vis >= 0)
    p_world = seen_world_points(renderer, ys, xs)
    m = frame.world_from_model
    centre = m[:3, 3] + m[:3, :3] @ (np.zeros(3) - renderer.mesh_data.centre)  # the sphere's centre in world
    n_world = p_world - centre
    n_world /= np.linalg.norm(n_world, axis=1, keepdims=True)
    on_surface = centre + n_world * np.linalg.norm(m[:3, 0])  # radius 1 times the scale
    diff, jumps, pairs = _against_analytic(renderer, img, scene, (ys, xs), n_world, on_surface)
    print(f"tol {tol}: |image - analytic| max {diff.max():.1f}, mean {diff.mean():.2f} levels; "
          f"edge jumps max {jumps.max():.1f} over {pairs} pairs")
    assert pairs > 100
    # On a sphere the vertex normals are the vertices' radial directions, so their linear
    # interpolation is the seen point's radial direction: the analytic normal exactly, at
    # any tolerance. What is left is the 8-bit rounding and the point's own offset (at most
    # the tolerance) in L and V: within two levels everywhere, and no step at the edges.
    assert diff.max() <= 2.0
    assert jumps.max() <= 2.0


def test_ellipsoid_per_pixel_shading_converges_to_the_analytic_one(renderer):
    """On an ellipsoid the interpolated vertex normals are not the analytic normal: the
    image is compared with the Phong model at each pixel's surface point (the seen point
    carried onto the surface along the ray from the centre in sphere space) with the
    implicit gradient there. The difference must shrink as the tolerance falls."""
    axes = np.array([1.0, 0.6, 0.8])
    errors = []
    for tol in (1e-2, 1e-3):
        scene = Scene.default().updated(SCENE | {"body.preset": "none", "body.kind": "ellipsoid", "body.a": 1.0,
                                                 "body.b": 0.6, "body.height": 1.6, "tessellation.tolerance": tol})
        img = renderer.render(scene).astype(float)
        frame = renderer.frame
        vis = renderer.framebuffer.vis_tri
        ys, xs = np.nonzero(vis >= 0)
        p_world = seen_world_points(renderer, ys, xs)
        m = frame.world_from_model
        lin = m[:3, :3]
        p_model = np.linalg.solve(lin, (p_world - m[:3, 3]).T).T  # world_from_model holds the centre
        u = p_model / axes
        y_model = u / np.linalg.norm(u, axis=1, keepdims=True) * axes
        n_model = y_model / axes ** 2
        n_world = n_model @ np.linalg.inv(lin)  # normals by the inverse transpose
        n_world /= np.linalg.norm(n_world, axis=1, keepdims=True)
        expected = _phong_colour(scene, frame, n_world, y_model @ lin.T + m[:3, 3]) * 255
        diff = np.abs(img[ys, xs] - expected)
        errors.append((diff.max(), diff.mean()))
        print(f"ellipsoid tol {tol}: |image - analytic| max {diff.max():.1f}, mean {diff.mean():.2f} levels")
    assert errors[1][1] < errors[0][1] and errors[1][0] <= errors[0][0]


def _paraboloid_surface(x, a, b, h):
    """The seen model point carried onto z = (x/a)^2 + (y/b)^2 in sphere space (the inverse
    of projective.py's map, pushed along the sphere's radius, mapped back), and the implicit
    gradient there."""
    w = np.stack([2 * x[:, 0] / (a * (x[:, 2] + 1)), 2 * x[:, 1] / (b * (x[:, 2] + 1)),
                  (x[:, 2] - 1) / (x[:, 2] + 1)], axis=1)
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    y = np.stack([a * w[:, 0], b * w[:, 1], 1 + w[:, 2]], axis=1) / (1 - w[:, 2])[:, None]
    n = np.stack([2 * y[:, 0] / a ** 2, 2 * y[:, 1] / b ** 2, -np.ones(len(y))], axis=1)
    return y, n


def _hyperboloid_surface(x, a, b, c):
    """The same for (z/c)^2 - (x/a)^2 - (y/b)^2 = 1 (map w -> (a u, b v, c) / w3)."""
    w = np.stack([x[:, 0] * c / (a * x[:, 2]), x[:, 1] * c / (b * x[:, 2]), c / x[:, 2]], axis=1)
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    y = np.stack([a * w[:, 0], b * w[:, 1], np.full(len(w), c)], axis=1) / w[:, 2:3]
    n = np.stack([y[:, 0] / a ** 2, y[:, 1] / b ** 2, -y[:, 2] / c ** 2], axis=1)
    return y, n


def _torus_surface(x, R, r):
    """The seen point carried onto the outer half-torus along its tube circle's radius."""
    rho = np.hypot(x[:, 0], x[:, 1])
    e = np.stack([x[:, 0], x[:, 1], np.zeros(len(x))], axis=1) / rho[:, None]
    d = (rho - R)[:, None] * e + x[:, 2:3] * np.array([0.0, 0.0, 1.0])
    n = d / np.linalg.norm(d, axis=1, keepdims=True)
    return R * e + r * n, n


# (preset, surface, parameters, top plane heights with their normals: the discs and cut faces)
CURVED = {
    "paraboloid_segment": (_paraboloid_surface, (0.8, 0.6, 1.5), [(1.5, 1.0)]),
    "truncated_hyperboloid": (_hyperboloid_surface, (0.5, 0.5, 0.8), [(2.0, 1.0)]),
    "torus_hull": (_torus_surface, (1.0, 0.35), [(0.35, 1.0), (-0.35, -1.0)]),
}


def _measure_against_analytic(renderer, scene, surface, params, discs):
    """(|image - analytic| per pixel, steps across triangle edges beyond the analytic ones, count
    of such pairs): the analytic image is the Phong model with the true normal at each pixel's
    surface point (the seen point carried onto the true surface; on a disc, the disc's own)."""
    img = renderer.render(scene).astype(float)
    frame = renderer.frame
    vis = renderer.framebuffer.vis_tri
    ys, xs = np.nonzero(vis >= 0)
    p_world = seen_world_points(renderer, ys, xs)
    m = frame.world_from_model
    x = (np.c_[p_world, np.ones(len(p_world))] @ np.linalg.inv(m).T)[:, :3]
    y, n = surface(x, *params)
    size = float(np.abs(x).max())
    for z, nz in discs:  # pixels on a flat face keep the face's point and normal
        flat = np.abs(x[:, 2] - z) <= 1e-9 * size
        y[flat], n[flat] = x[flat], np.array([0.0, 0.0, nz])
    y_world = y @ m[:3, :3].T + m[:3, 3]
    n_world = n @ np.linalg.inv(m[:3, :3])  # normals by the inverse transpose
    n_world /= np.linalg.norm(n_world, axis=1, keepdims=True)
    return _against_analytic(renderer, img, scene, (ys, xs), n_world, y_world)


# The largest |image - analytic| and edge step (levels) allowed per body at 1e-2 and 1e-3:
# the sphere's two levels for all. Paraboloid and hyperboloid: per pixel interpolates the
# implicit gradient (affine in the point, so exactly the gradient at the seen point:
# convex_body.py), and what is left is rounding and the seen point's offset in L and V
# (measured at 1e-2: hyperboloid 0.7 levels, paraboloid 0.8; with the unit normals
# interpolated instead, 2.4 and 1.9: the unit normals' interpolation was 1.2 degrees off on
# the hyperboloid's 300 triangles). The torus hull: per pixel its tube's normal is
# evaluated at the seen point (geometry/normal_field.py: exactly the normal at the point
# this test carries it to), not interpolated; with unit normals interpolated it creased
# along the trapezoids' diagonals, 11.8 levels at 1e-2.
LIMITS = {"paraboloid_segment": (2.0, 2.0), "truncated_hyperboloid": (2.0, 2.0), "torus_hull": (2.0, 2.0)}


@pytest.mark.slow  # six renders read back pixel by pixel (seen_world_points)
@pytest.mark.parametrize("preset", sorted(CURVED))
def test_curved_bodies_shade_as_their_analytic_normals(renderer, preset):
    """Paraboloid, hyperboloid sheet, torus hull: the image against the analytic one, at
    tolerances 1e-2 and 1e-3: every pixel and every step between neighbours in different
    triangles (a crease on a diagonal, a seam at a rim) within LIMITS of the analytic one,
    and the mean difference not growing as the tolerance falls. (At both tolerances the
    mean is now the 8-bit rounding's own, about 0.25 levels: "not growing" allows its
    sampling noise, four standard deviations of a mean of k uniform rounding errors,
    4 x 0.29 / sqrt(k) levels.)"""
    surface, params, discs = CURVED[preset]
    results = []
    for tol, limit in zip((1e-2, 1e-3), LIMITS[preset]):
        scene = Scene.default().updated(SCENE | {"body.preset": preset, "tessellation.tolerance": tol})
        diff, jumps, pairs = _measure_against_analytic(renderer, scene, surface, params, discs)
        print(f"{preset} tol {tol}: |image - analytic| max {diff.max():.1f}, mean {diff.mean():.2f} levels; "
              f"edge jumps max {jumps.max():.1f}, 99th percentile {np.percentile(jumps, 99):.1f} over {pairs} pairs")
        assert pairs > 100
        assert diff.max() <= limit and jumps.max() <= limit
        results.append((diff.mean(), diff.size))
    assert results[1][0] <= results[0][0] + 4 * 0.29 * (1 / results[0][1] + 1 / results[1][1]) ** 0.5


TORUS = SCENE | {"body.preset": "torus_hull", "tessellation.tolerance": 1e-2}


def _tube_normals(x, R):
    """The outer half-torus's unit normal at model points x (axis z, centre 0), by hand:
    from the nearest point of the axis circle to x."""
    e = x[:, :2] / np.hypot(x[:, 0], x[:, 1])[:, None]
    d = np.c_[x[:, :2] - R * e, x[:, 2]]
    return d / np.linalg.norm(d, axis=1, keepdims=True)


@pytest.mark.parametrize("shading, side, field_used", [("gouraud", "generatrix", False), ("flat", "generatrix", False),
                                                     ("phong", "triangle", False), ("phong", "generatrix", True)])
def test_torus_normal_field_is_per_pixel_only(renderer, shading, side, field_used):
    """Flat and Gouraud light vertex and face normals, exact there: the tube's normal field
    changes nothing in them (the image is that of the same mesh without the field); nor per
    pixel with side interpolation "triangle" (unit normals interpolated on every body: the
    crease shown). Per pixel by default it does (without it the diagonals crease, by more
    than 5 levels)."""
    scene = Scene.default().updated(TORUS | {"render.shading": shading, "render.side_interpolation": side})
    renderer.render(scene)
    mesh = renderer.mesh
    assert mesh.normal_field is not None and 0 < mesh.normal_field.triangles.sum() < len(mesh.triangles)
    # Both drawn as given meshes (new objects): placed alike, about their bounding box's centre.
    with_field = renderer.render(scene, mesh=replace(mesh)).astype(int)
    without = renderer.render(scene, mesh=replace(mesh, normal_field=None)).astype(int)
    difference = np.abs(with_field - without).max()
    if field_used:
        assert difference > 5
    else:
        assert difference == 0


# From inside (the eye 0.1 from the centre, inside the hull's central slab): only back
# faces are seen, whose normals the gather flips.
_INSIDE = {"camera.distance": 0.1, "render.cull": False}


@pytest.mark.parametrize("view, flip", [("outside", 1.0), ("inside", -1.0)])
def test_torus_buffers_hold_the_normal_the_image_used(renderer, view, flip):
    """One source of truth: the float buffers (and the probe, term views and report read
    them) hold the tube's field normal at every tube pixel, the closed form at the
    buffer's own point to float32 rounding (negated on the back faces seen from inside),
    and not the interpolated one (the control: that is up to 0.018 rad off at 1e-2);
    their colour encodes to the image exactly."""
    scene = Scene.default().updated(TORUS | (_INSIDE if view == "inside" else {}))
    image = renderer.render(scene)
    b = renderer.render_buffers(scene)
    mesh, frame = renderer.mesh, renderer.frame
    assert np.array_equal(encode_colour(b["colour"], b["mask"], frame.settings), image)
    mask = b["mask"]
    triangle = np.where(mask, b["triangle"], 0).astype(np.int64)
    tube = mask & mesh.normal_field.triangles[triangle]
    assert tube.sum() > 1000
    m = frame.world_from_model
    p_world = b["position"][tube].astype(float)
    x = (p_world - m[:3, 3]) @ np.linalg.inv(m[:3, :3]).T
    want = flip * _tube_normals(x, 1.0) @ m[:3, :3].T
    want /= np.linalg.norm(want, axis=1, keepdims=True)
    got = b["normal"][tube].astype(float)
    assert np.abs(np.linalg.norm(got, axis=1) - 1).max() < 1e-5
    assert np.linalg.norm(got - want, axis=1).max() < 2e-5  # float32 points and normals
    # The interpolated unit normals at the same pixels (the buffers' own weights).
    corners = mesh.triangles[triangle[tube]]
    q = b["weights"][tube].astype(float)
    n_model = np.einsum("kc,kcd->kd", q, mesh.normals[corners])
    interpolated = flip * n_model @ m[:3, :3].T
    interpolated /= np.linalg.norm(interpolated, axis=1, keepdims=True)
    assert np.linalg.norm(interpolated - want, axis=1).max() > 5e-3


def test_torus_tube_quads_are_one_plane_key_each(renderer):
    """The gather never reads a tube triangle's interpolated normal, so only its points
    need be affine: each planar quad of the tube is one attribute-plane key (two
    triangles, one run of samples), where without the field each triangle is a key of its
    own (its vertex normals are not affine over the quad: the crease); off the tube the
    keys are the same."""
    renderer.render(Scene.default().updated(TORUS))
    mesh = renderer.mesh
    field, polygon = mesh.normal_field.triangles, mesh.triangle_polygon
    keys = plane_keys(mesh, mesh.interpolation_normals, field).key
    plain = plane_keys(mesh, mesh.interpolation_normals).key
    assert np.bincount(polygon[field]).max() == 2  # the tube's polygons: quads, two triangles each
    pairs = np.unique(np.c_[keys[field], polygon[field]], axis=0)
    assert len(pairs) == len(np.unique(keys[field])) == len(np.unique(polygon[field]))  # one key a quad
    assert len(np.unique(plain[field])) == field.sum()
    off = np.unique(np.c_[keys[~field], plain[~field]], axis=0)
    assert len(off) == len(np.unique(keys[~field])) == len(np.unique(plain[~field]))
    assert not set(keys[field]) & set(keys[~field])


@given(st.floats(0.5, 4.0), st.floats(0.05, 0.95), st.floats(0.0, 2 * np.pi), st.floats(-np.pi / 2, np.pi / 2),
       st.floats(-0.9, 2.0), st.lists(st.floats(-3.0, 3.0), min_size=6, max_size=6))
def test_tube_field_is_the_torus_normal_along_the_tube_radius(R, ratio, theta, phi, offset, frame):
    """TorusTube.normals, the formula the per-pixel pass and OpenGL evaluate: at a point of
    the torus (any centre, any axis) the outward normal in closed form
    (cos phi e(theta) + sin phi a); at any point on the same tube radius (offset by
    ``offset`` r, inside the tube or out) the same normal: so at the polyhedron's chord point
    it is the true normal at the point carried to the surface along that radius."""
    r = ratio * R
    centre = np.array(frame[:3])
    axis = np.array(frame[3:]) + np.array([0.0, 0.0, 1e-3])
    axis /= np.linalg.norm(axis)
    u = np.cross(axis, [1.0, 0.0, 0.0] if abs(axis[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    w = np.cross(axis, u)
    e = np.cos(theta) * u + np.sin(theta) * w
    normal = np.cos(phi) * e + np.sin(phi) * axis
    field = TorusTube(centre, axis, R, np.ones(1, bool))
    for scale in (1.0, 1.0 + offset):
        x = centre + R * e + scale * r * normal
        np.testing.assert_allclose(field.normals(x[None])[0], normal, atol=1e-9)
