"""The general body (geometry/convex_body.py): every kind, cut by random planes.

Expected values come from outside the code under test: the cone's closed-form volume
(TruncatedEllipticCone), sector and prism volumes and areas in closed form, scipy's
adaptive quadrature of the kept height over the base, trimesh's closest points (surface to
polyhedron) and a dense search over the generatrices (polyhedron to surface)."""
import math

import numpy as np
import pytest
import trimesh
from hypothesis import example, given, settings, strategies as st
from scipy import integrate

from shadelab import Scene, TruncatedEllipticCone
from shadelab.errors import SceneError
from shadelab.geometry.bodies import build_body
from shadelab.geometry.convex_body import APEX, MIN_THICKNESS, ConvexBody
from shadelab.geometry.ellipsoid import Ellipsoid
from shadelab.geometry.quadric import EllipticCone, EllipticCylinder

CONE = EllipticCone(1.0, 0.6, 2.0)
BASE = (0.0, 0.0, -1.0, 0.0)
REASONS = ("nothing is left", "a sliver")


def random_plane_through(rng, quadric, lo_z, hi_z, keep_apex_side=None):
    """A plane through a random point inside the solid, with a random normal."""
    while True:
        p = rng.uniform([-quadric.a, -quadric.b, lo_z], [quadric.a, quadric.b, hi_z])
        if quadric.inside(p[None], 0.0)[0] and (not hasattr(quadric, "h") or p[2] < quadric.h):
            break
    n = rng.normal(size=3)
    n /= np.linalg.norm(n)
    d = -float(n @ p)
    if keep_apex_side is False and n @ [0, 0, quadric.h] + d < 0:
        n, d = -n, -d  # the default cone's convention: the side without the apex is kept
    return (*n, d)


def random_plane_through_ellipsoid(rng, q):
    u = rng.normal(size=3)
    u *= rng.uniform(0, 1) ** (1 / 3) / np.linalg.norm(u)
    p = u * q.axes
    n = rng.normal(size=3)
    n /= np.linalg.norm(n)
    return (*n, -float(n @ p))


def distance_to_ellipsoid(q, x):
    """Distance from points x inside the ellipsoid to its surface: the nearest point is
    a_i^2 x_i / (a_i^2 + t) with t in (-min a_i^2, 0] the root of sum (a_i x_i / (a_i^2 + t))^2 = 1,
    found by bisection (the sum falls monotonically in t)."""
    a2 = q.axes ** 2
    lo = np.full(len(x), -a2.min() * (1 - 1e-15))
    hi = np.zeros(len(x))
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        f = ((q.axes * x / (a2 + mid[:, None])) ** 2).sum(axis=1) - 1.0
        lo, hi = np.where(f > 0, mid, lo), np.where(f > 0, hi, mid)
    t = 0.5 * (lo + hi)
    y = a2 * x / (a2 + t[:, None])
    return np.linalg.norm(x - y, axis=1)


def sampled_distance(body, mesh, count, rng):
    """Largest distance of ``count`` random true surface points of a doubly curved body (the
    images of sphere-space directions its planes keep) from the polyhedron (trimesh)."""
    u = rng.normal(size=(count, 3))
    w = u / np.linalg.norm(u, axis=1, keepdims=True)
    sph = body._sphere
    w = w[np.all(w @ sph.planes[:, :3].T + sph.planes[:, 3] <= 0, axis=1)]
    pos, tri = mesh.merged()
    _, dist, _ = trimesh.proximity.closest_point(trimesh.Trimesh(pos, tri, process=False), sph.to_real(w))
    return float(dist.max())


def default_cone_with(rng):
    return ConvexBody(CONE, [BASE, random_plane_through(rng, CONE, 0.0, 2.0, keep_apex_side=False)], "cone")


def _planes_of_default_cone(count, seed):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        out.append(random_plane_through(rng, CONE, 0.0, 2.0, keep_apex_side=False))
    return out


def _body_or_reason(plane):
    try:
        return ConvexBody(CONE, [BASE, plane], "cone"), None
    except SceneError as error:
        return None, str(error)


@pytest.mark.slow
def test_all_2000_random_planes_through_the_default_cone_give_a_body_or_a_reason():
    outcomes = [_body_or_reason(p) for p in _planes_of_default_cone(2000, seed=27)]
    reasons = [r for b, r in outcomes if b is None]
    assert all(any(w in r for w in REASONS) for r in reasons), reasons
    # Every body made is a solid: positive volume and at least the smallest thickness.
    for body, _ in outcomes:
        if body is not None:
            assert 2 * body.volume() / body.area() > MIN_THICKNESS * body.size
    assert len(reasons) < 20  # a random interior point leaves a slice of the cone on its far side


def test_random_planes_through_the_default_cone_give_a_body_or_a_reason():
    outcomes = [_body_or_reason(p) for p in _planes_of_default_cone(60, seed=3)]
    assert all(b is not None or any(w in r for w in REASONS) for b, r in outcomes)
    assert sum(b is not None for b, _ in outcomes) >= 55
    crossing = [b for b, _ in outcomes if b is not None and len(b.pieces) > 1]
    assert len(crossing) > 30  # most of them cross the base: the old refusal


def test_nothing_left_and_a_sliver_are_refused_with_the_reason():
    with pytest.raises(SceneError, match="nothing is left"):
        ConvexBody(CONE, [BASE, (0.0, 0.0, -1.0, 2.5)], "cone")  # keeps z >= 2.5, above the apex
    with pytest.raises(SceneError, match="sliver"):
        ConvexBody(CONE, [BASE, (0.0, 0.0, 1.0, -1e-9)], "cone")  # 1e-9 thick slab at the base
    with pytest.raises(SceneError, match="unbounded"):
        ConvexBody(EllipticCylinder(1.0, 1.0), [(0.0, 0.0, 1.0, 0.0)], "cylinder")
    with pytest.raises(SceneError, match="bounded polyhedron"):
        ConvexBody(None, [BASE, (1, 0, 0, -1), (0, 1, 0, -1), (-1, -1, 0, -1)], "polyhedron")


# ---- exact measures against independent computations ----------------------------------------
def test_the_default_cone_matches_the_closed_form_body():
    old = TruncatedEllipticCone(1.0, 0.6, 2.0, (0.0, 0.3, 1.0, -1.2))
    new = build_body(Scene.default().values)
    assert new.volume() == pytest.approx(old.volume(), rel=1e-13)
    assert new.area() == pytest.approx(old.area(), rel=1e-12)
    for tol in (1e-2, 1e-3):
        a, b = new.tessellate(tolerance=tol), old.tessellate(tolerance=tol)
        assert a.segments == b.segments
        assert a.max_deviation == pytest.approx(b.max_deviation, rel=1e-6)


def _sliced_volume(plane):
    """Volume of cone ∩ {z >= 0} ∩ {n . X + d <= 0} by scipy: each slice z is the ellipse
    of semi-axes (a r, b r), r = 1 - z / h, cut by a line; mapped to the unit disc it is
    a circular segment, area pi - acos(delta) + delta sqrt(1 - delta^2)."""
    a, b, h = CONE.a, CONE.b, CONE.h
    nx, ny, nz, d = plane

    def area(z):
        r = 1.0 - z / h
        c = -(nz * z + d)
        w = math.hypot(nx * a * r, ny * b * r)
        if w == 0.0:
            return math.pi * a * b * r * r if c >= 0 else 0.0
        delta = max(-1.0, min(1.0, c / w))
        return a * b * r * r * (math.pi - math.acos(delta) + delta * math.sqrt(1.0 - delta * delta))

    value, _ = integrate.quad(area, 0.0, h, epsabs=1e-13, epsrel=1e-12, limit=400)
    return value


@pytest.mark.parametrize("plane", [(0.7, -0.2, 0.5, -0.2), (-0.3, 0.5, 0.4, -0.1), (0.9, 0.1, -0.2, -0.5)])
def test_volume_of_a_cone_cut_across_its_base_matches_scipy(plane):
    n = np.array(plane[:3]) / np.linalg.norm(plane[:3])
    plane = (*n, plane[3] / np.linalg.norm(plane[:3]))
    body = ConvexBody(CONE, [BASE, plane], "cone")
    assert len(body.pieces) > 1  # it does cross the base
    assert body.volume() == pytest.approx(_sliced_volume(plane), rel=1e-6)


