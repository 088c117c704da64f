"""Random bodies of every kind, outside the test suite: each is built, tessellated at a
random tolerance and checked (docs/bodies-check.md says what, and shows the last run):

* the mesh: watertight, convex, Euler characteristic 2, outward (every facet's normal
  points away from the body's inside), inscribed (every vertex in the body);
* max_deviation within the tolerance, and the two-sided distance within max_deviation:
  - true surface -> polyhedron: dense points of the true surface (rims and side at 1,200
    generatrices a piece; 8,000 kept directions on a doubly curved one), their exact
    distance to the triangle set (every triangle that can be nearest is tried);
  - polyhedron -> true surface: 25 points a triangle (a barycentric grid of step 1/6),
    their exact distance to the body's boundary. For a point x of a convex body
    K = Q & H_1 & ... & H_m the largest ball about x inside K is the largest one inside Q
    and inside every H_i, so dist(x, dK) = min(dist(x, dQ), dist(x, plane_i)); dist(x, dQ)
    is the nearest point of the quadric X M X + 2 b.X + c = 0, y = (I - mu M)^-1 (x + mu b)
    with F(y(mu)) = 0 on the one interval where I - mu M > 0 (F(y(mu)) increases there:
    one root, found by bisection; that stationary point is the global nearest one of a
    single quadratic constraint). No clipping to the kept region is needed, and the value
    is checked against an independent upper bound (points of the true surface) per point;
* the measures: 0 <= true volume - volume <= true area x max_deviation, and
  area <= true area <= area + 2 d M + 4 pi d^2 (d = max_deviation, M the polyhedron's
  integral mean curvature, 1/2 sum of edge length x exterior angle: Steiner's formula for
  the polyhedron grown by d, which holds the body);
* a refusal must name a real reason, and one saying "nothing is left" or "a sliver" is
  checked: a point of the body found at depth r proves a thickness 2V/A >= 2r/3 (V >= r A/3
  for a convex body), and a refusal below that is a bad one.

The torus hull (its own body, no quadric): its boundary's distance is exact in closed form
in each point's meridian half-plane (torus_boundary_distance); the true-surface samples are
a grid of the tube, random tube points, every plane's section curve and the three-plane
points of K; its measures are Pappus's (uncut) or torus_sections.py's quadrature (cut: scipy
quad at 1e-10 relative, an estimate, not a bound: each gap is allowed the error quad
reports besides float64's), and they are checked again at a quarter of the tolerance, where
neither gap may grow (they converge).

Resumable: each chunk of 50 bodies of one kind is saved as JSON under --results, keyed by
the sources of the geometry modules that kind's bodies are made by; a rerun skips the chunks
saved by the same code, and the table in --out is written from every such chunk found.
Every failing body is logged with its seed, kind, index, parameters, planes, tolerance and
the check that failed with its numbers; it is rerun alone by --only KIND --index I.

    PYTHONPATH=src python benchmarks/check_bodies.py --count 1000 --jobs 2
    PYTHONPATH=src python benchmarks/check_bodies.py --kinds torus_hull --count 1000 --jobs 1
    PYTHONPATH=src python benchmarks/check_bodies.py --only cylinder --index 17
    PYTHONPATH=src python benchmarks/check_bodies.py --selftest
"""
from __future__ import annotations

import argparse
import hashlib
import json
import math
import multiprocessing
import os
import platform
import re
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from shadelab.errors import SceneError  # noqa: E402
from shadelab.geometry.convex_body import MIN_THICKNESS, ConvexBody  # noqa: E402
from shadelab.geometry.ellipsoid import Ellipsoid  # noqa: E402
from shadelab.geometry.projective import HyperboloidSheet, Paraboloid  # noqa: E402
from shadelab.geometry.quadric import EllipticCone, EllipticCylinder  # noqa: E402
from shadelab.geometry.torus_hull import TorusHull  # noqa: E402

# (Appended kinds keep the others' seeds: a body's seed is (run seed, index in KINDS, index).)
KINDS = ["cone", "cone_sector", "cylinder", "cylinder_sector", "polyhedron", "ellipsoid", "paraboloid", "hyperboloid",
         "torus_hull"]
CHUNK = 50
BASE = (0.0, 0.0, -1.0, 0.0)
REASONS = ("nothing is left", "sliver", "unbounded")
SLACK = 1e-9  # relative: a measured distance may pass max_deviation by this much (float64)


def _plane_through(rng, p):
    n = rng.normal(size=3)
    n /= np.linalg.norm(n)
    return [*map(float, n), -float(n @ p)]


def random_spec(kind: str, rng) -> dict:
    """One random body, as plain numbers: {"kind", "quadric": [args], "planes", "box"}."""
    a, b = (float(v) for v in rng.uniform(0.3, 2.0, size=2))
    h = float(rng.uniform(0.5, 3.0))
    cuts = int(rng.integers(0, 4))
    box = [[-a, -b, 0.0], [a, b, h]]
    if kind == "torus_hull":
        return _random_torus_spec(rng, cuts)
    if kind in ("cone", "cone_sector"):
        args, planes = [a, b, h], [BASE]
    elif kind in ("cylinder", "cylinder_sector"):
        args, planes = [a, b], [BASE, [0.0, 0.0, 1.0, -h]]
    elif kind == "ellipsoid":
        args, planes = [a, b, h / 2], []
        box = [[-a, -b, -h / 2], [a, b, h / 2]]
    elif kind == "paraboloid":
        # z >= x^2/a^2 + y^2/b^2 up to z = h: at the top |x| reaches a sqrt(h), more than a
        # when h > 1 (the refusal check's random points fill this box).
        args, planes = [a, b], [[0.0, 0.0, 1.0, -h]]
        box = [[-a * math.sqrt(h), -b * math.sqrt(h), 0.0], [a * math.sqrt(h), b * math.sqrt(h), h]]
    elif kind == "hyperboloid":
        args, planes = [a, b, float(rng.uniform(0.2, 0.8) * h)], [[0.0, 0.0, 1.0, -h]]
        box = [[-a * h / args[2], -b * h / args[2], 0.0], [a * h / args[2], b * h / args[2], h]]
    else:
        args = None
        us = np.sort(rng.uniform(0, 2 * math.pi, int(rng.integers(3, 9))))
        planes = [BASE, [0.0, 0.0, 1.0, -h]] + [[math.cos(u), math.sin(u), float(rng.uniform(-0.5, 0.5)), -1.0]
                                                 for u in us]
        planes += [[math.cos(u), math.sin(u), 0.0, -1.5] for u in (0.0, 2.1, 4.2)]
        box = [[-3.0, -3.0, 0.0], [3.0, 3.0, h]]
    if kind.endswith("sector"):
        half = math.radians(float(rng.uniform(5.0, 180.0))) / 2
        planes += [[-math.sin(half), math.cos(half), 0.0, 0.0], [-math.sin(half), -math.cos(half), 0.0, 0.0]]
    spec = {"kind": kind, "quadric": args, "planes": planes, "box": box}
    q = make_quadric(spec)
    for _ in range(cuts):  # planes through a random point of the solid
        for _ in range(1000):
            p = rng.uniform([-a, -b, 0.0], [a, b, h])
            if kind == "ellipsoid":
                p[2] -= h / 2
            if q is None or q.inside(p, 0.0):
                break
        planes.append(_plane_through(rng, p))
    spec["tolerance"] = float(rng.choice([3e-2, 1e-2, 3e-3]))
    return spec


