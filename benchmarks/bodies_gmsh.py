"""Triangle counts against gmsh's OpenCASCADE meshing at the same *measured* two-sided
distance to the true surface, for the doubly curved bodies: the sphere, an ellipsoid, the
paraboloid segment, the hyperboloid sheet and the torus hull (the presets' sizes).

gmsh (Mesh.MeshSizeFromCurvature = elements per 2 pi, swept) and shadelab (tessellation
tolerance, swept) each give (triangles, measured distance); the distance is measured the
same way for both, both ways:
* the true surface (60,000 points spread over it by area, plus 4,000 on each rim) to the
  mesh: the exact distance to the nearest triangle (check_bodies.surface_to_mesh);
* the mesh (5 random points a triangle, its centroid and edge midpoints) to the true
  surface: the exact nearest point on the body's boundary (the quadric's by bisection on
  the Lagrange multiplier, the planes' feet, the torus tube's circle in closed form).
Counts are then interpolated in log-log at equal measured distance.

gmsh's solids: the sphere (dilated to an ellipsoid); the paraboloid's and hyperboloid's
profiles (interpolating splines through 400 points of the exact curve, under 1e-9 from
it) and the torus hull's (two segments, two quarter circles and the axis) revolved about
z, then dilated to the elliptic section.

    PYTHONPATH=src python benchmarks/bodies_gmsh.py      (writes docs/bodies-gmsh.md)
    PYTHONPATH=src python benchmarks/bodies_gmsh.py torus   (only the bodies whose name has
                                                             "torus": printed, page left alone)

Each row is kept in benchmarks/bodies_gmsh_rows.json as soon as it is measured (keyed by
gmsh's version, or by a hash of the shadelab geometry source the body uses), so a run cut
short resumes; each gmsh mesh runs in a child process with GMSH_TIMEOUT_S; the run is
niced (os.nice(10)).
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "benchmarks"))

from check_bodies import surface_to_mesh  # noqa: E402
from shadelab.geometry.convex_body import ConvexBody  # noqa: E402
from shadelab.geometry.ellipsoid import Ellipsoid  # noqa: E402
from shadelab.geometry.projective import HyperboloidSheet, Paraboloid  # noqa: E402
from shadelab.geometry.torus_hull import TorusHull  # noqa: E402

# Wide enough that both series' measured distances cover 1e-2 .. 3e-4 on every body.
GMSH_SIZES = [8, 12, 20, 32, 50, 80, 130, 200]
TOLERANCES = [1e-1, 6e-2, 3e-2, 1e-2, 3e-3, 1e-3, 3e-4]
TARGETS = [1e-2, 3e-3, 1e-3, 3e-4]
GMSH_TIMEOUT_S = 600  # per gmsh mesh; a row past it is recorded as such, not waited for
MEASURE_VERSION = "measure-2"  # bump when measured_distance changes: the saved rows are redone
ROWS = ROOT / "benchmarks" / "bodies_gmsh_rows.json"
PAGE = ROOT / "docs" / "bodies-gmsh.md"
_RNG_SEED = 0


def _bisect(g, lo, hi, steps=200):
    """Root of g (decreasing in t) between lo and hi, per row."""
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        f = g(mid)
        lo, hi = np.where(f > 0, mid, lo), np.where(f > 0, hi, mid)
    return 0.5 * (lo + hi)


class EllipsoidCase:
    sources = ("ellipsoid.py",)
    why_more = ""
    def __init__(self, a, b, c):
        self.axes = np.array([a, b, c], float)
        self.name = "sphere r = 1" if a == b == c else f"ellipsoid {a:g} x {b:g} x {c:g}"

    def shadelab(self):
        return ConvexBody(Ellipsoid(*self.axes), [], "ellipsoid")

    def gmsh_solid(self, occ):
        tag = occ.addSphere(0, 0, 0, 1.0)
        occ.dilate([(3, tag)], 0, 0, 0, *self.axes)

    def surface(self, rng, n):
        u = rng.normal(size=(n, 3))
        return u / np.linalg.norm(u, axis=1, keepdims=True) * self.axes

    def distance_inside(self, x):
        a2 = self.axes ** 2
        inside = ((x / self.axes) ** 2).sum(axis=1) <= 1
        lo = np.where(inside, -a2.min() * (1 - 1e-15), 0.0)
        hi = np.where(inside, 0.0, np.abs(x).max() * self.axes.max() * 4 + 1)
        t = _bisect(lambda t: ((self.axes * x / (a2 + t[:, None])) ** 2).sum(axis=1) - 1.0, lo, hi)
        return np.linalg.norm(x - a2 * x / (a2 + t[:, None]), axis=1)


class _Revolved:
    """A solid of revolution about z from a profile (x(s), z(s)) from the axis at z0 out
    to the rim (X, h), then the top segment back to the axis; dilated by b / a in y."""

    sources = ("ellipsoid.py", "projective.py")
    why_more = ""

    def gmsh_solid(self, occ):
        s = np.linspace(0.0, 1.0, 400)
        px, pz = self.profile(s)
        pts = [occ.addPoint(float(x), 0.0, float(z)) for x, z in zip(px, pz)]
        top = occ.addPoint(0.0, 0.0, float(pz[-1]))
        curve = occ.addSpline(pts)
        loop = occ.addCurveLoop([curve, occ.addLine(pts[-1], top), occ.addLine(top, pts[0])])
        face = occ.addPlaneSurface([loop])
        out = occ.revolve([(2, face)], 0, 0, 0, 0, 0, 1, 2 * math.pi)
        vol = [d for d in out if d[0] == 3]
        occ.dilate(vol, 0, 0, 0, 1.0, self.b / self.a, 1.0)

    def surface(self, rng, n):
        u, theta = rng.uniform(size=n), rng.uniform(0, 2 * math.pi, n)
        s = self.radial(u)
        x, z = self.profile(s)
        pts = [np.stack([x * np.cos(theta), self.b / self.a * x * np.sin(theta), z], axis=1)]
        theta = np.linspace(0, 2 * math.pi, 4000, endpoint=False)
        x, z = self.profile(np.ones(1))
        pts.append(np.stack([x * np.cos(theta), self.b / self.a * x * np.sin(theta), np.full_like(theta, z[0])], axis=1))
        return np.concatenate(pts)

    def distance_inside(self, x):
        t = _bisect(lambda t: self.level(self.foot(x, t)), np.full(len(x), self.t_min()), np.zeros(len(x)))
        curved = np.linalg.norm(x - self.foot(x, t), axis=1)
        return np.minimum(curved, np.abs(self.h - x[:, 2]))


class ParaboloidCase(_Revolved):
    """z >= (x/a)^2 + (y/b)^2 up to z = h."""

    def __init__(self, a, b, h):
        self.a, self.b, self.h = a, b, h
        self.name = f"paraboloid segment a = {a:g}, b = {b:g}, height {h:g}"

    def shadelab(self):
        return ConvexBody(Paraboloid(self.a, self.b), [(0, 0, 1, -self.h)], "paraboloid")

    def profile(self, s):
        x = self.a * math.sqrt(self.h) * s
        return x, (x / self.a) ** 2

    def radial(self, u):
        return np.sqrt(u)  # uniform over the projected disc

    def foot(self, x, t):  # nearest point condition x - y = t grad F(y), F = (x/a)^2 + (y/b)^2 - z
        return np.stack([x[:, 0] / (1 + 2 * t / self.a ** 2), x[:, 1] / (1 + 2 * t / self.b ** 2), x[:, 2] + t], axis=1)

    def level(self, y):
        return (y[:, 0] / self.a) ** 2 + (y[:, 1] / self.b) ** 2 - y[:, 2]

    def t_min(self):
        return -0.5 * min(self.a, self.b) ** 2 * (1 - 1e-15)


class HyperboloidCase(_Revolved):
    """(z/c)^2 - (x/a)^2 - (y/b)^2 >= 1, z > 0, up to z = h."""

    def __init__(self, a, b, c, h):
        self.a, self.b, self.c, self.h = a, b, c, h
        self.name = f"hyperboloid sheet a = {a:g}, b = {b:g}, vertex {c:g}, height {h:g}"

    def shadelab(self):
        return ConvexBody(HyperboloidSheet(self.a, self.b, self.c), [(0, 0, 1, -self.h)], "hyperboloid")

    def profile(self, s):
        top = math.sqrt((self.h / self.c) ** 2 - 1)
        return self.a * top * s, self.c * np.sqrt(1 + (top * s) ** 2)

    def radial(self, u):
        return np.sqrt(u)

    def foot(self, x, t):  # F = (x/a)^2 + (y/b)^2 - (z/c)^2 + 1
        return np.stack([x[:, 0] / (1 + t / self.a ** 2), x[:, 1] / (1 + t / self.b ** 2),
                         x[:, 2] / (1 - t / self.c ** 2)], axis=1)

    def level(self, y):
        return (y[:, 0] / self.a) ** 2 + (y[:, 1] / self.b) ** 2 - (y[:, 2] / self.c) ** 2 + 1

    def t_min(self):
        return -min(self.a, self.b) ** 2 * (1 - 1e-15)


class TorusHullCase:
    sources = ("torus_hull.py", "torus_sections.py", "polyhedron_clip.py")
    why_more = ""
    def __init__(self, R, r):
        self.R, self.r = R, r
        self.name = f"torus hull R = {R:g}, r = {r:g}"

    def shadelab(self):
        return TorusHull(self.R, self.r)

    def gmsh_solid(self, occ):
        R, r = self.R, self.r
        p = [occ.addPoint(0, 0, -r), occ.addPoint(R, 0, -r), occ.addPoint(R + r, 0, 0), occ.addPoint(R, 0, r),
             occ.addPoint(0, 0, r)]
        centre = occ.addPoint(R, 0, 0)
        curves = [occ.addLine(p[0], p[1]), occ.addCircleArc(p[1], centre, p[2]), occ.addCircleArc(p[2], centre, p[3]),
                  occ.addLine(p[3], p[4]), occ.addLine(p[4], p[0])]
        face = occ.addPlaneSurface([occ.addCurveLoop(curves)])
        occ.revolve([(2, face)], 0, 0, 0, 0, 0, 1, 2 * math.pi)

    def surface(self, rng, n):
        theta, phi = rng.uniform(0, 2 * math.pi, n), rng.uniform(-math.pi / 2, math.pi / 2, n)
        rho = self.R + self.r * np.cos(phi)
        pts = [np.stack([rho * np.cos(theta), rho * np.sin(theta), self.r * np.sin(phi)], axis=1)]
        theta = np.linspace(0, 2 * math.pi, 4000, endpoint=False)
        for z in (-self.r, self.r):
            pts.append(np.stack([self.R * np.cos(theta), self.R * np.sin(theta), np.full_like(theta, z)], axis=1))
        return np.concatenate(pts)

    def distance_inside(self, x):
        rho = np.hypot(x[:, 0], x[:, 1])
        tube = np.hypot(rho - self.R, x[:, 2])
        # Outside the axis' side the nearest boundary point is on the tube (r - tube) or a
        # disc; inside it (rho < R) the curved part's nearest point is the rim circle.
        curved = np.where(rho >= self.R, self.r - tube,
                          np.minimum(np.hypot(rho - self.R, x[:, 2] - self.r), np.hypot(rho - self.R, x[:, 2] + self.r)))
        discs = np.where(rho <= self.R, self.r - np.abs(x[:, 2]), np.inf)
        return np.minimum(curved, discs)


def _largest_surface_to_mesh(points, corners):
    """max over the points of their exact distance to the triangles, computing the exact
    distance only where it can matter: each point's best of 8 near triangles is an upper
    bound; the exact distances of the 256 largest of those give a lower bound L of the
    maximum; only the points whose upper bound passes L are done exactly."""
    upper = surface_to_mesh(points, corners, bound=np.inf)
    top = np.argsort(upper)[-256:]
    low = float(surface_to_mesh(points[top], corners).max())
    return surface_to_mesh(points, corners, bound=low)


def measured_distance(case, pos, tri):
    rng = np.random.default_rng(_RNG_SEED)
    corners = pos[tri]
    d1 = _largest_surface_to_mesh(case.surface(rng, 60000), corners)
    w = rng.dirichlet([1, 1, 1], size=(len(tri), 5))
    pts = np.einsum("tsk,tkj->tsj", w, corners).reshape(-1, 3)
    mids = 0.5 * (corners + np.roll(corners, -1, axis=1))
    pts = np.concatenate([pts, corners.mean(axis=1), mids.reshape(-1, 3)])
    d2 = case.distance_inside(pts)
    return max(float(d1.max()), float(d2.max()))


def gmsh_mesh(case, n):
    """gmsh's surface mesh of ``case`` at ``n`` elements per 2 pi: (positions, triangles)."""
    import gmsh

    gmsh.initialize(["-v", "0"])
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        case.gmsh_solid(gmsh.model.occ)
        gmsh.model.occ.synchronize()
        gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", n)
        gmsh.option.setNumber("Mesh.MeshSizeMax", 10.0)
        gmsh.option.setNumber("Mesh.MeshSizeMin", 0.0)
        gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
        gmsh.model.mesh.generate(2)
        tags, coords, _ = gmsh.model.mesh.getNodes()
        pos = coords.reshape(-1, 3)
        index = np.zeros(int(tags.max()) + 1, np.int64)
        index[tags.astype(np.int64)] = np.arange(len(tags))
        # Only the solid's boundary: a revolved profile leaves its own face inside as well.
        tri = []
        for dim, surf in gmsh.model.getBoundary(gmsh.model.getEntities(3), oriented=False):
            types, _, node_tags = gmsh.model.mesh.getElements(dim, abs(surf))
            tri += [index[nt.astype(np.int64)].reshape(-1, 3) for t, nt in zip(types, node_tags) if t == 2]
        return pos, np.concatenate(tri)
    finally:
        gmsh.finalize()


