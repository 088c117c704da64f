"""Random bodies of every kind, outside the test suite: each is built, tessellated at a
random tolerance and checked: watertight, convex, Euler characteristic 2, max_deviation
within the tolerance, the densely sampled two-sided distance within max_deviation, and the
polyhedron inscribed (0 <= true volume - volume <= true area x max_deviation). A refusal
must name a real reason.

The two-sided distance, both ways vectorised:
* true surface -> polyhedron: dense points of the true surface, their distance to the
  triangles with the 8 nearest centroids (a k-d tree), an upper bound; where that passes
  max_deviation, the exact distance over every triangle whose centroid is within (that
  bound) + (its own centroid radius) of the point.
* polyhedron -> true surface: 7 points a triangle (centroid, edge midpoints, three inner
  points); for each an upper bound of its distance to the true surface: the nearest of the
  quadric's points along the facet's normal and along the quadric's gradient (a quadratic
  in closed form), each plane's foot, kept only where in the body, and the nearest dense
  true-surface sample. An upper bound, so the check can only be stricter than the truth.

    PYTHONPATH=src python benchmarks/check_bodies.py [--count N] [--jobs 2] [--out docs/bodies-check.md]

Writes its one table to docs/bodies-check.md.
"""
from __future__ import annotations

import argparse
import math
import multiprocessing
import platform
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
import trimesh
from scipy.spatial import cKDTree

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from shadelab.errors import SceneError  # noqa: E402
from shadelab.geometry.convex_body import ConvexBody  # noqa: E402
from shadelab.geometry.ellipsoid import Ellipsoid  # noqa: E402
from shadelab.geometry.projective import HyperboloidSheet, Paraboloid  # noqa: E402
from shadelab.geometry.quadric import EllipticCone, EllipticCylinder  # noqa: E402

BASE = (0.0, 0.0, -1.0, 0.0)
REASONS = ("nothing is left", "sliver", "unbounded")


def _plane_through(rng, p):
    n = rng.normal(size=3)
    n /= np.linalg.norm(n)
    return (*n, -float(n @ p))


def random_body(kind: str, rng):
    a, b = rng.uniform(0.3, 2.0, size=2)
    h = rng.uniform(0.5, 3.0)
    cuts = int(rng.integers(0, 4))
    if kind in ("cone", "cone_sector"):
        q, planes = EllipticCone(a, b, h), [BASE]
    elif kind in ("cylinder", "cylinder_sector"):
        q, planes = EllipticCylinder(a, b), [BASE, (0.0, 0.0, 1.0, -h)]
    elif kind == "ellipsoid":
        q, planes = Ellipsoid(a, b, h / 2), []
    elif kind == "paraboloid":
        q, planes = Paraboloid(a, b), [(0.0, 0.0, 1.0, -h)]
    elif kind == "hyperboloid":
        c = rng.uniform(0.2, 0.8) * h
        q, planes = HyperboloidSheet(a, b, c), [(0.0, 0.0, 1.0, -h)]
    else:
        q = None
        us = np.sort(rng.uniform(0, 2 * math.pi, int(rng.integers(3, 9))))
        planes = [BASE, (0.0, 0.0, 1.0, -h)] + [(math.cos(u), math.sin(u), rng.uniform(-0.5, 0.5), -1.0) for u in us]
        planes += [(math.cos(u), math.sin(u), 0.0, -1.5) for u in (0.0, 2.1, 4.2)]
    if kind.endswith("sector"):
        half = math.radians(rng.uniform(5.0, 180.0)) / 2
        planes += [(-math.sin(half), math.cos(half), 0.0, 0.0), (-math.sin(half), -math.cos(half), 0.0, 0.0)]
    for _ in range(cuts):  # planes through a random point of the solid
        for _ in range(1000):
            p = rng.uniform([-a, -b, 0.0], [a, b, h])
            if kind == "ellipsoid":
                p[2] -= h / 2
            if q is None or q.inside(p, 0.0):
                break
        planes.append(_plane_through(rng, p))
    return ConvexBody(q, planes, kind)


def surface_samples(body, rng, directions=8000, per_piece=1200):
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