def test_sectors_and_prisms_have_their_closed_form_measures():
    values = dict(Scene.default().values)
    values.update({"body.kind": "cylinder_sector", "body.a": 1.0, "body.b": 1.0, "body.height": 1.2,
                   "body.angle": 150.0})
    cyl = build_body(values)
    f = 150.0 / 360.0
    assert cyl.volume() == pytest.approx(f * math.pi * 1.2, rel=1e-12)
    assert cyl.area() == pytest.approx(2 * f * math.pi + f * 2 * math.pi * 1.2 + 2 * 1.2, rel=1e-12)
    values.update({"body.kind": "cone_sector", "body.height": 1.6, "body.angle": 120.0})
    cone = build_body(values)
    slant = math.hypot(1.0, 1.6)
    assert cone.volume() == pytest.approx(math.pi * 1.6 / 3 / 3, rel=1e-12)
    assert cone.area() == pytest.approx(math.pi / 3 + math.pi * slant / 3 + 2 * 0.5 * 1.6, rel=1e-12)
    values.update({"body.kind": "prism", "body.sides": 6, "body.height": 1.2})
    prism = build_body(values)
    assert prism.volume() == pytest.approx(3 * math.sqrt(3) / 2 * 1.2, rel=1e-12)
    mesh = prism.tessellate(tolerance=1e-3)
    assert mesh.max_deviation == 0.0 and mesh.volume() == pytest.approx(prism.volume(), rel=1e-12)
    values.update({"body.kind": "pyramid", "body.sides": 4, "body.height": 1.5})
    pyramid = build_body(values)
    assert pyramid.volume() == pytest.approx(2.0 * 1.5 / 3, rel=1e-12)


# ---- random bodies of every kind: the certificate holds -------------------------------------
@st.composite
def random_bodies(draw):
    kind = draw(st.sampled_from(["cone", "cone", "cylinder", "cone_sector", "cylinder_sector", "polyhedron",
                                 "ellipsoid", "sphere"]))
    seed = draw(st.integers(0, 2 ** 32 - 1))
    cuts = draw(st.integers(0, 3))
    rng = np.random.default_rng(seed)
    a, b = rng.uniform(0.3, 2.0, size=2)
    h = rng.uniform(0.5, 3.0)
    if kind.startswith("cone"):
        q, planes = EllipticCone(a, b, h), [BASE]
        lo, hi = 0.0, h
    elif kind.startswith("cylinder"):
        q, planes = EllipticCylinder(a, b), [BASE, (0.0, 0.0, 1.0, -h)]
        lo, hi = 0.0, h
    elif kind in ("ellipsoid", "sphere"):
        q, planes = (Ellipsoid(a, b, h / 2) if kind == "ellipsoid" else Ellipsoid(a, a, a)), []
        planes = [random_plane_through_ellipsoid(rng, q) for _ in range(cuts)]
    else:
        q, planes = None, [BASE, (0.0, 0.0, 1.0, -h)] + [
            (math.cos(u), math.sin(u), 0.0, -1.0) for u in np.sort(rng.uniform(0, 2 * math.pi, 5))] + [
            (math.cos(u), math.sin(u), 0.0, -1.0) for u in (0.0, 2.1, 4.2)]
    if kind.endswith("sector"):
        half = math.radians(rng.uniform(10.0, 180.0)) / 2
        planes += [(-math.sin(half), math.cos(half), 0.0, 0.0), (-math.sin(half), -math.cos(half), 0.0, 0.0)]
    if q is not None and not isinstance(q, Ellipsoid):
        planes += [random_plane_through(rng, q, lo, hi) for _ in range(cuts)]
    try:
        return ConvexBody(q, planes, kind)
    except SceneError as error:
        assert any(w in str(error) for w in REASONS), str(error)
        return None


