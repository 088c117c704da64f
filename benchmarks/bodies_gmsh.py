"""Triangle counts against gmsh's OpenCASCADE meshing at the same *measured* two-sided
distance to the true surface, for doubly curved bodies.

gmsh (Mesh.MeshSizeFromCurvature = elements per 2 pi, swept) and shadelab (tessellation
tolerance, swept) each give (triangles, measured distance); the distance is measured the
same way for both: the true surface sampled (20,000 points) to the mesh by trimesh's
closest points, and the mesh (5 points per triangle) to the true surface by the exact
nearest point on the ellipsoid (bisection on the Lagrange multiplier). Counts are then
interpolated in log-log at equal measured distance.

Only the ellipsoid family is compared: OpenCASCADE has the sphere primitive (dilated to an
ellipsoid); a paraboloid, a hyperboloid sheet and the torus hull would need their own
B-rep construction in gmsh, not done here.

    PYTHONPATH=src python benchmarks/bodies_gmsh.py      (writes docs/bodies-gmsh.md)
"""
from __future__ import annotations

import math
import platform
import sys
from pathlib import Path

import numpy as np
import trimesh

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from shadelab.geometry.convex_body import ConvexBody  # noqa: E402
from shadelab.geometry.ellipsoid import Ellipsoid  # noqa: E402


def nearest_on_ellipsoid(axes, x):
    a2 = axes ** 2
    inside = ((x / axes) ** 2).sum(axis=1) <= 1
    lo = np.where(inside, -a2.min() * (1 - 1e-15), 0.0)
    hi = np.where(inside, 0.0, np.abs(x).max() * axes.max() * 4 + 1)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        f = ((axes * x / (a2 + mid[:, None])) ** 2).sum(axis=1) - 1.0
        lo, hi = np.where(f > 0, mid, lo), np.where(f > 0, hi, mid)
    t = 0.5 * (lo + hi)
    return a2 * x / (a2 + t[:, None])


def measured_distance(axes, pos, tri):
    rng = np.random.default_rng(0)
    u = rng.normal(size=(20000, 3))
    surf = u / np.linalg.norm(u, axis=1, keepdims=True) * axes
    _, d1, _ = trimesh.proximity.closest_point(trimesh.Trimesh(pos, tri, process=False), surf)
    w = rng.dirichlet([1, 1, 1], size=(len(tri), 5))
    pts = np.einsum("tsk,tkj->tsj", w, pos[tri]).reshape(-1, 3)
    pts = np.concatenate([pts, pos[tri].mean(axis=1)])
    d2 = np.linalg.norm(pts - nearest_on_ellipsoid(axes, pts), axis=1)
    return max(float(d1.max()), float(d2.max()))


def gmsh_series(axes, sizes):
    import gmsh

    out = []
    for n in sizes:
        gmsh.initialize(["-v", "0"])
        gmsh.option.setNumber("General.Terminal", 0)
        tag = gmsh.model.occ.addSphere(0, 0, 0, 1.0)
        gmsh.model.occ.dilate([(3, tag)], 0, 0, 0, *axes)
        gmsh.model.occ.synchronize()
        gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", n)
        gmsh.option.setNumber("Mesh.MeshSizeMax", 10.0)
        gmsh.option.setNumber("Mesh.MeshSizeMin", 0.0)
        gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
        gmsh.model.mesh.generate(2)
        tags, coords, _ = gmsh.model.mesh.getNodes()
        pos = coords.reshape(-1, 3)
        index = {int(t): i for i, t in enumerate(tags)}
        _, _, node_tags = gmsh.model.mesh.getElements(2)
        tri = np.array([index[int(t)] for t in node_tags[0]]).reshape(-1, 3)
        gmsh.finalize()
        out.append((len(tri), measured_distance(np.array(axes), pos, tri)))
    return out


def shadelab_series(axes, tolerances):
    body = ConvexBody(Ellipsoid(*axes), [], "ellipsoid")
    out = []
    for tol in tolerances:
        mesh = body.tessellate(tolerance=tol)
        pos, tri = mesh.merged()
        out.append((len(tri), measured_distance(np.array(axes), pos, tri), mesh.max_deviation))
    return out


def count_at(series, distance):
    """Triangles at ``distance`` by log-log interpolation of (distance, triangles)."""
    pts = sorted((d, n) for n, d, *_ in series)
    ds = np.log([p[0] for p in pts])
    ns = np.log([p[1] for p in pts])
    return float(np.exp(np.interp(math.log(distance), ds, ns)))


def main():
    cases = {"sphere r = 1": (1.0, 1.0, 1.0), "ellipsoid 1 x 0.6 x 0.8": (1.0, 0.6, 0.8)}
    lines = ["# Triangle counts against gmsh (OpenCASCADE, MeshSizeFromCurvature)", "",
             "Written by `benchmarks/bodies_gmsh.py`. Both meshes measured the same way (20,000 points of",
             "the true surface to the mesh, trimesh; 5 points a triangle plus centroids to the exact nearest",
             "surface point). Counts interpolated in log-log at equal measured two-sided distance.",
             f"Machine: {platform.machine()}, Python {platform.python_version()} (one run; counts do not",
             "depend on the machine).", ""]
    for name, axes in cases.items():
        g = gmsh_series(axes, [12, 20, 32, 50, 80, 130, 200])
        s = shadelab_series(axes, [3e-2, 1e-2, 3e-3, 1e-3, 3e-4])
        lines += [f"## {name}", "", "| series | setting | triangles | measured distance | certified bound |",
                  "|---|---|---:|---:|---:|"]
        for n, (tris, d) in zip([12, 20, 32, 50, 80, 130, 200], g):
            lines.append(f"| gmsh | {n} per 2π | {tris:,} | {d:.3g} | — |")
        for tol, (tris, d, bound) in zip([3e-2, 1e-2, 3e-3, 1e-3, 3e-4], s):
            lines.append(f"| shadelab | tolerance {tol:g} | {tris:,} | {d:.3g} | {bound:.3g} |")
        lines += ["", "| measured distance | gmsh triangles | shadelab triangles | shadelab / gmsh |", "|---:|---:|---:|---:|"]
        for target in (1e-2, 3e-3, 1e-3):
            try:
                ng, ns = count_at(g, target), count_at(s, target)
            except Exception:
                continue
            lines.append(f"| {target:g} | {ng:,.0f} | {ns:,.0f} | {ns / ng:.2f} |")
        lines.append("")
        print("\n".join(lines[-12:]), flush=True)
    lines += ["Not compared: the paraboloid segment, the hyperboloid sheet and the torus hull (no OpenCASCADE",
              "primitive for them was built here). Their certified bounds have a larger margin (the sampled",
              "distance is 0.1-0.25 of the bound: docs/bodies-check.md), so their counts are larger than needed.", ""]
    target = ROOT / "docs" / "bodies-gmsh.md"
    tmp = target.with_suffix(".md.tmp")
    tmp.write_text("\n".join(lines))
    tmp.replace(target)


if __name__ == "__main__":
    main()
