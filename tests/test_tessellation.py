"""The certified polyhedron: topology, placement and the deviation bound, checked
against independent computations (trimesh's closest points, numeric distances to
the true surface), never against shadelab's own numbers."""
import math
from collections import Counter

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings, strategies as st
from scipy import optimize

from shadelab import MAX_SEGMENTS, SceneError, TruncatedEllipticCone
from shadelab.geometry.deviation import segment_deviations
from shadelab.geometry.tessellate import uniform_angles

from conftest import valid_bodies


def check_topology(mesh, body):
    pos, tri = mesh.merged()
    # Every undirected edge in exactly two triangles, once in each direction: closed and consistently wound.
    directed = Counter(map(tuple, np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])))
    assert all(count == 1 for count in directed.values())
    assert all(directed.get((j, i), 0) == 1 for (i, j) in directed)
    assert len(pos) - len(directed) // 2 + len(tri) == 2  # Euler, triangles as faces
    poly_edges = {frozenset((mesh.vertex_ids[p[k]], mesh.vertex_ids[p[(k + 1) % len(p)]]))
                  for p in mesh.polygons for k in range(len(p))}
    assert len(pos) - len(poly_edges) + len(mesh.polygons) == 2  # Euler, polygons as faces
    assert len(poly_edges) == len(mesh.edges[0])
    # Outward: positive volume, and every polygon's plane has the whole polyhedron behind it.
    assert mesh.volume() > 0
    size = max(body.a, body.b, body.height)
    for poly in mesh.polygons:
        q = mesh.positions[poly]
        normal = np.cross(q[1] - q[0], q[2] - q[0])
        normal /= np.linalg.norm(normal)
        assert np.all((pos - q[0]) @ normal <= 1e-9 * size), "not convex, or wound inwards"
        assert np.all(np.abs((q - q[0]) @ normal) <= 1e-9 * size), "polygon not planar"


def check_on_surface(mesh, body):
    n = mesh.segments
    pos = mesh.positions
    base, top = pos[:n], pos[n:2 * n]
    a, b, h = body.a, body.b, body.height
    assert np.all(base[:, 2] == 0)
    assert np.allclose(np.hypot(base[:, 0] / a, base[:, 1] / b), 1, atol=1e-12)
    A, B, C, D = body.plane
    assert np.allclose(top @ np.array([A, B, C]) + D, 0, atol=1e-12 * math.sqrt(A * A + B * B + C * C) * max(a, b, h))
    assert np.allclose(np.hypot(top[:, 0] / a, top[:, 1] / b), 1 - top[:, 2] / h, atol=1e-12)
    # Copies of one rim point are bit-identical.
    for gid in range(2 * n):
        copies = pos[mesh.vertex_ids == gid]
        assert (copies == copies[0]).all()


@given(valid_bodies(), st.integers(3, 40))
def test_polyhedron_invariants_by_segments(params, n):
    body = TruncatedEllipticCone(*params)
    mesh = body.tessellate(segments=n)
    assert mesh.segments == n
    check_topology(mesh, body)
    check_on_surface(mesh, body)


@settings(max_examples=15)
@given(valid_bodies(), st.floats(2e-3, 5e-2))
def test_polyhedron_invariants_by_tolerance(params, rel_tol):
    body = TruncatedEllipticCone(*params)
    tol = rel_tol * max(body.a, body.b)
    mesh = body.tessellate(tolerance=tol)
    assert mesh.max_deviation <= tol
    check_topology(mesh, body)
    check_on_surface(mesh, body)
    stats = mesh.statistics()
    assert stats["watertight"] and stats["convex"] and stats["euler_characteristic"] == 2


def test_polygons_kept_caps_are_n_gons_sides_are_quads(default_body):
    mesh = default_body.tessellate(segments=12)
    sizes = sorted(len(p) for p in mesh.polygons)
    assert sizes == [4] * 12 + [12, 12]
    assert len(mesh.triangles) == 4 * 12 - 4
    edges, faces = mesh.edges
    assert len(edges) == 3 * 12 and (faces >= 0).all()