def distance_to_boundary(body, x):
    """dist(x, boundary of K) for points x inside K: the least distance to a plane or to the
    quadric's surface; the quadric's found by a dense search over the generatrices t (the
    nearest point of each generatrix line in closed form)."""
    d = np.min(-(x @ body.planes[:, :3].T + body.planes[:, 3]), axis=1, initial=np.inf)
    q = body.quadric
    if q is None:
        return d
    if isinstance(q, Ellipsoid):
        return np.minimum(d, distance_to_ellipsoid(q, x))
    t = np.linspace(0.0, 2 * math.pi, 8192, endpoint=False)
    if isinstance(q, EllipticCone):
        origin, direction = np.broadcast_to(q.apex, (len(t), 3)), q.unit(t) - q.apex
    else:
        origin, direction = q.unit(t), np.broadcast_to([0.0, 0.0, 1.0], (len(t), 3))
    def line_distance(points, tt):
        """Distance from points (P, 3) to the generatrices tt (P, T)."""
        if isinstance(q, EllipticCone):
            o, dr = np.broadcast_to(q.apex, tt.shape + (3,)), q.unit(tt) - q.apex
        else:
            o, dr = q.unit(tt), np.broadcast_to([0.0, 0.0, 1.0], tt.shape + (3,))
        w = points[:, None, :] - o
        s = np.einsum("ptk,ptk->pt", w, dr) / np.einsum("ptk,ptk->pt", dr, dr)
        if isinstance(q, EllipticCone):
            s = np.maximum(s, 0.0)
        return np.linalg.norm(w - s[..., None] * dr, axis=-1)

    best = np.full(len(x), np.inf)
    step = t[1] - t[0]
    for chunk in np.array_split(np.arange(len(x)), max(1, len(x) // 64)):
        pts = x[chunk]
        grid = line_distance(pts, np.broadcast_to(t, (len(pts), len(t))))
        lo = t[np.argmin(grid, axis=1)] - step
        hi = lo + 2 * step
        g = (math.sqrt(5) - 1) / 2
        for _ in range(40):  # golden section about the grid's best generatrix
            m1, m2 = hi - g * (hi - lo), lo + g * (hi - lo)
            f1, f2 = line_distance(pts, m1[:, None])[:, 0], line_distance(pts, m2[:, None])[:, 0]
            lo, hi = np.where(f1 < f2, lo, m1), np.where(f1 < f2, m2, hi)
        best[chunk] = np.minimum(grid.min(axis=1), line_distance(pts, (0.5 * (lo + hi))[:, None])[:, 0])
    return np.minimum(d, best)


def surface_samples(body, per_piece=150):
    """Points of the true surface: rims densely, and the side between them."""
    pts = []
    if isinstance(body.quadric, Ellipsoid):
        u = np.random.default_rng(1).normal(size=(3000, 3))
        x = u / np.linalg.norm(u, axis=1, keepdims=True) * body.quadric.axes
        keep = np.all(x @ body.planes[:, :3].T + body.planes[:, 3] <= 0, axis=1)
        return x[keep]
    for pc in body.pieces:
        if pc.empty:
            continue
        t = np.linspace(pc.t0, pc.t1, per_piece)
        lo, hi = body.s_on(pc.lo, t)[0], body.s_on(pc.hi, t)[0]
        for f in (0.0, 1.0, 0.37):
            pts.append(body.quadric.points(t, lo + f * (hi - lo)))
    return np.concatenate(pts) if pts else np.zeros((0, 3))


@settings(max_examples=12)
@given(random_bodies(), st.sampled_from([3e-2, 1e-2, 3e-3]))
def test_random_bodies_are_watertight_outward_convex_and_within_their_bound(body, tol):
    if body is None:
        return
    mesh = body.tessellate(tolerance=tol)
    stats = mesh.statistics()
    assert stats["watertight"] and stats["convex"] and stats["euler_characteristic"] == 2
    assert mesh.max_deviation <= tol
    # Outward: every polygon's normal points away from the body's centroid side.
    pos, tri = mesh.merged()
    centre = pos.mean(axis=0)
    p = pos[tri]
    normal = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    area = np.linalg.norm(normal, axis=1)
    big = area > 1e-12 * body.size ** 2
    assert np.all(np.einsum("ij,ij->i", normal[big], p[big, 0] - centre) > 0)
    # Surface to polyhedron (trimesh's closest points) and polyhedron to surface.
    surf = surface_samples(body)
    tm = trimesh.Trimesh(pos, tri, process=False)
    if len(surf):
        _, dist, _ = trimesh.proximity.closest_point(tm, surf)
        assert dist.max() <= mesh.max_deviation * (1 + 1e-9) + 1e-12 * body.size
    rng = np.random.default_rng(0)
    w = rng.dirichlet([1, 1, 1], size=len(tri))
    inner = np.einsum("tk,tkj->tj", w, p)
    assert distance_to_boundary(body, inner).max() <= mesh.max_deviation * (1 + 1e-9) + 1e-9 * body.size
    # Inscribed: volume and area below the true ones, the volume by at most area x bound.
    assert -1e-12 * body.volume() <= body.volume() - mesh.volume() <= body.area() * mesh.max_deviation * (1 + 1e-9) \
        + 1e-12 * body.volume()
    assert mesh.area() <= body.area() * (1 + 1e-12)


@settings(max_examples=8)
@given(random_bodies())
def test_volume_and_area_converge_as_the_tolerance_falls(body):
    if body is None or body.quadric is None or isinstance(body.quadric, Ellipsoid):
        return  # the ellipsoid's convergence: test_ellipsoid_measures_match_closed_forms
    errors, counts, bounds = [], [], []
    for tol in (1e-2, 1e-3, 1e-4):
        mesh = body.tessellate(tolerance=tol)
        errors.append((body.volume() - mesh.volume(), body.area() - mesh.area()))
        counts.append(len(mesh.triangles))
        bounds.append(body.area() * mesh.max_deviation)
    (v1, a1), (v2, a2), (v3, a3) = errors
    rounding = 1e-12 * body.area()
    if max(v1, a1) <= rounding:
        # The planes cut the curved part away: a polyhedron, drawn exactly at every tolerance.
        assert all(abs(v) <= rounding and abs(a) <= rounding for v, a in errors), errors
        return
    # A finer tolerance never makes a worse polyhedron, and one that changed the polyhedron
    # made a better one. (A curved part so small that its rims already meet the finer
    # tolerance keeps the same mesh, and the same errors: hypothesis found a cone sector cut
    # by 4 planes whose volume error was 1.13e-8 at 1e-2 and 1e-3 alike.)
    for (va, aa), (vb, ab), na, nb in zip(errors, errors[1:], counts, counts[1:]):
        assert vb <= va + rounding and ab <= aa + rounding, (errors, counts)
        if na != nb:
            assert vb < va and ab < aa, (errors, counts)
    assert counts[0] < counts[2], counts  # 1e-2 to 1e-4 always refines a curved part
    assert v3 >= -rounding and a3 >= -rounding
    assert all(v <= b * (1 + 1e-9) + rounding for (v, _), b in zip(errors, bounds)), (errors, bounds)
    assert v3 <= 1e-4 * body.area() and a3 <= 1e-3 * body.area()


# ---- counts near the asymptotic optimum -----------------------------------------------------------
@pytest.mark.parametrize("a, b", [(1.0, 0.6), (2.0, 0.5)])
@pytest.mark.parametrize("tol", [1e-2, 1e-3, 1e-4])
def test_rim_counts_are_near_the_optimum(a, b, tol):
    """A cone with its base only: one rim, the ellipse; the optimum n = int sqrt(kappa) ds /
    sqrt(8 eps), kappa ds = a b / |X'|^2 dt, integrated by scipy."""
    body = ConvexBody(EllipticCone(a, b, 1.5), [BASE], "cone")
    integral, _ = integrate.quad(lambda t: math.sqrt(a * b) / math.hypot(a * math.sin(t), b * math.cos(t)) ** 0.5,
                                 0.0, 2 * math.pi, epsabs=1e-12)
    optimum = integral / math.sqrt(8 * tol)
    n = body.tessellate(tolerance=tol).segments
    assert abs(n - optimum) <= 0.05 * optimum, (n, optimum)


# ---- smooth shading: the interpolated normal follows the surface --------------------------------
@settings(max_examples=15)
@given(random_bodies())
def test_side_quads_interpolate_one_affine_normal_along_the_generatrices(body):
    """No crease on a quad's diagonal: its fourth corner's interpolation normal is the affine
    extension of the other three's. At every side vertex the normal is the true surface's
    (the implicit gradient, computed here)."""
    if body is None or body.quadric is None or isinstance(body.quadric, Ellipsoid):
        return
    mesh = body.tessellate(segments=24)
    q = body.quadric
    sides = 0
    for k in range(len(mesh.polygon_offsets) - 1):
        ring = mesh.polygon_indices[mesh.polygon_offsets[k]:mesh.polygon_offsets[k + 1]]
        n = mesh.interpolation_normals[ring]
        x = mesh.positions[ring]
        face = np.cross(x[1] - x[0], x[2] - x[0])
        face /= np.linalg.norm(face)
        if np.allclose(np.abs(body.planes[:, :3] @ face).max(), 1.0, atol=1e-9) and \
                np.allclose(mesh.normals[ring], mesh.normals[ring[0]]):
            continue  # a plane face
        sides += 1
        if len(ring) == 4:
            m = np.stack([x[1] - x[0], x[2] - x[0]], axis=1)
            l12 = np.linalg.lstsq(m, x[3] - x[0], rcond=None)[0]
            lam = np.array([1 - l12.sum(), *l12])
            np.testing.assert_allclose(lam @ n[:3], n[3], atol=1e-9 * max(1.0, np.abs(n).max()))
        for corner, xx in zip(n, x):
            if np.linalg.norm(corner) == 0:
                continue  # the apex: weighted to nothing
            if isinstance(q, EllipticCone):
                g = np.array([xx[0] / q.a ** 2, xx[1] / q.b ** 2, (1 - xx[2] / q.h) / q.h])
            else:
                g = np.array([xx[0] / q.a ** 2, xx[1] / q.b ** 2, 0.0])
            np.testing.assert_allclose(corner / np.linalg.norm(corner), g / np.linalg.norm(g), atol=1e-9)
    assert sides > 0 or all(pc.empty for pc in body.pieces)


def test_scene_keys_presets_and_old_files():
    scene = Scene.default()
    assert scene["body.kind"] == "truncated_elliptic_cone" and scene["body.planes"] == ()
    crossing = scene.updated({"body.plane": [0.3, 0.5, 1.0, -0.5]})  # crosses the base: refused before
    assert build_body(crossing.values).volume() > 0
    for preset in ("cone_sector", "cylinder_sector", "prism", "pyramid", "truncated_pyramid", "elliptic_cylinder"):
        s = scene.updated({"body.preset": preset})
        assert s["body.preset"] == preset
        mesh = build_body(s.values).tessellate(tolerance=1e-3)
        assert mesh.statistics()["watertight"]
        back = Scene.from_dict(__import__("tomllib").loads(s.to_toml()))
        assert back.body_key() == s.body_key()
    s = scene.updated({"body.preset": "cone_sector", "body.angle": 60.0})
    assert s["body.angle"] == 60.0 and s["body.kind"] == "cone_sector"
    with pytest.raises(SceneError, match=r"body.angle = 200.0: must be .* <= 180"):
        scene.updated({"body.kind": "cone_sector", "body.angle": 200.0})
    with pytest.raises(SceneError, match=r"body.planes"):
        scene.updated({"body.planes": [[0, 0, 1]]})
    s = scene.updated({"body.kind": "cone", "body.planes": [[0.0, 0.0, 1.0, -1.0], [1.0, 0.0, 0.0, -0.3]]})
    body = build_body(s.values)
    mesh = body.tessellate(tolerance=1e-3)
    assert mesh.positions[:, 2].max() <= 1.0 + 1e-12 and mesh.positions[:, 0].max() <= 0.3 + 1e-12
    assert APEX == -1


def test_ellipsoid_measures_match_closed_forms():
    from scipy.special import ellipeinc, ellipkinc

    sphere = Ellipsoid(1.0, 1.0, 1.0)
    for planes, volume, area in [
        ([], 4 / 3 * math.pi, 4 * math.pi),
        ([(0, 0, 1, -0.4)], math.pi * 1.4 ** 2 * (3 - 1.4) / 3, 2 * math.pi * 1.4 + math.pi * (1 - 0.16)),
        ([(0, 0, 1, -0.4), (0, 0, -1, -0.2)], math.pi * (0.4 - 0.4 ** 3 / 3 + 0.2 - 0.2 ** 3 / 3),
         2 * math.pi * 0.6 + math.pi * (1 - 0.16) + math.pi * (1 - 0.04)),
        ([(1, 0, 0, 0), (0, 1, 0, 0)], math.pi / 3, 2 * math.pi),  # a quarter: a lune of 90 degrees
    ]:
        body = ConvexBody(sphere, planes, "sphere")
        assert body.volume() == pytest.approx(volume, rel=1e-12)
        assert body.area() == pytest.approx(area, rel=1e-12)
    a, b, c = 1.2, 0.8, 0.7
    phi = math.acos(c / a)
    k2 = a * a * (b * b - c * c) / (b * b * (a * a - c * c))
    closed = 2 * math.pi * c * c + 2 * math.pi * a * b / math.sin(phi) * (
        ellipeinc(phi, k2) * math.sin(phi) ** 2 + ellipkinc(phi, k2) * math.cos(phi) ** 2)
    ellipsoid = ConvexBody(Ellipsoid(a, b, c), [], "ellipsoid")
    assert ellipsoid.volume() == pytest.approx(4 / 3 * math.pi * a * b * c, rel=1e-12)
    assert ellipsoid.area() == pytest.approx(closed, rel=1e-8)
    # A cut ellipsoid is the sphere's image: its volume scales by abc exactly.
    cut = ConvexBody(Ellipsoid(a, b, c), [(0, 0, 1, -0.4 * c)], "segment")
    assert cut.volume() == pytest.approx(a * b * c * math.pi * 1.4 ** 2 * (3 - 1.4) / 3, rel=1e-12)
    previous = None
    for tol in (1e-2, 1e-3):
        mesh = cut.tessellate(tolerance=tol)
        stats = mesh.statistics()
        assert stats["watertight"] and stats["convex"] and mesh.max_deviation <= tol
        error = cut.volume() - mesh.volume()
        assert 0 <= error <= cut.area() * mesh.max_deviation
        assert previous is None or error < previous
        previous = error


@pytest.mark.slow  # 4-17 s in a warm-cache `make test-fast` (loaded VM): left out of it
def test_paraboloid_and_hyperboloid_measures_and_certificate():
    """Closed forms: the paraboloid z >= r^2 up to z = 1 has volume pi / 2 and side area
    pi (5^1.5 - 1) / 6; the hyperboloid sheet (z/c)^2 - r^2/a^2 >= 1 up to z = H has volume
    pi a^2 ((H^3 - c^3) / (3 c^2) - (H - c)). The measures are a stated quadrature (1e-5)."""
    from shadelab.geometry.projective import HyperboloidSheet, Paraboloid

    par = ConvexBody(Paraboloid(1.0, 1.0), [(0, 0, 1, -1)], "paraboloid")
    assert par.volume() == pytest.approx(math.pi / 2, rel=1e-5)
    assert par.area() == pytest.approx(math.pi * (5 ** 1.5 - 1) / 6 + math.pi, rel=1e-5)
    a, c, top = 0.5, 0.8, 2.0
    hyp = ConvexBody(HyperboloidSheet(a, a, c), [(0, 0, 1, -top)], "hyperboloid")
    assert hyp.volume() == pytest.approx(math.pi * a * a * ((top ** 3 - c ** 3) / (3 * c * c) - (top - c)), rel=1e-5)
    for body in (par, hyp, ConvexBody(Paraboloid(0.8, 0.5), [(0, 0, 1, -1.2), (0.6, 0.3, 0.2, -0.3)], "cut")):
        for tol in (1e-2, 3e-3):
            mesh = body.tessellate(tolerance=tol)
            stats = mesh.statistics()
            assert stats["watertight"] and stats["convex"] and stats["euler_characteristic"] == 2
            assert mesh.max_deviation <= tol
            assert -1e-5 * body.volume() <= body.volume() - mesh.volume() <= body.area() * tol + 1e-5 * body.volume()
            # The true surface (images of sphere points kept) is within the bound of the polyhedron.
            assert sampled_distance(body, mesh, 4000, np.random.default_rng(2)) <= mesh.max_deviation * (1 + 1e-9)
    with pytest.raises(SceneError, match="unbounded"):
        ConvexBody(Paraboloid(1.0, 1.0), [(1, 0, 0, -1)], "open")


def test_torus_hull_certificate_against_closed_forms_and_samples():
    from shadelab.geometry.torus_hull import TorusHull

    R, r = 1.0, 0.35
    body = TorusHull(R, r)
    previous = None
    for tol in (1e-2, 1e-3):
        mesh = body.tessellate(tolerance=tol)
        stats = mesh.statistics()
        assert stats["watertight"] and stats["convex"] and stats["euler_characteristic"] == 2
        assert mesh.max_deviation <= tol
        error = body.volume() - mesh.volume()
        assert 0 <= error <= body.area() * mesh.max_deviation and (previous is None or error < previous)
        previous = error
        # Dense samples of the outer half-torus and the disc rims: within the bound (trimesh).
        th, ph = np.meshgrid(np.linspace(0, 2 * math.pi, 140), np.linspace(-math.pi / 2, math.pi / 2, 30))
        rho = R + r * np.cos(ph)
        pts = np.stack([rho * np.cos(th), rho * np.sin(th), r * np.sin(ph)], axis=-1).reshape(-1, 3)
        pos, tri = mesh.merged()
        _, dist, _ = trimesh.proximity.closest_point(trimesh.Trimesh(pos, tri, process=False), pts)
        assert dist.max() <= mesh.max_deviation * (1 + 1e-9)
    # The closed forms against scipy: volume 2 pi int rho_max(z) ^ 2 / 2 dz, area of the
    # discs plus 2 pi int rho ds over the tube's outer half-circle.
    volume, _ = integrate.quad(lambda z: math.pi * (R + math.sqrt(r * r - z * z)) ** 2, -r, r, epsabs=1e-13)
    side, _ = integrate.quad(lambda p: 2 * math.pi * (R + r * math.cos(p)) * r, -math.pi / 2, math.pi / 2)
    assert body.volume() == pytest.approx(volume, rel=1e-12)
    assert body.area() == pytest.approx(2 * math.pi * R * R + side, rel=1e-12)


def distance_to_projective_surface(q, x):
    """Distance from points x inside a paraboloid (F = (x/a)^2 + (y/b)^2 - z) or hyperboloid
    sheet (F = (x/a)^2 + (y/b)^2 - (z/c)^2 + 1) to its surface: the nearest point y has
    x - y = t grad F(y), in closed form per t, with t in (t_min, 0] the root of F(y(t)) = 0,
    found by bisection (F(y(t)) falls monotonically in t there)."""
    from shadelab.geometry.projective import Paraboloid

    if isinstance(q, Paraboloid):
        def foot(t):
            return np.stack([x[:, 0] / (1 + 2 * t / q.a ** 2), x[:, 1] / (1 + 2 * t / q.b ** 2), x[:, 2] + t], axis=1)

        def level(y):
            return (y[:, 0] / q.a) ** 2 + (y[:, 1] / q.b) ** 2 - y[:, 2]
        t_min = -0.5 * min(q.a, q.b) ** 2
    else:
        def foot(t):
            return np.stack([x[:, 0] / (1 + t / q.a ** 2), x[:, 1] / (1 + t / q.b ** 2), x[:, 2] / (1 - t / q.c ** 2)],
                            axis=1)

        def level(y):
            return (y[:, 0] / q.a) ** 2 + (y[:, 1] / q.b) ** 2 - (y[:, 2] / q.c) ** 2 + 1
        t_min = -min(q.a, q.b) ** 2
    lo, hi = np.full(len(x), t_min * (1 - 1e-15)), np.zeros(len(x))
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        above = level(foot(mid)) > 0
        lo, hi = np.where(above, mid, lo), np.where(above, hi, mid)
    return np.linalg.norm(x - foot(0.5 * (lo + hi)), axis=1)


def projective_two_sided(body, mesh, rng, count=20000):
    """The densely sampled two-sided distance of a paraboloid or hyperboloid body and its
    polyhedron: (true surface to polyhedron: count images of uniform sphere-space points its
    planes keep, plus 600 points on each rim arc, by trimesh's closest points; polyhedron to
    true surface: 8 random points a triangle and its centroid to the nearest plane or the
    quadric's exact nearest point)."""
    sph = body._sphere
    u = rng.normal(size=(count, 3))
    w = u / np.linalg.norm(u, axis=1, keepdims=True)
    w = [w[np.all(w @ sph.planes[:, :3].T + sph.planes[:, 3] <= 1e-12, axis=1)]]
    for i, arcs in enumerate(sph.arcs):
        for p0, p1 in arcs:
            w.append(sph.circle(i, np.linspace(p0, p1, 600)))
    pos, tri = mesh.merged()
    _, out, _ = trimesh.proximity.closest_point(trimesh.Trimesh(pos, tri, process=False), sph.to_real(np.concatenate(w)))
    corners = pos[tri]
    inner = np.concatenate([np.einsum("tsk,tkj->tsj", rng.dirichlet([1, 1, 1], size=(len(tri), 8)), corners).reshape(-1, 3),
                            corners.mean(axis=1)])
    planes = np.asarray(body.planes, float)
    planes = planes / np.linalg.norm(planes[:, :3], axis=1, keepdims=True)
    to_plane = np.min(-(inner @ planes[:, :3].T + planes[:, 3]), axis=1)
    back = np.minimum(to_plane, distance_to_projective_surface(body.quadric, inner))
    return float(out.max()), float(back.max())


@st.composite
def random_projective_bodies(draw):
    """A paraboloid segment or hyperboloid sheet (random axes, random top) cut by up to two
    random planes, each through a random point of the solid with a random normal."""
    from shadelab.geometry.projective import HyperboloidSheet, Paraboloid

    kind = draw(st.sampled_from(["paraboloid", "hyperboloid"]))
    rng = np.random.default_rng(draw(st.integers(0, 2 ** 32 - 1)))
    cuts = draw(st.integers(0, 2))
    a, b = rng.uniform(0.3, 1.5, size=2)
    if kind == "paraboloid":
        q, bottom, top = Paraboloid(a, b), 0.0, rng.uniform(0.4, 2.5)

        def radius(z):
            return math.sqrt(z)
    else:
        c = rng.uniform(0.3, 1.5)
        q, bottom, top = HyperboloidSheet(a, b, c), c, c * rng.uniform(1.2, 3.0)

        def radius(z):
            return math.sqrt((z / c) ** 2 - 1)
    planes = [(0.0, 0.0, 1.0, -top)]
    for _ in range(cuts):
        z = rng.uniform(bottom, top)
        r, phi = radius(z) * math.sqrt(rng.uniform()), rng.uniform(0, 2 * math.pi)
        point = np.array([a * r * math.cos(phi), b * r * math.sin(phi), z])
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        planes.append((*n, -float(n @ point)))
    try:
        return ConvexBody(q, planes, kind)
    except SceneError as error:
        assert any(w in str(error) for w in REASONS), str(error)
        return None


@pytest.mark.slow  # 4-17 s in a warm-cache `make test-fast` (loaded VM): left out of it
@settings(max_examples=8)
@given(random_projective_bodies(), st.sampled_from([3e-2, 1e-2]))
def test_random_paraboloid_and_hyperboloid_bodies_stay_within_their_bound(body, tol):
    """Both ways of the densely sampled distance never exceed max_deviation (the normal-cone
    bound of projective.py, or the cap or stretch bound where it is larger)."""
    if body is None:
        return
    mesh = body.tessellate(tolerance=tol)
    assert mesh.max_deviation <= tol
    out, back = projective_two_sided(body, mesh, np.random.default_rng(3))
    assert out <= mesh.max_deviation * (1 + 1e-9) + 1e-12 * body.size
    assert back <= mesh.max_deviation * (1 + 1e-9) + 1e-12 * body.size


@settings(max_examples=15)
@given(random_projective_bodies(), st.integers(0, 2 ** 32 - 1))
def test_rim_maxima_are_the_largest_over_the_kept_arcs(body, seed):
    """rim_maxima (closed form: arc ends and the two critical angles) against 4,000 points
    of each kept rim arc mapped to the body's space: never under the sampled largest, and
    within the sampling's reach above it."""
    if body is None:
        return
    sph = body._sphere
    n = np.random.default_rng(seed).normal(size=(6, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    samples = [sph.to_real(sph.circle(i, np.linspace(p0, p1, 4000))) for i, arcs in enumerate(sph.arcs)
               for p0, p1 in arcs]
    if not samples:
        return
    x = np.concatenate(samples)
    sampled = (n @ x.T).max(axis=1)
    closed = sph.rim_maxima(n)
    scale = float(np.abs(x).max())
    assert np.all(closed >= sampled - 1e-12 * scale), (closed, sampled)
    assert np.all(closed <= sampled + 1e-5 * scale), (closed, sampled)  # 4,000 points: ~1e-6 apart in value


@pytest.mark.parametrize("quadric, top, least", [
    (("paraboloid", 0.8, 0.6, None), 1.5, 0.95),   # the paraboloid_segment preset (measured 0.98)
    (("hyperboloid", 0.5, 0.5, 0.8), 2.0, 0.95),   # the truncated_hyperboloid preset (0.97)
    (("hyperboloid", 1.0, 0.6, 0.4), 2.0, 0.8),    # a flat sheet with a sharp rim, 21 degrees (0.84)
])
def test_projective_bounds_hold_and_are_near_the_measured_distance(quadric, top, least):
    """The paraboloid's and hyperboloid's max_deviation against the densely sampled
    two-sided distance: never under it, and measured / bound at least ``least`` (the
    normal-cone bound's margin is 1 / gamma, about 1.01 inside and a little more at rims;
    docs/bodies-gmsh.md states the figures). The first version's cap bound gave 0.14-0.27."""
    from shadelab.geometry.projective import HyperboloidSheet, Paraboloid

    kind, a, b, c = quadric
    q = Paraboloid(a, b) if kind == "paraboloid" else HyperboloidSheet(a, b, c)
    body = ConvexBody(q, [(0, 0, 1, -top)], kind)
    for tol in (1e-2,):
        mesh = body.tessellate(tolerance=tol)
        measured = max(projective_two_sided(body, mesh, np.random.default_rng(7)))
        assert measured <= mesh.max_deviation * (1 + 1e-9)
        assert measured >= least * mesh.max_deviation


def test_a_lens_whose_rims_meet_at_both_ends_gets_a_volume_at_a_coarse_tolerance():
    """Found by benchmarks/check_bodies.py: a small cone piece between two planes whose rims
    meet at both ends was given one segment at tolerance 0.03 (two vertices, no face)."""
    planes = [[0.0, 0.0, -1.0, 0.0], [-0.8308072422531126, -0.5056472917881174, -0.23255137610240112, 0.33675077091184324],
              [-0.04449791763801956, 0.2622708453554189, -0.9639678101484687, 0.6057676205198955],
              [0.6510270197690466, 0.5998433685434974, -0.4651362733060316, 0.12859320773633937]]
    body = ConvexBody(EllipticCone(1.6789142307393938, 0.9602757804867905, 0.7212574366202941), planes, "cone")
    for tol in (3e-2, 1e-2):
        mesh = body.tessellate(tolerance=tol)
        stats = mesh.statistics()
        assert stats["watertight"] and stats["convex"] and stats["euler_characteristic"] == 2
        assert 0 < mesh.volume() <= body.volume() and mesh.max_deviation <= tol
    assert body.tessellate(segments=3).statistics()["watertight"]


def _torus_surface_samples(R, r, planes, count, rng):
    """True surface points of the cut torus hull that can be extreme: random points of the
    outer half-torus (and its rim circles) that the planes keep, and points of each plane's
    section curve (at each theta the tube angles phi with n . X(theta, phi) + D = 0, closed
    form: alpha cos phi + beta sin phi + gamma = 0) that the other planes keep."""
    planes = np.asarray(planes, float).reshape(-1, 4)
    planes = planes / np.linalg.norm(planes[:, :3], axis=1, keepdims=True)

    def point(th, ph):
        rho = R + r * np.cos(ph)
        return np.stack([rho * np.cos(th), rho * np.sin(th), r * np.sin(ph)], axis=-1)

    th = rng.uniform(0, 2 * math.pi, count)
    ph = np.concatenate([rng.uniform(-math.pi / 2, math.pi / 2, count - count // 10),
                         rng.choice([-math.pi / 2, math.pi / 2], count // 10)])
    pts = [point(th, ph)]
    for A, B, C, D in planes:
        t = np.linspace(0, 2 * math.pi, count // 2, endpoint=False)
        h = A * np.cos(t) + B * np.sin(t)
        alpha, beta, gamma = h * r, C * r + 0 * t, h * R + D
        amp = np.hypot(alpha, beta)
        ok = amp > np.abs(gamma)
        base, half = np.arctan2(beta, alpha), np.arccos(np.clip(-gamma / np.maximum(amp, 1e-300), -1, 1))
        for sign in (1, -1):
            p = (base + sign * half + math.pi) % (2 * math.pi) - math.pi
            keep = ok & (np.abs(p) <= math.pi / 2)
            pts.append(point(t[keep], p[keep]))
    pts = np.concatenate(pts)
    return pts[np.all(pts @ planes[:, :3].T + planes[:, 3] <= 1e-12, axis=1)]


def _distance_inside_cut_torus_hull(R, r, planes, x):
    """Distance of points x inside the cut hull K = T n H_1 n ... to its surface: K's
    outside is the union of the outsides, so it is the least of the distances to the
    boundary of T (in x's meridian half-plane: r - |z| over the discs' span, r - |(rho - R, z)|
    beyond it) and to each plane."""
    planes = np.asarray(planes, float).reshape(-1, 4)
    planes = planes / np.linalg.norm(planes[:, :3], axis=1, keepdims=True)
    rho = np.hypot(x[:, 0], x[:, 1])
    to_t = np.where(rho <= R, r - np.abs(x[:, 2]), r - np.hypot(rho - R, x[:, 2]))
    to_planes = -(x @ planes[:, :3].T + planes[:, 3])
    return np.minimum(to_t, to_planes.min(axis=1) if len(planes) else np.inf)


@st.composite
def torus_hulls_with_planes(draw):
    """(R, r, planes): a random torus hull and one to three planes, each through a random
    point inside it (so something is left near that point) with a random normal."""
    R = draw(st.floats(0.5, 3.0))
    r = draw(st.floats(0.1, 0.9)) * R
    planes = []
    for _ in range(draw(st.integers(1, 3))):
        th = draw(st.floats(0, 2 * math.pi))
        ph = draw(st.floats(-math.pi / 2, math.pi / 2))
        depth = draw(st.floats(0.05, 1.0))  # from the surface towards the axis circle... and in
        rho = (R + r * math.cos(ph)) * (1 - 0.9 * depth)
        p = np.array([rho * math.cos(th), rho * math.sin(th), 0.9 * r * math.sin(ph)])
        n = np.array([draw(st.floats(-1, 1)), draw(st.floats(-1, 1)), draw(st.floats(-1, 1))])
        if np.linalg.norm(n) < 0.1:
            n = np.array([0.0, 0.0, 1.0])
        n /= np.linalg.norm(n)
        planes.append((*n, -float(n @ p)))
    return R, r, planes


@pytest.mark.slow  # 4-17 s in a warm-cache `make test-fast` (loaded VM): left out of it
@settings(max_examples=6)
@given(torus_hulls_with_planes())
# Found by hypothesis: a slab 0.1 r thick (its normal the strategy's fallback, the point at
# phi = -pi/2). The certification's step by the excess landed at a quarter of the coarse
# tolerance, finer than the fine tolerance's mesh (113 and 107 segments).
@example((1.0, 0.375, [(0.0, 0.0, 1.0, 0.3366545579788684)]))
def test_random_planes_on_random_torus_hulls_give_certified_bodies(case):
    """Every cut torus hull is a solid or a refusal with its reason; a solid's meshes are
    watertight, convex, Euler 2, outward (positive volume); the true surface (dense samples
    of the kept tube and of every section curve, trimesh's closest points) is within
    max_deviation of the polyhedron, and the polyhedron's surface (trimesh's samples, their
    exact distance to the body's surface) within it of the body; the volume and area lie
    within what a convex P inside K with Hausdorff distance d allows (K in P + dB: Steiner),
    and the volume's error and the certified distance fall with the tolerance."""
    from shadelab.geometry.torus_hull import TorusHull

    R, r, planes = case
    try:
        body = TorusHull(R, r, planes)
    except SceneError as error:
        assert any(w in str(error) for w in REASONS), str(error)
        return
    rng = np.random.default_rng(5)
    V, A, D = body.volume(), body.area(), body.size
    errors, deviations = [], []
    for tol in (1e-2 * D, 3e-3 * D):
        try:
            mesh = body.tessellate(tolerance=tol)
        except SceneError as error:  # a thin cut can need more cells than allowed: said so
            assert "would need" in str(error) and tol < 1e-2 * D, str(error)
            continue
        stats = mesh.statistics()
        assert stats["watertight"] and stats["convex"] and stats["euler_characteristic"] == 2
        d = mesh.max_deviation
        assert 0 < d <= tol
        deviations.append(d)
        v, a = mesh.volume(), mesh.area()
        assert -1e-9 * V <= V - v <= A * d + 2 * math.pi * D * d * d + 4.2 * d ** 3
        assert -1e-9 * A <= A - a <= 4 * math.pi * D * d + 4 * math.pi * d * d
        errors.append((V - v, A - a))
        pos, tri = mesh.merged()
        tm = trimesh.Trimesh(pos, tri, process=False)
        true_pts = _torus_surface_samples(R, r, body.planes, 4000, rng)
        if len(true_pts):  # (none where the planes' corners alone bound it: a polyhedron inside T)
            _, dist, _ = trimesh.proximity.closest_point(tm, true_pts)
            assert dist.max() <= d * (1 + 1e-9)
        mesh_pts, _ = trimesh.sample.sample_surface(tm, 3000, seed=3)
        assert _distance_inside_cut_torus_hull(R, r, body.planes, mesh_pts).max() <= d * (1 + 1e-9)
        assert _distance_inside_cut_torus_hull(R, r, body.planes, mesh_pts).min() >= -1e-9 * D  # inside K
    if len(errors) == 2 and errors[0][0] > 1e-9 * V:  # (not a polyhedron inside T: exact at both)
        # The area's error need not fall, only keep within its bound above: the cut face's
        # rim crosses the grid's chords wherever the plane lies, and its area's shortfall
        # depends on where. Of 162 slabs 0.1 r thick (r/R from 0.1 to 0.9, at either disc)
        # and the 162 hulls less such a slab, 16 slabs had a larger area error at 3e-3 D than
        # at 1e-2 D; none of the 324 a larger volume error or distance.
        assert errors[1][0] < errors[0][0] and deviations[1] < deviations[0]


@pytest.mark.slow
@settings(max_examples=8)
@given(st.floats(0.1, 0.9), st.sampled_from([-1.0, 1.0]), st.floats(0.05, 0.1))
@example(0.375, -1.0, 0.05)
def test_a_thin_slab_of_a_torus_hull_is_meshed_coarser_at_a_larger_tolerance(ratio, side, thickness):
    """A slab of the torus hull at its top or bottom disc, ``thickness`` x 2r thick: at the
    larger of two tolerances (1e-2 and 3e-3 of the size) the certified distance and the
    volume's error are larger and the mesh has fewer triangles. Before the coarsening
    (r/R from 0.1 to 0.9 in 41 steps, both discs), 30 of 82 slabs 0.1 r thick failed this,
    10 of 82 at 0.15 r and 8 at 0.2 r; none after, nor at 0.3 r and 0.4 r. The volumes are
    the quadrature's (checked against closed forms below)."""
    from shadelab.geometry.torus_hull import TorusHull

    R, r = 1.0, ratio
    z0 = side * r * (1 - 2 * thickness)  # keeps side * z >= side * z0: the slab at that disc
    body = TorusHull(R, r, [(0.0, 0.0, -side, side * z0)])
    V, D = body.volume(), body.size
    meshes = [body.tessellate(tolerance=f * D) for f in (1e-2, 3e-3)]
    coarse, fine = meshes
    assert fine.max_deviation < coarse.max_deviation <= 1e-2 * D
    assert V - fine.volume() < V - coarse.volume()
    assert len(coarse.triangles) < len(fine.triangles)


def test_cut_torus_hull_measures_against_closed_forms():
    """Against integrals computed here from the solid of revolution: z <= z0 (volume
    int pi rho_max(z)^2 dz; area: the two discs, the tube up to z0), the half x <= 0
    (half of Pappus, plus the cut face: the profile twice), and a plane that misses the
    hull (the uncut closed forms)."""
    from shadelab.geometry.torus_hull import TorusHull

    R, r, z0 = 1.0, 0.35, 0.1
    body = TorusHull(R, r, [(0.0, 0.0, 2.0, -2 * z0)])
    volume, _ = integrate.quad(lambda z: math.pi * (R + math.sqrt(r * r - z * z)) ** 2, -r, z0, epsabs=1e-13)
    p0 = math.asin(z0 / r)
    side, _ = integrate.quad(lambda p: 2 * math.pi * (R + r * math.cos(p)) * r, -math.pi / 2, p0)
    top = math.pi * (R + r * math.cos(p0)) ** 2
    assert body.volume() == pytest.approx(volume, rel=1e-10)
    assert body.area() == pytest.approx(math.pi * R * R + side + top, rel=1e-10)
    whole = TorusHull(R, r)
    half = TorusHull(R, r, [(1.0, 0.0, 0.0, 0.0)])
    profile = 2 * (2 * r * R + math.pi * r * r / 2)  # the meridian section, both sides of the axis
    assert half.volume() == pytest.approx(whole.volume() / 2, rel=1e-10)
    assert half.area() == pytest.approx(whole.area() / 2 + profile, rel=1e-10)
    missing = TorusHull(R, r, [(1.0, 1.0, 0.0, -5.0)])
    assert missing.volume() == pytest.approx(whole.volume(), rel=1e-12)
    assert missing.area() == pytest.approx(whole.area(), rel=1e-12)
    # A plane that leaves the hull whole costs no cells: the same polyhedron as uncut.
    assert len(missing.tessellate(tolerance=1e-2).triangles) == len(whole.tessellate(tolerance=1e-2).triangles)


def test_the_cut_torus_hull_refuses_nothing_or_a_sliver_with_the_reason():
    for planes, reason in (([(0.0, 0.0, -1.0, 0.5)], "nothing is left"),  # keeps z >= 0.5 > r
                           ([(0.0, 0.0, 1.0, 0.35 - 1e-9)], "nothing is left|a sliver")):
        with pytest.raises(SceneError, match=rf"^body \(convex hull of the torus.*\): ({reason})"):
            build_body({"body.kind": "torus_hull", "body.a": 1.0, "body.b": 0.35, "body.height": 1.0,
                        "body.planes": planes})


def test_three_planes_that_leave_nothing_of_a_torus_hull_are_refused_as_nothing_left():
    """Found by benchmarks/check_bodies.py (torus_hull --index 47): the three half-spaces
    meet outside the hull (no point of the hull is in all three: 2 million random points of
    its box checked here), yet the sections' disc areas summed to float64 rounding (1e-17),
    the volume and area came out 2e-17 and 6e-17, their ratio 2V/A = 0.89 passed as a
    thickness, and the tessellation refused only after refining to 4.4 million cells."""
    from shadelab.geometry.torus_hull import TorusHull

    R, r = 1.3051914811580236, 0.2724650583258622
    planes = [[0.07842382215572377, 0.9769441063623441, -0.1985696783559073, 0.4437627265239069],
              [-0.9930605644970755, 0.02422310832685195, -0.11508238902514709, 0.24891031384083503],
              [0.7404557973027511, 0.6663437389359752, 0.08781363118316078, 0.908840075482129]]
    x = np.random.default_rng(0).uniform([-(R + r), -(R + r), -r], [R + r, R + r, r], size=(2_000_000, 3))
    p = np.array(planes)
    rho = np.hypot(x[:, 0], x[:, 1])
    in_hull = np.where(rho <= R, np.abs(x[:, 2]) <= r, np.hypot(rho - R, x[:, 2]) <= r)
    assert not np.any(in_hull & np.all(x @ p[:, :3].T + p[:, 3] <= 0, axis=1))
    with pytest.raises(SceneError, match=r"^body \(convex hull of the torus.*\): nothing is left"):
        TorusHull(R, r, planes)


def test_a_paraboloid_whose_curved_part_vanishes_is_tessellated():
    """Found by benchmarks/check_bodies.py: every curved facet's bound was 0 (the curved
    part is vanishingly small) and the facet-size search divided by it."""
    from shadelab.geometry.projective import Paraboloid

    planes = [[0.0, 0.0, 1.0, -0.8461687285378703], [-0.33586020958124824, -0.4697990760577032, -0.8163863961111604, 0.362999025032613],
              [0.8401759597149644, -0.4919181423831038, -0.22830001732675123, 0.24154810988820208],
              [-0.07866375685694199, 0.9953450847510054, -0.055679220712631, -0.2056117830532797]]
    body = ConvexBody(Paraboloid(1.4, 0.6), planes, "paraboloid")
    mesh = body.tessellate(tolerance=3e-3)
    stats = mesh.statistics()
    assert stats["watertight"] and stats["convex"] and stats["euler_characteristic"] == 2
    # Inscribed, to float rounding (the polyhedral part is exact on both sides: equal to 1 ulp).
    assert -1e-12 * body.volume() <= body.volume() - mesh.volume() <= 1e-5 * body.volume() + body.area() * mesh.max_deviation


def test_a_small_cone_sector_with_no_side_left_has_its_volume_to_float_precision():
    """Found by benchmarks/check_bodies.py: a tetrahedron 4e-4 across, cut from a cone sector
    (no curved side left), 0.1 from the origin and 1.3 from the apex: its true volume, taken
    about the apex, lost 9 digits and came out 3e-9 above the mesh's (max_deviation 0).
    Checked against the tetrahedron's volume from its vertices, each solved in exact
    rational arithmetic from the planes."""
    import itertools
    from fractions import Fraction

    planes = [[0.0, 0.0, -1.0, 0.0], [-0.842146082185329, 0.5392494564298613, 0.0, 0.0],
              [-0.842146082185329, -0.5392494564298613, 0.0, 0.0],
              [0.6684827228705789, -0.7381448685221458, 0.09095604596705514, -0.15216873289423435],
              [0.24852441942273035, 0.6766063977324509, 0.6931373568767675, -0.11483727285885702],
              [0.21966959291779523, -0.6342509016266414, 0.7412631541720678, 0.0676389931090839]]
    body = ConvexBody(EllipticCone(0.8129583645286886, 0.898858928301935, 1.269728421459529), planes, "cone_sector")
    exact = [[Fraction(v) for v in p] for p in body.planes.tolist()]

    def corner(rows):  # Cramer's rule in rationals
        def det(m):
            return (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                    + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]))
        a, rhs = [r[:3] for r in rows], [-r[3] for r in rows]
        d = det(a)
        return None if d == 0 else [det([[rhs[i] if j == k else a[i][j] for j in range(3)] for i in range(3)]) / d
                                    for k in range(3)]

    corners = [x for rows in itertools.combinations(exact, 3) if (x := corner(rows)) is not None
               and all(sum(p[i] * x[i] for i in range(3)) + p[3] <= 0 for p in exact)]
    assert len(corners) == 4  # a tetrahedron: the cone's side is cut away
    u, v, w = ([c[i] - corners[0][i] for i in range(3)] for c in corners[1:])
    volume = abs(u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0])
                 + u[2] * (v[0] * w[1] - v[1] * w[0])) / 6
    assert body.volume() == pytest.approx(float(volume), rel=1e-12, abs=0.0)
    mesh = body.tessellate(tolerance=3e-3)
    assert mesh.max_deviation == 0.0 and mesh.volume() == pytest.approx(float(volume), rel=1e-10, abs=0.0)


def test_an_ellipsoid_whose_hull_changes_in_steps_is_certified_at_a_coarse_tolerance():
    """Found by benchmarks/check_bodies.py: at tolerance 0.03 the 8-facet hull of this cut
    ellipsoid bounded 0.03002; the facet-size search shrank by 3% a try and met the same
    hull 12 times (the hull changes only in steps), then refused."""
    from shadelab.geometry.ellipsoid import Ellipsoid

    planes = [[0.8414570897769152, 0.5363344946468855, -0.06553835454170616, 0.6373183937470543],
              [-0.28369667062361287, -0.9170317596460068, -0.28030153563194343, 0.49915641114187315]]
    body = ConvexBody(Ellipsoid(1.972824424998075, 1.385660374119836, 1.2120362166608645), planes, "ellipsoid")
    mesh = body.tessellate(tolerance=3e-2)
    stats = mesh.statistics()
    assert stats["watertight"] and stats["convex"] and stats["euler_characteristic"] == 2
    assert 0 < mesh.max_deviation <= 3e-2
    assert sampled_distance(body, mesh, 20000, np.random.default_rng(3)) <= mesh.max_deviation * (1 + 1e-9)


def test_a_small_cap_of_a_large_hyperboloid_is_a_body_not_a_sliver():
    """Found by benchmarks/check_bodies.py: this cut of a hyperboloid sheet, 0.045 deep in
    places, was refused as "a sliver, too thin to have a volume": at the reference facet
    size all of its points lay on one plane. It is built now (a finer reference), with the
    volume of a Monte Carlo count over its bounding box, and a certified mesh."""
    from shadelab.geometry.projective import HyperboloidSheet

    a, b, c = 1.2579855808009586, 1.6634501039516174, 1.5785552060453982
    planes = np.array([[0.0, 0.0, 1.0, -2.5285021470541666],
                       [-0.5591782983858766, -0.7651231425806037, 0.31922751651738407, -1.3471708381136125],
                       [0.3307484713728173, -0.10569796354391509, 0.9377810987577078, -1.5355903405344289]])
    body = ConvexBody(HyperboloidSheet(a, b, c), planes, "hyperboloid")
    mesh = body.tessellate(tolerance=3e-3)
    stats = mesh.statistics()
    assert stats["watertight"] and stats["convex"] and stats["euler_characteristic"] == 2
    assert 0 < mesh.max_deviation <= 3e-3
    assert sampled_distance(body, mesh, 20000, np.random.default_rng(5)) <= mesh.max_deviation * (1 + 1e-9)
    pos, _ = mesh.merged()
    lo, hi = pos.min(axis=0) - 0.01, pos.max(axis=0) + 0.01  # the body is within max_deviation of the mesh
    x = np.random.default_rng(6).uniform(lo, hi, size=(1_000_000, 3))
    inside = np.all(x @ planes[:, :3].T + planes[:, 3] <= 0, axis=1) & (x[:, 2] > 0) \
        & ((x[:, 2] / c) ** 2 - (x[:, 0] / a) ** 2 - (x[:, 1] / b) ** 2 >= 1)
    p, box = inside.mean(), float(np.prod(hi - lo))
    assert abs(body.volume() - p * box) <= 4 * box * math.sqrt(p * (1 - p) / len(x))


def test_a_tiny_face_of_a_polyhedron_is_kept_and_the_mesh_stays_closed():
    """check_bodies' polyhedron 708: fourteen planes, one of whose faces is a triangle with
    edges of 4e-5 and 6e-5 (area about 1e-9 of the body's size squared). It was taken for a
    plane that only touches the body and dropped, leaving a hole (Euler characteristic 1).
    Checked against scipy's half-space intersection: the same corners, the same volume."""
    from scipy.spatial import ConvexHull, HalfspaceIntersection

    planes = np.array([[0.0, 0.0, -1.0, 0.0], [0.0, 0.0, 1.0, -2.6535896144693916], [0.9661273750228851, 0.25806568007270847, -0.3163491481031949, -1.0], [-0.824562524748753, 0.5657708394570738, 0.14555378025130916, -1.0], [-0.9744615031076355, 0.22455462355784994, -0.40576037569251433, -1.0], [-0.9910241213193643, 0.13368317382221986, 0.4232130880274555, -1.0], [0.05484490900060649, -0.9984948852932173, 0.41420631060751756, -1.0], [0.879957363515524, -0.47505266907450155, -0.47283521958296715, -1.0], [0.8904901076099889, -0.4550026024637115, 0.03382733436277774, -1.0], [0.9839017655911328, -0.17871014427460896, 0.14685986723360223, -1.0], [1.0, 0.0, 0.0, -1.5], [-0.5048461045998576, 0.8632093666488737, 0.0, -1.5], [-0.4902608213406994, -0.8715757724135882, 0.0, -1.5], [0.9123997092257078, 0.31624003344556245, 0.2598442068840357, -0.5120913683290592]])
    body = ConvexBody(None, planes, "polyhedron")
    mesh = body.tessellate(tolerance=0.03)
    stats = mesh.statistics()
    assert stats["watertight"] and stats["convex"] and stats["euler_characteristic"] == 2, stats
    assert stats["faces"] == 9
    inside = mesh.positions.mean(axis=0)  # any point strictly inside will do: checked
    assert np.all(planes[:, :3] @ inside + planes[:, 3] < -1e-6)
    hull = ConvexHull(HalfspaceIntersection(planes, inside).intersections)
    assert mesh.volume() == pytest.approx(hull.volume, rel=1e-12)
    assert body.volume() == pytest.approx(hull.volume, rel=1e-12)
    assert mesh.area() == pytest.approx(hull.area, rel=1e-12)


def test_a_small_polyhedron_far_from_the_origin_keeps_its_volume_digits():
    """check_bodies' polyhedron 740: fourteen planes leave a tetrahedron 2e-3 across at
    z = 1.8. The mesh's volume, summed about the origin, lost six digits (2.3e-6 relative
    below the true volume, with max_deviation 0); about the vertices' mean it keeps them.
    Checked against |det| / 6 of its four corners (scipy's half-space intersection), about
    its own first corner."""
    from scipy.spatial import HalfspaceIntersection

    planes = np.array([[0.0, 0.0, -1.0, 0.0], [0.0, 0.0, 1.0, -1.8153704408593168], [-0.5939209688873637, 0.804523388544979, 0.3791415832748821, -1.0], [-0.9963898982681849, -0.08489505656465533, 0.0988925478800795, -1.0], [-0.49167705008693163, -0.8707776285698967, -0.2920421719937165, -1.0], [0.062152865415288285, -0.9980666417232213, 0.43387561930286034, -1.0], [1.0, 0.0, 0.0, -1.5], [-0.5048461045998576, 0.8632093666488737, 0.0, -1.5], [-0.4902608213406994, -0.8715757724135882, 0.0, -1.5], [-0.8991341005388503, -0.17734568163107498, -0.4001329509738009, 2.339893772771618]])
    body = ConvexBody(None, planes, "polyhedron")
    mesh = body.tessellate(tolerance=0.01)
    corners = HalfspaceIntersection(planes, mesh.positions.mean(axis=0)).intersections
    corners = np.unique(np.round(corners, 15), axis=0)
    assert len(corners) == 4
    exact = abs(np.linalg.det(corners[1:] - corners[0])) / 6.0
    assert mesh.max_deviation == 0.0
    assert mesh.volume() == pytest.approx(exact, rel=1e-10)
    assert body.volume() == pytest.approx(exact, rel=1e-10)