def _gmsh_row(case_index, n):
    """One gmsh row in a child process, so that a run past GMSH_TIMEOUT_S can be killed
    (gmsh's mesher cannot be interrupted from Python): None when it ran out of time."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "mesh.npz"
        try:
            subprocess.run([sys.executable, __file__, "--gmsh-child", str(case_index), str(n), str(out)],
                           check=True, timeout=GMSH_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            return None
        with np.load(out) as data:
            return data["pos"], data["tri"]


def _source_stamp(case):
    """What a case's shadelab rows depend on: the source of the geometry modules it uses
    and this script's measure."""
    h = hashlib.sha256(MEASURE_VERSION.encode())
    for name in ("convex_body.py", "corners.py", "deviation.py", "mesh.py", "tessellate.py") + case.sources:
        h.update(name.encode() + (ROOT / "src" / "shadelab" / "geometry" / name).read_bytes())
    return h.hexdigest()[:16]


class Rows:
    """The measured rows, saved after each one (write to a temporary name, rename), so
    that a rerun resumes where a run was cut off; keyed by what each row depends on."""

    def __init__(self, path):
        self.path = path
        self.data = json.loads(path.read_text()) if path.exists() else {}

        self.used = set()

    def prune(self):
        """Keep only the rows this run used (a full run: the others are of older sources)."""
        self.data = {k: v for k, v in self.data.items() if k in self.used}
        self._save()

    def _save(self):
        tmp = self.path.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(self.data, indent=1, sort_keys=True) + "\n")
        tmp.replace(self.path)

    def get(self, key, make):
        self.used.add(key)
        if key not in self.data:
            started = time.perf_counter()
            self.data[key] = make()
            print(f"  {key}: {self.data[key]} ({time.perf_counter() - started:.0f} s)", flush=True)
            self._save()
        return self.data[key]