def test_side_normals_are_the_cones_and_caps_their_planes(default_body):
    mesh = default_body.tessellate(segments=16)
    n = 16
    a, b, h = default_body.a, default_body.b, default_body.height
    pos, nrm = mesh.positions, mesh.normals
    # Gradient of (x/a)^2 + (y/b)^2 - (1 - z/h)^2, computed here at each side vertex.
    for p, m in zip(pos[:2 * n], nrm[:2 * n]):
        g = np.array([2 * p[0] / a ** 2, 2 * p[1] / b ** 2, 2 * (1 - p[2] / h) / h])
        assert np.allclose(m, g / np.linalg.norm(g), atol=1e-12)
    assert np.allclose(nrm[2 * n:3 * n], [0, 0, -1])
    A, B, C, D = default_body.plane
    plane_n = np.array([A, B, C]) / math.sqrt(A * A + B * B + C * C)
    assert np.allclose(nrm[3 * n:], plane_n)  # points to the apex side here (f(apex) > 0)


# ---- the deviation bound, by dense sampling -------------------------------------------------

def _true_surface_samples(body, k=160):
    """Points on the true surface: both rims densely, the lateral surface, the caps."""
    t = np.linspace(0, 2 * np.pi, 8 * k, endpoint=False)
    rims = [body.base_point(t), body.top_point(t)]
    tt, ss = np.meshgrid(np.linspace(0, 2 * np.pi, k, endpoint=False), np.linspace(0, 1, 9))
    b, top = body.base_point(tt.ravel()), body.top_point(tt.ravel())
    lateral = b + ss.ravel()[:, None] * (top - b)
    r = np.sqrt(np.linspace(0, 1, 7))[:, None, None]
    caps = [(r * body.base_point(tt[0])).reshape(-1, 3)]
    centre_top = body.top_point(tt[0]).mean(axis=0)
    caps.append((centre_top + r * (body.top_point(tt[0]) - centre_top)).reshape(-1, 3))
    return np.concatenate(rims + [lateral] + caps)


def _distance_to_true_surface(body, x):
    """Distance from points inside the body to its surface: the smallest of the distances
    to the base plane, the cut plane and the cone (the union of rays from the apex through
    the base rim, minimised numerically over the rim parameter)."""
    A, B, C, D = body.plane
    d_base = x[:, 2]
    d_cut = np.abs(x @ np.array([A, B, C]) + D) / math.sqrt(A * A + B * B + C * C)
    apex = np.array([0.0, 0.0, body.height])
    ts = np.linspace(0, 2 * np.pi, 721)
    dirs = body.base_point(ts) - apex
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)

    def ray_distance(p, t):
        d = body.base_point(t) - apex
        d = d / np.linalg.norm(d)
        w = p - apex
        return np.linalg.norm(w - max(0.0, w @ d) * d)

    d_cone = np.empty(len(x))
    for i, p in enumerate(x):
        w = p - apex
        coarse = np.linalg.norm(w - np.maximum(0, dirs @ w)[:, None] * dirs, axis=1)
        j = int(np.argmin(coarse))
        res = optimize.minimize_scalar(lambda t: ray_distance(p, t), bounds=(ts[j] - 0.01, ts[j] + 0.01),
                                       method="bounded", options={"xatol": 1e-12})
        d_cone[i] = min(res.fun, coarse[j])
    return np.minimum(np.minimum(d_base, d_cut), d_cone)


