"""geometry/polyhedron_clip.py against scipy's half-space intersection (qhull), an
independent construction of the same polyhedron: the torus hull's grid P_T clipped by
random planes must have the volume, the vertices and a closed surface of
P_T n H_1 n ... n H_m."""
from __future__ import annotations

import math

import numpy as np
import trimesh
from hypothesis import given, settings, strategies as st
from scipy.spatial import ConvexHull, HalfspaceIntersection

from shadelab.geometry.polyhedron_clip import Polyhedron, clip
from shadelab.geometry.torus_hull import TorusHull


def _closed_mesh(poly: Polyhedron) -> trimesh.Trimesh:
    tris = [(f[0], f[k], f[k + 1]) for f in poly.faces for k in range(1, len(f) - 1)]
    return trimesh.Trimesh(poly.points, np.array(tris), process=False)


@st.composite
def grids_and_planes(draw):
    R = draw(st.floats(0.5, 2.0))
    r = draw(st.floats(0.1, 0.9)) * R
    n_theta, n_phi = draw(st.integers(3, 40)), draw(st.integers(1, 12))
    planes = []
    for _ in range(draw(st.integers(1, 3))):
        p = np.array([draw(st.floats(-0.7, 0.7)) * (R + r), draw(st.floats(-0.7, 0.7)) * (R + r),
                      draw(st.floats(-0.9, 0.9)) * r])
        n = np.array([draw(st.floats(-1, 1)) for _ in range(3)])
        if np.linalg.norm(n) < 0.1:
            n = np.array([0.3, -0.2, 1.0])
        n /= np.linalg.norm(n)
        planes.append([*n, -float(n @ p)])
    return R, r, n_theta, n_phi, np.array(planes)


@settings(max_examples=25)
@given(grids_and_planes())
def test_a_clipped_grid_is_the_half_space_intersection(case):
    R, r, n_theta, n_phi, planes = case
    hull = TorusHull(R, r)
    grid = hull._grid(n_theta, n_phi)
    poly = grid
    for k, pl in enumerate(planes):
        poly = clip(poly, pl, k, 1e-12 * hull.size)
        if not poly.faces:
            break
    # qhull: the grid's own faces (the hull of its points) and the planes, about a point
    # inside all of them if there is one (a linear programme), else the result is empty.
    grid_hull = ConvexHull(grid.points)
    halfspaces = np.vstack([grid_hull.equations, planes])
    from scipy.optimize import linprog

    norm = np.linalg.norm(halfspaces[:, :3], axis=1)
    lp = linprog([0, 0, 0, -1], A_ub=np.c_[halfspaces[:, :3], norm], b_ub=-halfspaces[:, 3],
                 bounds=[(None, None)] * 3 + [(0, None)], method="highs")
    depth = lp.x[3] if lp.status == 0 else 0.0
    if depth < 1e-6 * hull.size:  # (nothing, or a sliver qhull cannot take)
        assert not poly.faces or _closed_mesh(poly).volume < 1e-4 * hull.size ** 3
        return
    exact = HalfspaceIntersection(halfspaces, lp.x[:3])
    want = ConvexHull(exact.intersections)
    assert poly.faces
    mesh = _closed_mesh(poly)
    assert mesh.is_watertight and mesh.is_winding_consistent
    assert mesh.volume > 0  # outward (counter-clockwise seen from outside)
    assert math.isclose(mesh.volume, want.volume, rel_tol=1e-9, abs_tol=1e-12 * hull.size ** 3)
    # Every vertex of the exact polyhedron is a vertex of the clip, and no clip vertex is
    # outside it.
    from scipy.spatial import cKDTree

    gap, _ = cKDTree(poly.points).query(exact.intersections[want.vertices])
    assert gap.max() <= 1e-9 * hull.size
    assert (poly.points @ halfspaces[:, :3].T + halfspaces[:, 3]).max() <= 1e-9 * hull.size


def test_a_plane_that_misses_leaves_the_polyhedron_and_one_beyond_removes_it():
    hull = TorusHull(1.0, 0.35)
    grid = hull._grid(24, 6)
    assert clip(grid, (1.0, 0.0, 0.0, -2.0), 0, 1e-12) is grid  # x <= 2 holds all of it
    assert clip(grid, (1.0, 0.0, 0.0, 2.0), 0, 1e-12).faces == []  # x <= -2: nothing