def gmsh_series(rows, case_index, case):
    import gmsh

    out = []
    for n in GMSH_SIZES:
        def make(n=n):
            mesh = _gmsh_row(case_index, n)
            if mesh is None:
                return {"timeout": GMSH_TIMEOUT_S}
            return {"triangles": int(len(mesh[1])), "distance": measured_distance(case, *mesh)}
        row = rows.get(f"gmsh {gmsh.__version__} | {MEASURE_VERSION} | {case.name} | {n}", make)
        out.append((n, row))
    return out


def shadelab_series(rows, case):
    body = case.shadelab()
    stamp = _source_stamp(case)
    out = []
    for tol in TOLERANCES:
        def make(tol=tol):
            mesh = body.tessellate(tolerance=tol)
            pos, tri = mesh.merged()
            return {"triangles": int(len(tri)), "distance": measured_distance(case, pos, tri),
                    "bound": float(mesh.max_deviation)}
        out.append((tol, rows.get(f"shadelab {stamp} | {case.name} | {tol:g}", make)))
    return out


def count_at(series, distance):
    """Triangles at ``distance`` by log-log interpolation of the rows' (distance, triangles);
    None outside the series' measured range (no extrapolation)."""
    pts = sorted((r["distance"], r["triangles"]) for _, r in series if "distance" in r)
    if len(pts) < 2:
        return None
    ds = np.log([p[0] for p in pts])
    if not ds[0] <= math.log(distance) <= ds[-1]:
        return None
    ns = np.log([p[1] for p in pts])
    return float(np.exp(np.interp(math.log(distance), ds, ns)))