def mesh_to_surface(body, corners, normals, samples):
    """Upper bounds of the distance of 7 points a triangle to the true surface (module docstring)."""
    bary = np.array([[1, 1, 1], [1, 1, 0], [0, 1, 1], [1, 0, 1], [4, 1, 1], [1, 4, 1], [1, 1, 4]], float)
    bary /= bary.sum(axis=1, keepdims=True)
    x = np.einsum("pk,tkj->tpj", bary, corners).reshape(-1, 3)
    n_facet = np.repeat(normals, len(bary), axis=0)
    size = body.size
    planes = body.planes

    def in_body(y, slack=1e-9):
        ok = np.all(y @ planes[:, :3].T + planes[:, 3] <= slack * size, axis=1) if len(planes) else np.ones(len(y), bool)
        if q is not None and sheet is not None:
            ok &= sheet(y)
        return ok

    q = body.quadric
    best = np.full(len(x), np.inf)
    if len(samples):
        best = cKDTree(samples).query(x)[0]
    if q is not None:
        M, b, c, sheet = quadric_form(q)
        grad = x @ M + b
        grad /= np.maximum(np.linalg.norm(grad, axis=1, keepdims=True), 1e-300)
        for d in (n_facet, grad):
            A = np.einsum("ij,jk,ik->i", d, M, d)
            B = np.einsum("ij,jk,ik->i", d, M, x) + d @ b
            C = np.einsum("ij,jk,ik->i", x, M, x) + 2 * x @ b + c
            disc = np.sqrt(np.maximum(B * B - A * C, 0.0))
            with np.errstate(divide="ignore", invalid="ignore"):
                roots = np.stack([(-B + disc) / A, (-B - disc) / A, np.where(B != 0, -C / (2 * B), np.inf)], axis=1)
            roots = np.where(np.abs(A)[:, None] > 1e-14, roots, np.stack([roots[:, 2]] * 3, axis=1))
            roots = np.where(np.isfinite(roots) & (roots >= 0), roots, np.inf)
            for r in roots.T:
                y = x + np.where(np.isfinite(r), r, 0.0)[:, None] * d
                ok = np.isfinite(r) & in_body(y)
                best = np.where(ok, np.minimum(best, r), best)
    else:
        sheet = None
    for pl in planes:
        g = x @ pl[:3] + pl[3]
        y = x - g[:, None] * pl[:3]
        ok = in_body(y)
        if q is not None:
            M, b, c, _ = quadric_form(q)
            ok &= np.einsum("ij,jk,ik->i", y, M, y) + 2 * y @ b + c <= 1e-9
        best = np.where(ok, np.minimum(best, np.abs(g)), best)
    return best


def check(kind: str, count: int, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    out = Counter()
    worst = {"surface": 0.0, "mesh": 0.0}
    refusals = Counter()
    start = time.process_time()
    for _ in range(count):
        try:
            body = random_body(kind, rng)
        except SceneError as error:
            text = str(error)
            reason = next((r for r in REASONS if r in text), None)
            out["refused" if reason else "BAD refusal"] += 1
            refusals[reason or text] += 1
            continue
        tol = float(rng.choice([3e-2, 1e-2, 3e-3]))
        try:
            mesh = body.tessellate(tolerance=tol)
        except Exception as error:  # a crash is a failure to report, not the end of the run
            out["FAILED"] += 1
            refusals[f"CRASH at tolerance {tol}: {error!r}; planes {body.planes.tolist()}"] += 1
            continue
        stats = mesh.statistics()
        ok = stats["watertight"] and stats["convex"] and stats["euler_characteristic"] == 2 \
            and mesh.max_deviation <= tol
        pos, tri = mesh.merged()
        corners = pos[tri]
        normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
        normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-300)
        samples = surface_samples(body, rng)
        if mesh.max_deviation > 0:
            for side, dist in (("surface", surface_to_mesh(samples, corners, mesh.max_deviation)),
                               ("mesh", mesh_to_surface(body, corners, normals, samples))):
                ratio = float(dist.max() / mesh.max_deviation) if len(dist) else 0.0
                worst[side] = max(worst[side], ratio)
                ok = ok and ratio <= 1 + 1e-9
        gap = body.volume() - mesh.volume()
        rel = 1e-5 if getattr(body.quadric, "doubly_curved", False) and not getattr(body.quadric, "is_sphere", True) \
            else 1e-9
        ok = ok and -rel * body.volume() <= gap <= body.area() * mesh.max_deviation + rel * body.volume()
        out["ok" if ok else "FAILED"] += 1
    out["seconds"] = time.process_time() - start
    out["surface"] = worst["surface"]
    out["mesh"] = worst["mesh"]
    out["refusal reasons"] = dict(refusals)
    return out