@pytest.mark.parametrize("a, b, h, plane, mode", [
    (1.0, 0.6, 2.0, (0, 0.3, 1, -1.2), dict(tolerance=0.01)),
    (4.0, 1.0, 2.0, (0, 0, 1, -1.0), dict(tolerance=0.02)),
    (1.0, 0.6, 2.0, (1.0, 0.4, 1, -1.4), dict(tolerance=0.01)),   # steep oblique cut
    (1.0, 0.6, 2.0, (0, 0.3, 1, -1.2), dict(segments=7)),
    (3.0, 0.5, 1.0, (0.22, 0.0, 1, -0.7), dict(segments=5)),      # coarse, steep: exercises the fallback
])
@pytest.mark.slow  # seconds of work: left out of `make test-fast`
def test_deviation_bound_holds_both_ways(a, b, h, plane, mode):
    body = TruncatedEllipticCone(a, b, h, plane)
    mesh = body.tessellate(**mode)
    bound = mesh.max_deviation
    if "tolerance" in mode:
        assert bound <= mode["tolerance"]
    tm = mesh.to_trimesh(merge=True)
    # True surface -> polyhedron (trimesh's exact closest point on triangles).
    ys = _true_surface_samples(body)
    _, d_true_to_poly, _ = trimesh.proximity.closest_point(tm, ys)
    assert d_true_to_poly.max() <= bound * (1 + 1e-9) + 1e-12
    # Polyhedron -> true surface.
    rng = np.random.default_rng(7)
    xs = np.concatenate([tm.sample(1500, seed=3), tm.vertices, tm.triangles_center])
    d_poly_to_true = _distance_to_true_surface(body, xs[rng.permutation(len(xs))[:2500]])
    assert d_poly_to_true.max() <= bound * (1 + 1e-9) + 1e-12
    # The bound is not vacuous: the sampled worst case comes close to it.
    assert d_true_to_poly.max() >= 0.5 * bound


def test_bound_is_exact_at_the_base_rim():
    # For a frustum the base rim dominates and dist(rim point, chord) is the true distance.
    body = TruncatedEllipticCone(1.5, 0.5, 2.0, (0, 0, 1, -0.5))
    mesh = body.tessellate(segments=24)
    t = np.linspace(0, 2 * np.pi, 200_000, endpoint=False)
    _, d, _ = trimesh.proximity.closest_point(mesh.to_trimesh(merge=True), body.base_point(t[::20]))
    assert d.max() == pytest.approx(mesh.max_deviation, rel=1e-3)


def _fewest_uniform(body, eps):
    """The fewest uniform segments within eps: doubling from 3 to the first count within
    it, then bisection above the count before it (the deviation falls as the count grows).
    (A bisection over [3, 2^20] evaluated half a million segments first: seconds a call.)"""
    def within(n):
        d_base, d_top = segment_deviations(body, uniform_angles(n))
        return max(d_base.max(), d_top.max()) <= eps

    hi = 3
    while not within(hi):
        hi *= 2
    lo = hi // 2 + 1 if hi > 3 else 3  # hi // 2 was not within eps
    while lo < hi:
        mid = (lo + hi) // 2
        if within(mid):
            hi = mid
        else:
            lo = mid + 1
    return lo


@pytest.mark.slow  # seconds of work: left out of `make test-fast`
@pytest.mark.parametrize("eps", [1e-2, 1e-3, 1e-4, 1e-5])
def test_placement_beats_uniform_for_a_4_to_1_ellipse(eps):
    body = TruncatedEllipticCone(4.0, 1.0, 2.0, (0, 0, 1, -1.0))
    ours = body.tessellate(tolerance=eps).segments
    uniform = _fewest_uniform(body, eps)
    assert ours <= 0.70 * uniform, (ours, uniform)


def test_placement_is_denser_near_the_major_axis_ends():
    body = TruncatedEllipticCone(4.0, 1.0, 2.0, (0, 0, 1, -1.0))
    mesh = body.tessellate(tolerance=1e-3)
    t = mesh.angles
    steps = np.diff(np.append(t, 2 * np.pi))
    chords = np.linalg.norm(np.diff(body.base_point(np.append(t, 0.0)), axis=0), axis=1)
    mid = (t + steps / 2) % np.pi
    near_major = chords[np.minimum(mid, np.pi - mid) < 0.2]
    near_minor = chords[np.abs(mid - np.pi / 2) < 0.2]
    # Equal sagitta kappa L^2 / 8 makes L scale as kappa^-1/2; the curvature is a / b^2 at
    # the major axis ends and b / a^2 at the minor ones, (a/b)^3 = 64 times less, so the
    # chords there should be about 8 times shorter.
    assert near_major.mean() < 0.2 * near_minor.mean()