CASES = [ParaboloidCase(0.8, 0.6, 1.5), HyperboloidCase(0.5, 0.5, 0.8, 2.0), TorusHullCase(1.0, 0.35),
         EllipsoidCase(1.0, 1.0, 1.0), EllipsoidCase(1.0, 0.6, 0.8)]


def _machine():
    cpu = next((line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                if line.startswith("model name")), platform.processor() or "unknown CPU") \
        if Path("/proc/cpuinfo").exists() else platform.processor()
    import gmsh

    return (f"{cpu}, {os.cpu_count()} cores, {platform.machine()}, Python {platform.python_version()}, "
            f"gmsh {gmsh.__version__}")


def verdict(case, ratios):
    """One sentence from the comparison rows: no more triangles than gmsh, or where not."""
    if not ratios:
        return (f"**{case.name}**: the two series' measured distances do not overlap at "
                f"{', '.join(f'{t:g}' for t in TARGETS)}: no comparison.")
    worse = [(t, r) for t, r in ratios if r > 1.0]
    span = f"{min(r for _, r in ratios):.2f}–{max(r for _, r in ratios):.2f}" if len(ratios) > 1 else f"{ratios[0][1]:.2f}"
    at = ", ".join(f"{t:g}" for t, _ in ratios)
    if not worse:
        return (f"**{case.name}**: shadelab uses no more triangles than gmsh at equal measured distance "
                f"({span} of gmsh's count at {at}).")
    return (f"**{case.name}**: shadelab uses MORE triangles than gmsh at "
            f"{', '.join(f'{t:g} ({r:.2f}×)' for t, r in worse)}. {case.why_more}")


