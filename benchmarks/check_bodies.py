"""Random bodies of every kind, outside the test suite: each is built, tessellated at a
random tolerance and checked: watertight, convex, Euler characteristic 2, max_deviation
within the tolerance, the true surface (densely sampled) within max_deviation of the
polyhedron (trimesh's closest points), and the polyhedron inscribed (0 <= true volume -
volume <= true area x max_deviation). A refusal must name a real reason.

    PYTHONPATH=src python benchmarks/check_bodies.py [--count N] [--doubly N] [--out docs/bodies-check.md]

Writes its one table to docs/bodies-check.md.
"""
from __future__ import annotations

import argparse
import math
import platform
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
import trimesh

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


def surface_samples(body, rng):
    if body.quadric is not None and getattr(body.quadric, "doubly_curved", False):
        u = rng.normal(size=(3000, 3))
        w = u / np.linalg.norm(u, axis=1, keepdims=True)
        sph = body._sphere
        if len(sph.planes):
            w = w[np.all(w @ sph.planes[:, :3].T + sph.planes[:, 3] <= 0, axis=1)]
        return sph.to_real(w)
    pts = []
    for pc in body.pieces:
        if pc.empty:
            continue
        t = np.linspace(pc.t0, pc.t1, 300)
        lo, hi = body.s_on(pc.lo, t)[0], body.s_on(pc.hi, t)[0]
        for f in (0.0, 1.0, 0.5):
            pts.append(body.quadric.points(t, lo + f * (hi - lo)))
    return np.concatenate(pts) if pts else np.zeros((0, 3))


def check(kind: str, count: int, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    out = Counter()
    worst_ratio = 0.0
    refusals = Counter()
    start = time.perf_counter()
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
        mesh = body.tessellate(tolerance=tol)
        stats = mesh.statistics()
        ok = stats["watertight"] and stats["convex"] and stats["euler_characteristic"] == 2 \
            and mesh.max_deviation <= tol
        pos, tri = mesh.merged()
        samples = surface_samples(body, rng)
        if len(samples):
            _, dist, _ = trimesh.proximity.closest_point(trimesh.Trimesh(pos, tri, process=False), samples)
            ratio = float(dist.max() / mesh.max_deviation) if mesh.max_deviation > 0 else 0.0
            worst_ratio = max(worst_ratio, ratio)
            ok = ok and ratio <= 1 + 1e-9
        gap = body.volume() - mesh.volume()
        rel = 1e-5 if getattr(body.quadric, "doubly_curved", False) and not getattr(body.quadric, "is_sphere", True) \
            else 1e-9
        ok = ok and -rel * body.volume() <= gap <= body.area() * mesh.max_deviation + rel * body.volume()
        out["ok" if ok else "FAILED"] += 1
    out["seconds"] = time.perf_counter() - start
    out["worst sampled distance / max_deviation"] = worst_ratio
    out["refusal reasons"] = dict(refusals)
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=1000, help="bodies per ruled / polyhedral kind")
    parser.add_argument("--doubly", type=int, default=1000, help="bodies per doubly curved kind")
    parser.add_argument("--out", default=str(Path(__file__).resolve().parents[1] / "docs" / "bodies-check.md"))
    args = parser.parse_args()
    kinds = [("cone", args.count), ("cone_sector", args.count), ("cylinder", args.count),
             ("cylinder_sector", args.count), ("polyhedron", args.count), ("ellipsoid", args.doubly),
             ("paraboloid", args.doubly), ("hyperboloid", args.doubly)]
    rows = []
    for i, (kind, n) in enumerate(kinds):
        r = check(kind, n, seed=1000 + i)
        rows.append((kind, n, r))
        print(kind, dict(r), flush=True)
    lines = ["# Random bodies: the certificate checked outside the suite", "",
             "Written by `benchmarks/check_bodies.py` (seeded). Each body: random sizes, 0-3 random",
             "planes through a random point of the solid (sectors 5-180 degrees), a random tolerance",
             "(3e-2, 1e-2 or 3e-3). Checked: watertight, convex, Euler 2, max_deviation <= tolerance, the",
             "true surface sampled (rims and side densely; 3,000 directions on a doubly curved one) within",
             "max_deviation of the polyhedron (trimesh's closest points), the polyhedron inscribed.",
             "", f"Machine: {platform.machine()}, {platform.python_version()}; a 2-core VM shared with other work.",
             "", "| kind | bodies | ok | failed | refused (with a real reason) | bad refusals | worst sampled distance / bound | seconds |",
             "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for kind, n, r in rows:
        lines.append(f"| {kind} | {n} | {r['ok']} | {r['FAILED']} | {r['refused']} | {r['BAD refusal']} | "
                     f"{r['worst sampled distance / max_deviation']:.3f} | {r['seconds']:.0f} |")
    lines += ["", "Refusal reasons seen: " + "; ".join(
        f"{kind}: " + ", ".join(f"{k} x{v}" for k, v in r["refusal reasons"].items())
        for kind, _, r in rows if r["refusal reasons"]) or "none", ""]
    tmp = Path(args.out).with_suffix(".md.tmp")
    tmp.write_text("\n".join(lines))
    tmp.replace(args.out)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