def _random_torus_spec(rng, cuts) -> dict:
    """A torus hull: R in [0.3, 2], r in [0.1, 0.9] R, 0-3 planes through a random point of
    it, a random normal each (its own body: no quadric, "torus": [R, r])."""
    R = float(rng.uniform(0.3, 2.0))
    r = float(rng.uniform(0.1, 0.9) * R)
    box = [[-(R + r), -(R + r), -r], [R + r, R + r, r]]
    planes = []
    for _ in range(cuts):
        for _ in range(1000):
            p = rng.uniform(box[0], box[1])
            if torus_outside(p[None], R, r)[0] < 0:
                break
        planes.append(_plane_through(rng, p))
    return {"kind": "torus_hull", "quadric": None, "torus": [R, r], "planes": planes, "box": box,
            "tolerance": float(rng.choice([3e-2, 1e-2, 3e-3]))}


def make_quadric(spec):
    cls = {"cone": EllipticCone, "cone_sector": EllipticCone, "cylinder": EllipticCylinder,
           "cylinder_sector": EllipticCylinder, "ellipsoid": Ellipsoid, "paraboloid": Paraboloid,
           "hyperboloid": HyperboloidSheet}.get(spec["kind"])
    return None if cls is None else cls(*spec["quadric"])


def build(spec):
    if spec["kind"] == "torus_hull":
        return TorusHull(*spec["torus"], spec["planes"])
    return ConvexBody(make_quadric(spec), spec["planes"], spec["kind"])


# ---- the torus hull T (R, r, axis z): in the meridian half-plane (rho, z) of a point its
# profile is the half circle rho = R + r cos t, z = r sin t (|t| <= 90 degrees) and the
# segments z = +-r, 0 <= rho <= R (the discs). The solid is a body of revolution, so the
# nearest point of its boundary to x lies in x's own meridian half-plane (the distance to a
# point (rho', z') at azimuth dtheta, rho^2 + rho'^2 - 2 rho rho' cos dtheta + dz^2, is least
# at dtheta = 0): dist(x, dT) is the distance in that half-plane to the profile, closed form.

def torus_boundary_distance(x, R, r):
    """Exact distance of each point x (N, 3), inside or out, to the torus hull's boundary:
    the least of the distances to the half circle (its nearest point along the ray from the
    circle's centre (R, 0) when that ray points outwards, rho >= R, else the nearer end
    (R, +-r)) and to the disc segments (the nearest point (clip(rho, 0, R), +-r))."""
    rho, az = np.hypot(x[:, 0], x[:, 1]), np.abs(x[:, 2])
    arc = np.where(rho >= R, np.abs(np.hypot(rho - R, x[:, 2]) - r), np.hypot(rho - R, az - r))
    segment = np.hypot(rho - np.clip(rho, 0.0, R), az - r)
    return np.minimum(arc, segment)


def torus_outside(x, R, r):
    """How far each point is outside the torus hull (negative inside): over rho <= R the
    discs' |z| - r; beyond it the tube circle's |(rho - R, z)| - r. Outside, it is the exact
    distance to the solid (the nearest point of the profile region, a convex set of the
    half-plane: the disc's edge (R, +-r) is never nearer than the circle)."""
    rho = np.hypot(x[:, 0], x[:, 1])
    return np.where(rho <= R, np.abs(x[:, 2]) - r, np.hypot(rho - R, x[:, 2]) - r)


def torus_samples(body, rng, per_circle=720, rings=61, count=10_000, per_curve=4000):
    """Points of the kept true surface where the surface-to-polyhedron distance can peak
    (at K's extreme points: the tube, its rims and where the planes meet it, and the meeting
    points of three planes, the discs' counted): a theta x phi grid of the tube (rims
    included) and random tube points, each plane's section curve of the tube (at each
    theta the phi with alpha cos phi + beta sin phi + gamma = 0, closed form), and the
    three-plane points of K; those the planes keep."""
    R, r, pl = body.R, body.r, body.planes

    def point(th, ph):
        rho = R + r * np.cos(ph)
        return np.stack([rho * np.cos(th), rho * np.sin(th), r * np.sin(ph)], axis=-1)

    th, ph = np.meshgrid(np.linspace(0, 2 * math.pi, per_circle, endpoint=False),
                         np.linspace(-math.pi / 2, math.pi / 2, rings), indexing="ij")
    pts = [point(th.ravel(), ph.ravel()),
           point(rng.uniform(0, 2 * math.pi, count), rng.uniform(-math.pi / 2, math.pi / 2, count))]
    t = np.linspace(0, 2 * math.pi, per_curve, endpoint=False)
    for A, B, C, D in pl:
        h = A * np.cos(t) + B * np.sin(t)
        alpha, beta, gamma = h * r, np.full_like(t, C * r), h * R + D
        amp = np.hypot(alpha, beta)
        ok = amp > np.abs(gamma)
        base = np.arctan2(beta, alpha)
        half = np.arccos(np.clip(-gamma / np.maximum(amp, 1e-300), -1, 1))
        for sign in (1, -1):
            p = (base + sign * half + math.pi) % (2 * math.pi) - math.pi
            keep = ok & (np.abs(p) <= math.pi / 2)
            pts.append(point(t[keep], p[keep]))
    from itertools import combinations

    allp = np.vstack([pl.reshape(-1, 4), [[0.0, 0.0, 1.0, -r], [0.0, 0.0, -1.0, -r]]])
    corners = []
    for i, j, k in combinations(range(len(allp)), 3):
        a = allp[[i, j, k], :3]
        if abs(np.linalg.det(a)) > 1e-9:
            q = np.linalg.solve(a, -allp[[i, j, k], 3])
            if torus_outside(q[None], R, r)[0] <= 1e-12 * body.size:
                corners.append(q)
    pts = np.concatenate(pts + [np.array(corners).reshape(-1, 3)])
    if len(pl):
        pts = pts[np.all(pts @ pl[:, :3].T + pl[:, 3] <= 1e-12 * body.size, axis=1)]
    return pts