def main():
    args = sys.argv[1:]
    if args[:1] == ["--gmsh-child"]:
        pos, tri = gmsh_mesh(CASES[int(args[1])], int(args[2]))
        np.savez(args[3], pos=pos, tri=tri)
        return
    os.nice(10)  # a benchmark of counts, not of time: leave the machine to the others
    only = args
    rows = Rows(ROWS)
    lines = ["# Triangle counts against gmsh (OpenCASCADE, MeshSizeFromCurvature)", "",
             "Written by `benchmarks/bodies_gmsh.py` (`PYTHONPATH=src python benchmarks/bodies_gmsh.py`;",
             "it keeps each measured row in `benchmarks/bodies_gmsh_rows.json`, keyed by gmsh's version and",
             "shadelab's geometry source, so a rerun only measures what changed; delete it to measure all",
             "again, about 25 minutes on a loaded 2-core VM). Issue #27 asks: on the",
             "doubly curved bodies, no more triangles than gmsh's OpenCASCADE meshing at the same measured",
             "two-sided distance to the true surface.", "",
             "Both meshes are measured the same way, both ways: 60,000 points of the true surface (spread",
             "by area, plus 4,000 on each rim) to the mesh, exactly (nearest triangle); 5 random points a",
             "triangle, its centroid and edge midpoints to the exact nearest point of the true surface.",
             "gmsh sweeps `Mesh.MeshSizeFromCurvature` (elements per 2π; `MeshSizeMax` 10, no extension",
             "from the boundary), shadelab its tessellation tolerance; the counts are interpolated in",
             "log-log at equal measured distance, never extrapolated. gmsh's solids: its sphere dilated;",
             "the paraboloid's and hyperboloid's exact profiles (interpolating splines through 400 of",
             "their points, under 1e-9 from the curve) and the torus hull's revolved about z and dilated.",
             f"Each gmsh mesh has {GMSH_TIMEOUT_S} s; one past it is listed as such.", "",
             f"Machine: {_machine()}. One measurement a row (the rows file may hold rows of several runs:",
             "triangle counts and measured distances do not depend on the machine or its load, and no time",
             "is reported).", "",
             "The certified bound (`max_deviation`, last columns) is what a tolerance buys: shadelab",
             "tessellates until the bound reaches the tolerance, so the closer the bound is to the measured",
             "distance, the fewer triangles a tolerance costs. The paraboloid's and hyperboloid's bound is",
             "the normal-cone bound of `geometry/projective.py` (docs/bodies.md): measured / bound PROJECTIVE",
             "here; their earlier cap bound gave 0.14–0.27, and at tolerance 1e-2 1,058 and 856 triangles",
             "where now 448 and 300 (the earlier short run). At equal *measured* distance the counts were",
             "already below gmsh's: the point lattice did not change, only how much of it a tolerance needs.",
             "", "## Verdict", "", "VERDICTS", ""]
    verdicts, projective = [], []
    for index, case in enumerate(CASES):
        if only and not any(o in case.name for o in only):
            continue
        print(case.name, flush=True)
        g = gmsh_series(rows, index, case)
        s = shadelab_series(rows, case)
        lines += [f"## {case.name}", "", "| series | setting | triangles | measured distance | certified bound | measured / bound |",
                  "|---|---|---:|---:|---:|---:|"]
        for n, r in g:
            if "timeout" in r:
                lines.append(f"| gmsh | {n} per 2π | over {r['timeout']} s | — | — | — |")
            else:
                lines.append(f"| gmsh | {n} per 2π | {r['triangles']:,} | {r['distance']:.3g} | — | — |")
        if isinstance(case, _Revolved):
            projective += [r["distance"] / r["bound"] for _, r in s]
        for tol, r in s:
            lines.append(f"| shadelab | tolerance {tol:g} | {r['triangles']:,} | {r['distance']:.3g} | "
                         f"{r['bound']:.3g} | {r['distance'] / r['bound']:.2f} |")
        lines += ["", "| measured distance | gmsh triangles | shadelab triangles | shadelab / gmsh |",
                  "|---:|---:|---:|---:|"]
        ratios = []
        for target in TARGETS:
            ng, ns = count_at(g, target), count_at(s, target)
            if ng is None or ns is None:
                lines.append(f"| {target:g} | {'—' if ng is None else f'{ng:,.0f}'} | "
                             f"{'—' if ns is None else f'{ns:,.0f}'} | (outside a series' range) |")
                continue
            ratios.append((target, ns / ng))
            lines.append(f"| {target:g} | {ng:,.0f} | {ns:,.0f} | {ns / ng:.2f} |")
        lines.append("")
        verdicts.append(verdict(case, ratios))
    if only:  # a partial run leaves the page alone
        print("\n".join(lines).replace("VERDICTS", "\n\n".join(verdicts)))
        return
    rows.prune()
    text = "\n".join(lines).replace("VERDICTS", "\n\n".join(verdicts))
    text = text.replace("PROJECTIVE", f"{min(projective):.2f}–{max(projective):.2f}")
    tmp = PAGE.with_suffix(".md.tmp")
    tmp.write_text(text)
    tmp.replace(PAGE)
    print(text)


if __name__ == "__main__":
    main()