KINDS = ["cone", "cone_sector", "cylinder", "cylinder_sector", "polyhedron", "ellipsoid", "paraboloid", "hyperboloid"]
CHUNK = 50


def _task(args):
    kind, chunk, n = args
    return kind, check(kind, n, seed=100_000 * (1 + KINDS.index(kind)) + chunk)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=1000, help="bodies per kind")
    parser.add_argument("--jobs", type=int, default=2, help="processes (each runs chunks of 50 bodies)")
    parser.add_argument("--out", default=str(Path(__file__).resolve().parents[1] / "docs" / "bodies-check.md"))
    args = parser.parse_args()
    tasks = [(kind, i, min(CHUNK, args.count - i * CHUNK)) for kind in KINDS
             for i in range(math.ceil(args.count / CHUNK))]
    totals = {kind: Counter() for kind in KINDS}
    worst = {kind: {"surface": 0.0, "mesh": 0.0} for kind in KINDS}
    reasons = {kind: Counter() for kind in KINDS}
    wall = time.perf_counter()
    with multiprocessing.get_context("spawn").Pool(args.jobs) as pool:
        for done, (kind, r) in enumerate(pool.imap_unordered(_task, tasks), 1):
            for key in ("ok", "FAILED", "refused", "BAD refusal", "seconds"):
                totals[kind][key] += r[key]
            for side in ("surface", "mesh"):
                worst[kind][side] = max(worst[kind][side], r[side])
            reasons[kind].update(r["refusal reasons"])
            print(f"{done}/{len(tasks)} {kind} {dict(r)}", flush=True)
    wall = time.perf_counter() - wall
    cpu = sum(t["seconds"] for t in totals.values())
    lines = ["# Random bodies: the certificate checked outside the suite", "",
             "Written by `benchmarks/check_bodies.py` (seeded). Each body: random sizes, 0-3 random",
             "planes through a random point of the solid (sectors 5-180 degrees), a random tolerance",
             "(3e-2, 1e-2 or 3e-3). Checked: watertight, convex, Euler 2, max_deviation <= tolerance, the",
             "polyhedron inscribed, and the two-sided distance within max_deviation: the true surface",
             "(rims and side at 1,200 generatrices a piece; 8,000 directions on a doubly curved one) to the",
             "polyhedron, exactly (every triangle that can be nearest); and 7 points a triangle of the",
             "polyhedron to the true surface, an upper bound (the quadric along the facet's normal and its",
             "gradient, the planes' feet, kept where in the body; the nearest true-surface sample).",
             "", f"Machine: {platform.machine()}, Python {platform.python_version()}; a 2-core VM shared with "
             f"seven other helpers' work; {args.jobs} processes, {wall / 60:.0f} min wall, {cpu / 60:.0f} CPU-min.",
             "", "| kind | bodies | ok | failed | refused (with a real reason) | bad refusals "
             "| worst surface-to-mesh / bound | worst mesh-to-surface / bound | CPU s |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for kind in KINDS:
        r = totals[kind]
        n = r["ok"] + r["FAILED"] + r["refused"] + r["BAD refusal"]
        lines.append(f"| {kind} | {n:,} | {r['ok']:,} | {r['FAILED']} | {r['refused']} | {r['BAD refusal']} | "
                     f"{worst[kind]['surface']:.3f} | {worst[kind]['mesh']:.3f} | {r['seconds']:.0f} |")
    seen = "; ".join(f"{kind}: " + ", ".join(f"{k} x{v}" for k, v in reasons[kind].items())
                     for kind in KINDS if reasons[kind])
    lines += ["", "Refusal reasons seen: " + (seen or "none"), ""]
    tmp = Path(args.out).with_suffix(".md.tmp")
    tmp.write_text("\n".join(lines))
    tmp.replace(args.out)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