def surface_samples(body, rng, directions=8000, per_piece=1200):
    if isinstance(body, TorusHull):
        return torus_samples(body, rng)
    if body.quadric is not None and getattr(body.quadric, "doubly_curved", False):
        # Directions the planes keep, drawn in batches until there are `directions` (or 40
        # batches: a small kept patch); their images are points of the true surface.
        sph, kept = body._sphere, []
        for _ in range(40):
            u = rng.normal(size=(directions, 3))
            w = u / np.linalg.norm(u, axis=1, keepdims=True)
            if len(sph.planes):
                w = w[np.all(w @ sph.planes[:, :3].T + sph.planes[:, 3] <= 0, axis=1)]
            kept.append(w)
            if sum(len(k) for k in kept) >= directions:
                break
        return sph.to_real(np.concatenate(kept)[:directions])
    pts = []
    for pc in body.pieces:
        if pc.empty:
            continue
        t = np.linspace(pc.t0, pc.t1, per_piece)
        lo, hi = body.s_on(pc.lo, t)[0], body.s_on(pc.hi, t)[0]
        for f in (0.0, 1.0, 0.5):
            pts.append(body.quadric.points(t, lo + f * (hi - lo)))
    return np.concatenate(pts) if pts else np.zeros((0, 3))


def surface_to_mesh(points, corners, bound=None):
    """Distance of each point to the triangle set (T, 3, 3) (module docstring): the best of
    the 8 triangles with the nearest centroids, an upper bound; for the points where that
    passes ``bound`` (all when None) the exact distance: each triangle that could be
    nearer (its centroid within that bound plus its own radius) is tried too."""
    if len(points) == 0:
        return np.zeros(0)
    centroid = corners.mean(axis=1)
    radius = np.linalg.norm(corners - centroid[:, None], axis=-1).max(axis=1)
    tree = cKDTree(centroid)
    k = min(8, len(corners))
    _, near = tree.query(points, k=k)
    near = near.reshape(len(points), k)
    pi = np.repeat(np.arange(len(points)), k)
    best = point_triangle_distance(points[pi], corners[near.ravel()]).reshape(-1, k).min(axis=1)
    todo = np.arange(len(points)) if bound is None else np.nonzero(best > bound)[0]
    if len(todo) == 0:
        return best
    # Triangles nearer than `best` have their centroid within best + their radius: the small
    # ones by a ball query (radius best + the largest small radius), the large ones always.
    small = radius <= 2.0 * np.median(radius)
    limit = float(radius[small].max())
    big = np.nonzero(~small)[0]
    lists = tree.query_ball_point(points[todo], best[todo] + limit, return_sorted=False)
    counts = np.array([len(c) for c in lists])
    pi = np.concatenate([np.repeat(todo, counts), np.repeat(todo, len(big))])
    ti = np.concatenate([np.fromiter((t for c in lists for t in c), np.int64, counts.sum()), np.tile(big, len(todo))])
    out = best.copy()
    for chunk in np.array_split(np.arange(len(pi)), max(1, len(pi) // 500_000)):
        np.minimum.at(out, pi[chunk], point_triangle_distance(points[pi[chunk]], corners[ti[chunk]]))
    return out


def point_triangle_distance(p, tri):
    """Distance of each point p[i] to the triangle tri[i] (3, 3): the plane distance where
    the foot falls inside, else the nearest of the three edges (clamped projections)."""
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    n = np.cross(b - a, c - a)
    nn = np.maximum(np.einsum("ij,ij->i", n, n), 1e-300)
    inside = np.ones(len(p), bool)
    for u, v in ((a, b), (b, c), (c, a)):
        inside &= np.einsum("ij,ij->i", np.cross(v - u, p - u), n) >= 0
    plane = np.abs(np.einsum("ij,ij->i", p - a, n)) / np.sqrt(nn)
    edge = np.full(len(p), np.inf)
    for u, v in ((a, b), (b, c), (c, a)):
        d = v - u
        t = np.clip(np.einsum("ij,ij->i", p - u, d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-300), 0.0, 1.0)
        edge = np.minimum(edge, np.linalg.norm(p - u - t[:, None] * d, axis=1))
    return np.where(inside, plane, edge)


def quadric_form(q):
    """(M, b, c, sheet) with the solid F(X) = X M X + 2 b . X + c <= 0 and sheet(X) its side."""
    name = type(q).__name__
    if name == "EllipticCone":
        return (np.diag([q.a ** -2, q.b ** -2, -q.h ** -2]), np.array([0.0, 0.0, 1.0 / q.h]), -1.0,
                lambda x: x[..., 2] <= q.h)
    if name == "EllipticCylinder":
        return np.diag([q.a ** -2, q.b ** -2, 0.0]), np.zeros(3), -1.0, None
    if name == "Ellipsoid":
        return np.diag(q.axes ** -2.0), np.zeros(3), -1.0, None
    if name == "Paraboloid":
        return np.diag([q.a ** -2, q.b ** -2, 0.0]), np.array([0.0, 0.0, -0.5]), 0.0, None
    if name == "HyperboloidSheet":
        return np.diag([q.a ** -2, q.b ** -2, -q.c ** -2]), np.zeros(3), 1.0, lambda x: x[..., 2] > 0
    raise ValueError(name)


def quadric_depth(x, q):
    """Exact distance of each point x (N, 3) inside the quadric solid to its surface
    (module docstring): the root mu of F(y(mu)) = 0 on (0, 1 / max m) by bisection."""
    M, b, c, _ = quadric_form(q)
    m = np.diag(M)
    i = int(np.argmax(m))
    hi_mu = 1.0 / m[i]
    out = np.empty(len(x))
    for part in np.array_split(np.arange(len(x)), max(1, len(x) // 100_000)):
        p = x[part]

        def foot(mu):
            return (p + mu[:, None] * b) / (1.0 - mu[:, None] * m)

        def F(y):
            return y * y @ m + 2.0 * y @ b + c

        lo, hi = np.zeros(len(p)), np.full(len(p), hi_mu)
        for _ in range(80):
            mid = 0.5 * (lo + hi)
            with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
                up = ~(F(foot(mid)) < 0.0)  # nan/inf (mu at the pole) counts as past the root
            hi = np.where(up, mid, hi)
            lo = np.where(up, lo, mid)
        y = foot(lo)
        # F(y) < 0 at the pole's side: a point on (or at float64 distance from) the axis
        # whose coordinate i is 0; the nearest points are then at mu = 1 / m_i with y_i
        # free, set by F(y) = 0 (b_i = 0 for every quadric here).
        pole = F(y) < -1e-9
        if np.any(pole):
            with np.errstate(divide="ignore", invalid="ignore"):
                yp = (p[pole] + hi_mu * b) / np.where(np.arange(3) == i, 1.0, 1.0 - hi_mu * m)
            yp[:, i] = 0.0
            yp[:, i] = np.sqrt(np.maximum(-F(yp), 0.0) / m[i])
            y[pole] = yp
        out[part] = np.linalg.norm(y - p, axis=1)
    return out


def boundary_depth(body, x):
    """Exact distance of each point x (N, 3) of the body to its boundary: the nearest of
    the quadric's surface and the planes (module docstring)."""
    depth = np.full(len(x), np.inf)
    if len(body.planes):
        depth = np.min(-(x @ body.planes[:, :3].T + body.planes[:, 3]), axis=1)
    if isinstance(body, TorusHull):
        depth = np.minimum(depth, torus_boundary_distance(x, body.R, body.r))
    elif body.quadric is not None:
        depth = np.minimum(depth, quadric_depth(x, body.quadric))
    return depth


def sample_triangles(corners, steps=6):
    """Points of a barycentric grid of step 1/steps on every triangle, less the corners."""
    ij = [(i, j) for i in range(steps + 1) for j in range(steps + 1 - i)]
    bary = np.array([(i, j, steps - i - j) for i, j in ij if max(i, j, steps - i - j) < steps], float) / steps
    return np.einsum("pk,tkj->tpj", bary, corners).reshape(-1, 3), len(bary)


def mesh_to_surface(body, corners, samples):
    """(exact distance of the grid points of every triangle to the body's boundary, the
    worst excess of it over an upper bound: the nearest true-surface sample)."""
    x, _ = sample_triangles(corners)
    exact = boundary_depth(body, x)
    excess = 0.0
    if len(samples):
        bound = cKDTree(samples).query(x)[0]
        excess = float(np.max(exact - bound))
    return np.abs(exact), excess


def inside_excess(body, pos):
    """How far outside the body the points are, at most (first order for the quadric)."""
    worst = float(np.max(pos @ body.planes[:, :3].T + body.planes[:, 3])) if len(body.planes) else -np.inf
    if isinstance(body, TorusHull):
        return max(worst, float(np.max(torus_outside(pos, body.R, body.r))))
    q = body.quadric
    if isinstance(q, EllipticCone):
        # F's gradient vanishes at the apex (a vertex of most cones: F / |grad F| there is
        # 0 / 0); G = r - (1 - z/h), r = |(x/a, y/b)|, is homogeneous about the apex and its
        # gradient at least 1/h long.
        u, v = pos[:, 0] / q.a, pos[:, 1] / q.b
        r = np.hypot(u, v)
        G = r - (1.0 - pos[:, 2] / q.h)
        with np.errstate(invalid="ignore", divide="ignore"):
            g = np.sqrt(np.where(r > 0, (u / q.a) ** 2 + (v / q.b) ** 2, 0.0) / np.where(r > 0, r * r, 1.0) + q.h ** -2)
        worst = max(worst, float(np.max(G / g)))
        if not np.all(pos[:, 2] <= q.h * (1 + 1e-12)):
            worst = math.inf
    elif q is not None:
        M, b, c, sheet = quadric_form(q)
        F = np.einsum("ij,jk,ik->i", pos, M, pos) + 2 * pos @ b + c
        g = 2 * np.linalg.norm(pos @ M + b, axis=1)
        worst = max(worst, float(np.max(F / np.maximum(g, 1e-300))))
        if sheet is not None and not np.all(sheet(pos)):
            worst = math.inf
    return worst


def mean_curvature_integral(pos, tri, normals):
    """1/2 sum over edges of length x exterior angle of the closed convex polyhedron."""
    e = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    f = np.tile(np.arange(len(tri)), 3)
    key = np.sort(e, axis=1)
    order = np.lexsort((key[:, 1], key[:, 0]))
    key, f = key[order], f[order]
    same = np.all(key[1:] == key[:-1], axis=1)
    first = np.nonzero(same)[0]
    cos = np.clip(np.einsum("ij,ij->i", normals[f[first]], normals[f[first + 1]]), -1.0, 1.0)
    length = np.linalg.norm(pos[key[first, 0]] - pos[key[first, 1]], axis=1)
    return 0.5 * float(np.sum(length * np.arccos(cos)))


def deepest_point(spec, body, rng, n=20_000):
    """The deepest of n random points of the spec's box that lie in the body (0: none)."""
    lo, hi = np.array(spec["box"][0]), np.array(spec["box"][1])
    x = rng.uniform(lo, hi, size=(n, 3))
    planes = np.asarray(spec["planes"], float).reshape(-1, 4)
    planes = planes / np.linalg.norm(planes[:, :3], axis=1, keepdims=True)
    ok = np.all(x @ planes[:, :3].T + planes[:, 3] < 0, axis=1) if len(planes) else np.ones(n, bool)
    q = make_quadric(spec)
    if q is not None:
        ok &= q.inside(x, 0.0)
    if spec["kind"] == "torus_hull":
        ok &= torus_outside(x, *spec["torus"]) < 0
    x = x[ok]
    if not len(x):
        return 0.0
    depth = np.min(-(x @ planes[:, :3].T + planes[:, 3]), axis=1) if len(planes) else np.full(len(x), np.inf)
    if q is not None:
        depth = np.minimum(depth, quadric_depth(x, q))
    if spec["kind"] == "torus_hull":
        depth = np.minimum(depth, torus_boundary_distance(x, *spec["torus"]))
    return float(depth.max())


def selftest(n_points=300, n_rays=400_000) -> list:
    """The exact distance to each quadric against an independent measurement: points of
    the surface cast along 400,000 random rays from an inside point; for 300 inside points
    the exact distance must never pass the nearest of them, and be within their spacing."""
    rng = np.random.default_rng(1)
    rows = []
    for kind, args, origin in [("ellipsoid", [1.3, 0.5, 0.8], [0, 0, 0]), ("cylinder", [1.7, 0.4], [0, 0, 0]),
                               ("cone", [1.2, 0.6, 2.0], [0, 0, 0.5]), ("paraboloid", [0.7, 1.5], [0, 0, 1.0]),
                               ("hyperboloid", [0.6, 1.1, 0.9], [0, 0, 1.5])]:
        q = make_quadric({"kind": kind, "quadric": args})
        M, b, c, sheet = quadric_form(q)
        o = np.array(origin, float)
        d = rng.normal(size=(n_rays, 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        A, B, C = np.einsum("ij,jk,ik->i", d, M, d), d @ M @ o + d @ b, o @ M @ o + 2 * o @ b + c
        with np.errstate(invalid="ignore", divide="ignore"):
            t = np.where(np.abs(A) > 1e-12, (-B + np.sqrt(B * B - A * C)) / A, -C / (2 * B))
        surface = o + t[:, None] * d
        surface = surface[np.isfinite(surface).all(axis=1) & (np.linalg.norm(surface - o, axis=1) < 4)]
        if sheet is not None:
            surface = surface[sheet(surface)]
        x = o + rng.uniform(-0.3, 0.3, size=(n_points, 3))
        x = x[np.einsum("ij,jk,ik->i", x, M, x) + 2 * x @ b + c < 0]
        exact, sampled = quadric_depth(x, q), cKDTree(surface).query(x)[0]
        rows.append((kind, len(x), float(np.max(exact - sampled)), float(np.max(sampled - exact)), 1e-3))
    # Points on an axis (the root sits at the pole, the nearest points are not unique): closed forms.
    axis = np.array([[0.0, 0.0, 0.3], [0.0, 0.0, 1.0]])
    for kind, args, x, want in [("cylinder", [1.7, 0.4], axis, [0.4, 0.4]),
                                ("cone", [1.2, 0.6, 2.0], axis, (2.0 - axis[:, 2]) * 0.6 / math.hypot(2.0, 0.6)),
                                ("ellipsoid", [1.3, 0.5, 0.8], np.zeros((1, 3)), [0.5])]:
        err = np.abs(quadric_depth(x, make_quadric({"kind": kind, "quadric": args})) - want)
        rows.append((f"{kind} on its axis", len(x), float(err.max()), float(err.max()), 1e-12))
    rows += torus_selftest(rng)
    rows += box_selftest()
    return rows


def box_selftest(per_kind=20) -> list:
    """The refusal check looks for deep points in the spec's box: it must hold the body.
    For random bodies of every kind (their own seeds), how far a vertex of the mesh at
    tolerance 3e-2 lies outside the box (0 when it holds them all)."""
    rows = []
    for kind in KINDS:
        worst, n = 0.0, 0
        for index in range(per_kind):
            spec = random_spec(kind, np.random.default_rng([999, KINDS.index(kind), index]))
            try:
                pos = build(spec).tessellate(tolerance=3e-2).positions
            except SceneError:
                continue
            lo, hi = np.array(spec["box"][0]), np.array(spec["box"][1])
            worst = max(worst, float(np.max(np.maximum(lo - pos, pos - hi))))
            n += 1
        rows.append((f"{kind}: the refusal check's box holds the mesh", n, max(worst, 0.0), max(worst, 0.0), 1e-12))
    return rows


def torus_selftest(rng, n_points=2000) -> list:
    """torus_boundary_distance against the nearest of a dense grid on the boundary (the
    tube at 3,000 x 300 (theta, phi), each disc at 3,000 x 400 (theta, rho)): for points
    inside and outside, never above the nearest grid point, and below it by at most the
    grid's covering radius delta (half the diagonal of its largest cell); and closed forms
    (the axis, the tube circle's centre, points straight out of the tube and over a disc)."""
    rows = []
    for R, r in ((1.0, 0.35), (0.6, 0.5), (2.0, 0.3)):
        n, m, k = 3000, 300, 400
        th = np.linspace(0, 2 * math.pi, n, endpoint=False)
        t, ph = np.meshgrid(th, np.linspace(-math.pi / 2, math.pi / 2, m + 1), indexing="ij")
        rho = R + r * np.cos(ph)
        tube = np.stack([rho * np.cos(t), rho * np.sin(t), r * np.sin(ph)], axis=-1).reshape(-1, 3)
        t, rad = np.meshgrid(th, np.linspace(0, R, k + 1), indexing="ij")
        disc = np.stack([rad * np.cos(t), rad * np.sin(t), np.full_like(t, r)], axis=-1).reshape(-1, 3)
        surface = np.vstack([tube, disc, disc * [1, 1, -1]])
        step_theta, step_phi, step_rho = 2 * math.pi * (R + r) / n, math.pi * r / m, R / k
        delta = 0.5 * max(math.hypot(step_theta, step_phi), math.hypot(step_theta, step_rho))
        x = rng.uniform([-(R + r) * 1.2] * 2 + [-r * 1.5], [(R + r) * 1.2] * 2 + [r * 1.5], size=(n_points, 3))
        exact, sampled = torus_boundary_distance(x, R, r), cKDTree(surface).query(x)[0]
        rows.append((f"torus hull R = {R:g}, r = {r:g}", len(x), float(np.max(exact - sampled)),
                     float(np.max(sampled - exact)), delta))
        s = 0.1 * r
        cases = [([0.0, 0.0, 0.3 * r], 0.7 * r), ([R, 0.0, 0.0], r), ([0.0, R, 0.0], r),
                 ([R + r + s, 0.0, 0.0], s), ([(R + r * 0.6) / math.sqrt(2)] * 2 + [0.8 * r], 0.0),
                 ([0.5 * R, 0.0, r + s], s), ([0.0, -0.2 * R, -r - s], s), ([0.3 * R, 0.0, 0.2 * r], 0.8 * r)]
        got = torus_boundary_distance(np.array([c for c, _ in cases]), R, r)
        err = np.abs(got - np.array([w for _, w in cases]))
        rows.append((f"torus hull R = {R:g}, r = {r:g}, closed forms (axis, centre, out, on, over a disc)",
                     len(cases), float(err.max()), float(err.max()), 1e-12))
    return rows


def body_rng(seed: int, kind: str, index: int):
    return np.random.default_rng([seed, KINDS.index(kind), index])


def check_one(kind: str, index: int, seed: int) -> dict:
    """One body: {"index", "status": ok|FAILED|refused|BAD refusal, "spec", "failed": [...],
    "surface", "mesh" (distance / max_deviation), "reason"}."""
    rng = body_rng(seed, kind, index)
    spec = random_spec(kind, rng)
    rec = {"index": index, "spec": spec, "failed": [], "surface": 0.0, "mesh": 0.0}
    try:
        body = build(spec)
    except SceneError as error:
        text = str(error)
        reason = next((r for r in REASONS if r in text), None)
        rec["reason"] = reason or text
        rec["status"] = "refused" if reason else "BAD refusal"
        if reason in ("nothing is left", "sliver"):
            size = max(v for v in map(abs, np.ravel(spec["box"])))
            size = make_quadric(spec).size if spec["quadric"] else size
            size = 2.0 * sum(spec["torus"]) if spec["kind"] == "torus_hull" else size  # (TorusHull.size)
            depth = deepest_point(spec, None, rng)
            rec["depth_found"] = depth
            if 2 * depth / 3 > MIN_THICKNESS * size:
                rec["status"] = "BAD refusal"
                rec["failed"].append(f"refused ({text}) but a point of the body lies {depth:.3g} deep "
                                     f"(thickness >= {2 * depth / 3:.3g} > {MIN_THICKNESS:g} x size {size:.4g})")
        return rec
    tol = spec["tolerance"]
    try:
        mesh = body.tessellate(tolerance=tol)
    except Exception as error:  # a crash or a refusal at tessellation is a failure to report
        rec["status"] = "FAILED"
        rec["failed"].append(f"tessellate at tolerance {tol}: {error!r}")
        return rec
    fails = rec["failed"]
    stats = mesh.statistics()
    for key in ("watertight", "convex"):
        if not stats[key]:
            fails.append(f"{key}: False")
    if stats["euler_characteristic"] != 2:
        fails.append(f"euler_characteristic {stats['euler_characteristic']}")
    dev = mesh.max_deviation
    rec["max_deviation"] = dev
    if not dev <= tol:
        fails.append(f"max_deviation {dev!r} > tolerance {tol}")
    pos, tri = mesh.merged()
    corners = pos[tri]
    normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-300)
    # Outward: the body's inside (the mean of the vertices, inside a convex body) lies
    # behind every facet.
    behind = np.einsum("ij,ij->i", normals, corners.mean(axis=1) - pos.mean(axis=0))
    if not np.all(behind > 0):
        fails.append(f"outward: {int(np.sum(behind <= 0))} of {len(tri)} facets face inwards or hold the centre")
    out = inside_excess(body, pos)
    if out > 1e-9 * body.size:
        fails.append(f"inscribed: a vertex {out:.3g} outside the body (size {body.size:.4g})")
    samples = surface_samples(body, rng)
    if dev > 0:
        s2m = surface_to_mesh(samples, corners, dev)
        m2s, excess = mesh_to_surface(body, corners, samples)
        rec["surface"] = float(s2m.max() / dev) if len(s2m) else 0.0
        rec["mesh"] = float(m2s.max() / dev)
        for side in ("surface", "mesh"):
            if rec[side] > 1 + SLACK:
                fails.append(f"{side}-to-{'mesh' if side == 'surface' else 'surface'} distance "
                             f"{rec[side] * dev:.6g} = {rec[side]:.6f} x max_deviation {dev:.6g}")
        if excess > 1e-9 * body.size:
            fails.append(f"the check's exact mesh-to-surface distance passes a true-surface point's by {excess:.3g}")
    true_v, true_a = body.volume(), body.area()
    if isinstance(body, TorusHull):
        # Uncut: Pappus's closed forms (float64). Cut: torus_sections.py's quadrature (scipy's
        # quad asked for 1e-10 relative): an estimate, not a bound, so each side is allowed
        # the error quad reports for it, besides float64's 1e-9.
        err_v, err_a = getattr(body, "measure_errors", (0.0, 0.0))
        rel_v, rel_a = 1e-9 + err_v / true_v, 1e-9 + err_a / true_a
    else:
        rel_v = rel_a = 1e-5 if getattr(body.quadric, "doubly_curved", False) and \
            not getattr(body.quadric, "is_sphere", True) else 1e-9
    gaps = measure_gaps(mesh, true_v, true_a, rel_v, rel_a, fails, pos, tri, normals)
    rec["volume_gap"], rec["area_gap"] = gaps[0] / true_v, gaps[1] / true_a
    if isinstance(body, TorusHull):
        # Convergence: a quarter of the tolerance, within its own bounds, and no larger a gap
        # (beyond float64 and the quadrature's estimate) than at the tolerance.
        try:
            fine = body.tessellate(tolerance=tol / 4)
        except Exception as error:
            fails.append(f"tessellate at tolerance {tol / 4}: {error!r}")
        else:
            if not fine.max_deviation <= tol / 4:
                fails.append(f"max_deviation {fine.max_deviation!r} > tolerance {tol / 4}")
            fpos, ftri = fine.merged()
            fc = fpos[ftri]
            fn = np.cross(fc[:, 1] - fc[:, 0], fc[:, 2] - fc[:, 0])
            fn /= np.maximum(np.linalg.norm(fn, axis=1, keepdims=True), 1e-300)
            fgaps = measure_gaps(fine, true_v, true_a, rel_v, rel_a, fails, fpos, ftri, fn, " (tolerance / 4)")
            rec["volume_gap_fine"], rec["area_gap_fine"] = fgaps[0] / true_v, fgaps[1] / true_a
            for what, g, f, slack in (("volume", gaps[0], fgaps[0], rel_v * true_v), ("area", gaps[1], fgaps[1], rel_a * true_a)):
                if f > max(g, 0.0) + slack:
                    fails.append(f"{what} does not converge: gap {g:.6g} at tolerance {tol}, {f:.6g} at {tol / 4}")
    rec["status"] = "FAILED" if fails else "ok"
    return rec


def measure_gaps(mesh, true_v, true_a, rel_v, rel_a, fails, pos, tri, normals, note=""):
    """(true volume - volume, true area - area), each checked against its bounds:
    0 <= true volume - volume <= true area x d, 0 <= true area - area <= Steiner's growth
    2 d M + 4 pi d^2 (module docstring), each with its slack rel x the true value."""
    dev = mesh.max_deviation
    vol, area = mesh.volume(), mesh.area()
    if not -rel_v * true_v <= true_v - vol <= true_a * dev + rel_v * true_v:
        fails.append(f"volume{note}: true {true_v!r}, mesh {vol!r}, allowed gap [0, {true_a * dev:.6g}]")
    steiner = 2 * dev * mean_curvature_integral(pos, tri, normals) + 4 * math.pi * dev * dev
    if not -rel_a * true_a <= true_a - area <= steiner + rel_a * true_a:
        fails.append(f"area{note}: true {true_a!r}, mesh {area!r}, allowed gap [0, {steiner:.6g}] (Steiner)")
    return true_v - vol, true_a - area


def git_commit() -> str:
    try:
        out = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True,
                             text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain", "--", "src", "benchmarks/*.py"],
                               capture_output=True, text=True, check=True).stdout.strip()
        return out + ("+dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


CHECK_VERSION = 4  # bumped whenever what a chunk checks changes
# The geometry modules a kind's bodies are made by (the check imports these); each one's
# own imports within geometry/ are followed (function-level ones included).
ENTRY_MODULES = {"torus_hull": ("torus_hull",)}
QUADRIC_MODULES = ("convex_body", "ellipsoid", "projective", "quadric")


def geometry_sources(kind: str) -> list:
    geometry = ROOT / "src" / "shadelab" / "geometry"
    todo, seen = list(ENTRY_MODULES.get(kind, QUADRIC_MODULES)), set()
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        todo += re.findall(r"from \.(\w+) import", (geometry / f"{name}.py").read_text())
    return sorted(geometry / f"{name}.py" for name in seen) + [ROOT / "src" / "shadelab" / "errors.py"]


def code_hash(kind: str) -> str:
    """What a saved chunk of this kind is valid for: the sources of the geometry modules its
    bodies are made by and the check's version. A chunk saved by other code is run again
    (and left out of the table until it is); an edit to the torus hull's modules leaves the
    quadric kinds' chunks valid, and the other way round."""
    digest = hashlib.sha256(str(CHECK_VERSION).encode())
    for path in geometry_sources(kind):
        digest.update(path.name.encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()[:16]


def saved(results: Path, seed: int, kind: str, chunk: int, code: str) -> bool:
    path = chunk_path(results, seed, kind, chunk)
    try:
        return json.loads(path.read_text()).get("code") == code
    except (OSError, ValueError):
        return False


def chunk_path(results: Path, seed: int, kind: str, chunk: int) -> Path:
    return results / f"seed{seed}" / f"{kind}-{chunk:03d}.json"


def run_chunk(args) -> tuple:
    """Checks one chunk and saves it (to a temporary name, renamed into place)."""
    kind, chunk, seed, results, commit, code = args
    start, load0, t0 = time.process_time(), os.getloadavg()[0], time.time()
    counts, worst, reasons, logged = Counter(), {"surface": 0.0, "mesh": 0.0}, Counter(), []
    for index in range(chunk * CHUNK, (chunk + 1) * CHUNK):
        rec = check_one(kind, index, seed)
        counts[rec["status"]] += 1
        for side in worst:
            worst[side] = max(worst[side], rec[side])
        if "reason" in rec:
            reasons[rec["reason"]] += 1
        if rec["status"] not in ("ok", "refused"):
            logged.append(rec)
            print(f"{rec['status']}: {kind} --index {index} (seed {seed}): {'; '.join(rec['failed'])}\n"
                  f"    {json.dumps(rec['spec'])}", flush=True)
    result = {"kind": kind, "chunk": chunk, "seed": seed, "bodies": CHUNK, "commit": commit, "code": code,
              "machine": platform.node(), "cpu_s": time.process_time() - start,
              "load": [load0, os.getloadavg()[0]], "utc": [t0, time.time()], "counts": dict(counts), "worst": worst,
              "refusal_reasons": dict(reasons), "logged": logged}
    path = chunk_path(Path(results), seed, kind, chunk)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(result, indent=1))
    tmp.replace(path)
    return kind, chunk, result


BEGIN, END = "<!-- check_bodies.py writes from here -->", "<!-- to here -->"


def write_table(results: Path, seed: int, count: int, out: Path, jobs: int, wall: float) -> str:
    chunks = [json.loads(p.read_text()) for p in sorted((results / f"seed{seed}").glob("*.json"))]
    chunks = [c for c in chunks if c["chunk"] < math.ceil(count / CHUNK) and c["kind"] in KINDS]
    codes = {kind: code_hash(kind) for kind in KINDS}
    stale = sum(c.get("code") != codes[c["kind"]] for c in chunks)
    chunks = [c for c in chunks if c.get("code") == codes[c["kind"]]]
    cols = ("ok", "FAILED", "refused", "BAD refusal")
    lines = ["| kind | bodies checked | ok | failed | refused (with a real reason) | bad refusals "
             "| worst surface-to-mesh / max_deviation | worst mesh-to-surface / max_deviation | CPU s |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    logged, reasons = [], {}
    for kind in KINDS:
        mine = [c for c in chunks if c["kind"] == kind]
        n = Counter()
        for c in mine:
            n.update(c["counts"])
        worst = {s: max([c["worst"][s] for c in mine], default=0.0) for s in ("surface", "mesh")}
        cpu = sum(c["cpu_s"] for c in mine)
        lines.append(f"| {kind} | {sum(n[k] for k in cols):,} of {count:,} | {n['ok']:,} | {n['FAILED']} | "
                     f"{n['refused']} | {n['BAD refusal']} | {worst['surface']:.4f} | {worst['mesh']:.4f} | {cpu:.0f} |")
        logged += [(kind, rec) for c in mine for rec in c["logged"]]
        r = Counter()
        for c in mine:
            r.update(c["refusal_reasons"])
        if r:
            reasons[kind] = r
    commits = Counter(c["commit"] for c in chunks)
    loads = [v for c in chunks for v in c["load"]]
    cpu = sum(c["cpu_s"] for c in chunks)
    spans = [c["utc"] for c in chunks if "utc" in c]
    when = (time.strftime("%Y-%m-%d %H:%M", time.gmtime(min(s[0] for s in spans))) + " to "
            + time.strftime("%H:%M UTC", time.gmtime(max(s[1] for s in spans)))) if spans else "unknown times"
    text = ["# Random bodies: the certificate checked outside the suite", "",
            "Written by `benchmarks/check_bodies.py` (its docstring says every check and why it is exact);",
            f"seed {seed}, {count:,} bodies a kind. Each body: random sizes, 0-3 random planes through a random",
            "point of the solid (sectors 5-180 degrees), a random tolerance (3e-2, 1e-2 or 3e-3). Checked:",
            "watertight, convex, Euler 2, outward, inscribed, max_deviation <= tolerance; the two-sided",
            "distance within max_deviation (true surface to mesh: the exact distance of dense points of the",
            "true surface; mesh to true surface: the exact distance of 25 points a triangle to the body's",
            "boundary); 0 <= true volume - volume <= true area x max_deviation; area <= true area <= area +",
            "Steiner's growth; every refusal names a real reason, and a \"nothing is left\" or \"sliver\" one is",
            "bad when a point of the body is found deep enough to prove a thicker body. The torus hull: the",
            "exact distance to its boundary in each point's meridian half-plane; its measures against Pappus",
            "(uncut) or torus_sections.py's quadrature (cut: an estimate, allowed its own reported error), and",
            "again at a quarter of the tolerance, where neither gap may grow.", "",
            f"Machine: {platform.machine()} {platform.node()}, Python {platform.python_version()}, "
            f"{os.cpu_count()} cores; load average {min(loads, default=0):.1f}-{max(loads, default=0):.1f} "
            f"while the chunks ran ({when}); {jobs} processes at the last run"
            + (f", {wall / 60:.0f} min wall" if wall else "") + f"; {cpu / 60:.0f} CPU-min in all. Code: "
            + ", ".join(f"`{k}` ({v} chunks)" for k, v in commits.items())
            + f"; geometry `{codes['cone']}` (quadric and polyhedron kinds), `{codes['torus_hull']}` (torus_hull)"
            + (f" ({stale} chunks saved by other geometry code left out)" if stale else "")
            + ".", ""] + lines
    text += ["", "Refusal reasons: " + ("; ".join(f"{k}: " + ", ".join(f"{r} x{v}" for r, v in c.items())
                                                   for k, c in reasons.items()) or "none") + ".", ""]
    text += ["### Every body that failed", ""]
    if not logged:
        text += ["None.", ""]
    for kind, rec in logged:
        text += [f"- **{kind} --index {rec['index']}** ({rec['status']}): " + "; ".join(rec["failed"]),
                 f"  `{json.dumps(rec['spec'])}`"]
    text += ["", "Rerun one alone: `PYTHONPATH=src python benchmarks/check_bodies.py --only KIND --index I`", ""]
    body = "\n".join(text)
    out = Path(out)
    page = out.read_text() if out.exists() else ""
    if BEGIN in page and END in page:  # the page's own words around the table stay
        head, rest = page.split(BEGIN, 1)
        page = head + BEGIN + "\n" + body.split("\n", 2)[2] + "\n" + END + rest.split(END, 1)[1]
    else:
        page = body
    tmp = out.with_suffix(".md.tmp")
    tmp.write_text(page)
    tmp.replace(out)
    return body


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=1000, help="bodies per kind (a multiple of 50)")
    parser.add_argument("--jobs", type=int, default=2, help="processes (each runs chunks of 50 bodies)")
    parser.add_argument("--seed", type=int, default=27, help="the run's seed (each body's: seed, kind, index)")
    parser.add_argument("--kinds", default=",".join(KINDS), help="comma-separated kinds to run")
    parser.add_argument("--only", choices=KINDS, help="check one body of this kind (with --index) and print it")
    parser.add_argument("--index", type=int, default=0)
    parser.add_argument("--selftest", action="store_true", help="check the exact distances (quadrics, torus hull), run nothing else")
    parser.add_argument("--table-only", action="store_true", help="write the table from the saved chunks, run none")
    parser.add_argument("--results", default=str(ROOT / "benchmarks" / "results" / "check_bodies"))
    parser.add_argument("--out", default=str(ROOT / "docs" / "bodies-check.md"))
    args = parser.parse_args()
    if args.selftest:
        rows = selftest()
        for kind, n, over, under, limit in rows:
            print(f"{kind}: {n} {'bodies' if 'box' in kind else 'points'}, "
                  f"{'outside the box by' if 'box' in kind else '|exact - closed form|'} <= {over:.3g}" if limit == 1e-12 else
                  f"{kind}: {n} points, exact - nearest sample <= {over:.3g}, nearest sample - exact <= {under:.3g} "
                  f"(allowed: the samples' spacing, {limit:.3g})")
        sys.exit(0 if all(over <= 1e-12 and under <= limit for _, _, over, under, limit in rows) else 1)
    if args.only:
        rec = check_one(args.only, args.index, args.seed)
        print(json.dumps(rec, indent=1))
        return
    results = Path(args.results)
    kinds = args.kinds.split(",")
    commit = git_commit()
    # Chunk by chunk across the kinds, so that a run stopped early has checked every kind alike.
    codes = {kind: code_hash(kind) for kind in kinds}
    todo = [(kind, i, args.seed, str(results), commit, codes[kind]) for i in range(math.ceil(args.count / CHUNK))
            for kind in kinds if not saved(results, args.seed, kind, i, codes[kind])]
    if args.table_only:
        todo = []
    print(f"{len(todo)} chunks to run ({args.count} a kind, those saved by this geometry code are skipped)", flush=True)
    wall = time.perf_counter()
    signal.signal(signal.SIGTERM, signal.default_int_handler)  # kill PID stops as Ctrl-C does
    try:
        if todo:
            with multiprocessing.get_context("spawn").Pool(args.jobs) as pool:
                for done, (kind, chunk, r) in enumerate(pool.imap_unordered(run_chunk, todo), 1):
                    print(f"{done}/{len(todo)} {kind} chunk {chunk}: {r['counts']} worst {r['worst']} "
                          f"{r['cpu_s']:.0f} CPU s", flush=True)
    except KeyboardInterrupt:  # the chunks in flight are lost, every saved one stays
        print("stopped: the saved chunks stay; the same command goes on from them", flush=True)
    wall = time.perf_counter() - wall
    print(write_table(results, args.seed, args.count, Path(args.out), args.jobs, wall if todo else 0.0))


if __name__ == "__main__":
    main()