def test_volume_converges_within_the_steiner_bound(default_body):
    true_v, true_s = default_body.volume(), default_body.area()
    previous = math.inf
    for eps in [1e-1, 1e-2, 1e-3, 1e-4, 1e-5]:
        mesh = default_body.tessellate(tolerance=eps)
        gap = true_v - mesh.volume()
        # Inscribed, and K lies within eps of K_n: V(K) - V(K_n) <= eps S + O(eps^2).
        assert 0 < gap <= eps * true_s * 1.01 + 10 * eps ** 2
        assert gap < previous
        previous = gap
        assert 0 < true_s - mesh.area() <= 2 * eps * true_s + 10 * eps ** 2


def test_uniform_segments_are_uniform(default_body):
    mesh = default_body.tessellate(segments=10)
    assert np.allclose(mesh.angles, np.arange(10) * 2 * np.pi / 10)


@pytest.mark.parametrize("mode, words", [
    (dict(tolerance=0.0), "tessellation.tolerance"),
    (dict(tolerance=-1.0), "tessellation.tolerance"),
    (dict(tolerance=math.nan), "tessellation.tolerance"),
    (dict(tolerance=1e-14), "would need about"),
    (dict(segments=2), "tessellation.segments"),
    (dict(segments=3.5), "tessellation.segments"),
    (dict(segments=MAX_SEGMENTS + 1), "tessellation.segments"),
    (dict(), "exactly one"),
    (dict(tolerance=0.1, segments=5), "exactly one"),
])
def test_bad_accuracy_refused(default_body, mode, words):
    with pytest.raises(SceneError, match=words):
        default_body.tessellate(**mode)


def test_huge_tolerance_gives_three_segments(default_body):
    assert default_body.tessellate(tolerance=100.0).segments == 3


@given(st.integers(3, 5000))
def test_balanced_cap_triangulation_tiles_the_polygon(n):
    from shadelab.geometry.tessellate import balanced_triangulation

    t = balanced_triangulation(n)
    assert t.shape == (n - 2, 3)
    a = np.arange(n) * 2 * np.pi / n
    p = np.c_[np.cos(a), np.sin(a)]
    q = p[t]
    area = 0.5 * ((q[:, 1, 0] - q[:, 0, 0]) * (q[:, 2, 1] - q[:, 0, 1])
                  - (q[:, 1, 1] - q[:, 0, 1]) * (q[:, 2, 0] - q[:, 0, 0]))
    # All counter-clockwise and adding up to the polygon: a tiling of the convex n-gon.
    assert (area > 0).all()
    assert area.sum() == pytest.approx(0.5 * n * np.sin(2 * np.pi / n), rel=1e-9)


def test_balanced_triangulation_is_shallow():
    from shadelab.geometry.tessellate import balanced_triangulation

    # No vertex of the 4096-gon is a corner of more than about 2 log2(n) triangles
    # (a fan's vertex 0 is a corner of all 4094).
    t = balanced_triangulation(4096)
    assert np.bincount(t.ravel()).max() <= 2 * 12 + 3


def test_a_mesh_holds_its_arrays_in_c_order():
    """The pipeline's kernels are compiled per array layout: a Mesh made from Fortran-order
    arrays keeps their values in C order (else its first frame compiles the passes again)."""
    from dataclasses import replace

    from shadelab import Scene
    from shadelab.solid import body_of, mesh_of

    scene = Scene.default().updated({"tessellation.segments": 12})
    mesh = mesh_of(scene, body_of(scene))
    names = ("positions", "normals", "triangles", "triangle_polygon")
    given = {n: np.asfortranarray(getattr(mesh, n)) for n in names}
    assert not given["triangles"].flags.c_contiguous and not given["positions"].flags.c_contiguous
    made = replace(mesh, **given, interpolation_normals=None)
    for n in names:
        assert getattr(made, n).flags.c_contiguous and np.array_equal(getattr(made, n), getattr(mesh, n))
    assert made.interpolation_normals is made.normals
