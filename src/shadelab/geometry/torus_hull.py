"""The convex hull of a torus (major radius R, tube radius r, axis z): two discs of radius
R at z = +-r and the outer half of the torus, a tube of circles. Its own case: a surface of
revolution tessellated on a grid of meridians (angle theta about the axis) and tube angles
phi in [-pi/2, pi/2]; planes are not supported on it.

The polyhedron: vertices X(theta_i, phi_j) = ((R + r cos phi) cos theta, (...) sin theta,
r sin phi). Each grid cell is an isosceles trapezoid (planar: symmetric about its middle
meridian plane); the discs are the n-gons of the rims phi = +-pi/2.

The certificate, a proven bound with a stated margin: a point X(theta, phi) of a cell is
at most r (1 - cos(dphi / 2)) from the meridian chord at theta (the tube circle's sagitta),
and a point M of that chord is at most rho_M (1 - cos(dtheta / 2)) <= (R + r)(1 - cos(dtheta/2))
from the trapezoid (the trapezoid's section at M's height is the chord of M's parallel
circle); the sum bounds every point of the true surface, so (deviation.py) the two-sided
distance.

Exact measures (Pappus): volume 2 pi (r R^2 + pi r^2 R / 2 + 2 r^3 / 3), area
2 pi R^2 + 2 pi^2 r R + 4 pi r^2.
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import SceneError
from .mesh import Mesh
from .tessellate import MAX_SEGMENTS, balanced_triangulation

__all__ = ["TorusHull"]


class TorusHull:
    kind = "torus_hull"

    def __init__(self, major: float, minor: float):
        if not minor < major:
            raise SceneError(f"body.b = {minor!r}: the tube radius must be less than the major radius "
                             f"body.a = {major!r} (else the torus has no hole and is not this body)")
        self.R, self.r = float(major), float(minor)
        self.words = f"convex hull of the torus R = {major:g}, r = {minor:g}"
        self.size = 2 * (self.R + self.r)

    def bound(self, n_theta: int, n_phi: int) -> float:
        return (self.r * (1 - math.cos(math.pi / (2 * n_phi))) +
                (self.R + self.r) * (1 - math.cos(math.pi / n_theta)))

    def counts(self, tolerance: float) -> tuple[int, int]:
        """The grid with the fewest cells within ``tolerance``: each term's share chosen
        in proportion that minimises n_theta x n_phi (equal shares of the error)."""
        best = None
        for share in np.linspace(0.2, 0.8, 25):
            e1, e2 = share * tolerance, (1 - share) * tolerance
            n_phi = math.ceil(math.pi / (2 * math.acos(max(-1.0, 1 - e1 / self.r))))
            n_theta = max(3, math.ceil(math.pi / math.acos(max(-1.0, 1 - e2 / (self.R + self.r)))))
            if self.bound(n_theta, n_phi) <= tolerance and (best is None or n_theta * n_phi < best[0] * best[1]):
                best = (n_theta, n_phi)
        return best

    def check_tolerance(self, tolerance) -> None:
        n_theta, n_phi = self.counts(tolerance)
        if n_theta > MAX_SEGMENTS or n_theta * n_phi > 4 * MAX_SEGMENTS:
            raise SceneError(f"tessellation.tolerance = {tolerance!r}: would need {n_theta * n_phi:,} cells; "
                             f"at most {4 * MAX_SEGMENTS:,} are allowed (use a larger tolerance)")

    def tessellate(self, tolerance=None, segments=None) -> Mesh:
        if segments is not None:
            n_theta, n_phi = int(segments), max(2, int(segments) // 4)
        else:
            self.check_tolerance(tolerance)
            n_theta, n_phi = self.counts(tolerance)
        theta = 2 * math.pi * np.arange(n_theta) / n_theta
        phi = -0.5 * math.pi + math.pi * np.arange(n_phi + 1) / n_phi
        th, ph = np.meshgrid(theta, phi, indexing="ij")  # (n_theta, n_phi + 1)
        rho = self.R + self.r * np.cos(ph)
        grid = np.stack([rho * np.cos(th), rho * np.sin(th), self.r * np.sin(ph)], axis=-1)
        grid[:, 0, 2], grid[:, -1, 2] = -self.r, self.r  # the rims exactly in the disc planes
        normal = np.stack([np.cos(ph) * np.cos(th), np.cos(ph) * np.sin(th), np.sin(ph)], axis=-1)
        gid = np.arange(n_theta * (n_phi + 1)).reshape(n_theta, n_phi + 1)
        positions = [grid.reshape(-1, 3)]
        normals = [normal.reshape(-1, 3)]
        vertex_ids = [gid.ravel()]
        i = np.arange(n_theta)
        j = np.arange(n_phi)
        ii, jj = np.meshgrid(i, j, indexing="ij")
        i1 = (ii + 1) % n_theta
        # Counter-clockwise seen from outside: phi grows upwards, theta to the right.
        quads = np.stack([gid[ii, jj], gid[i1, jj], gid[i1, jj + 1], gid[ii, jj + 1]], axis=-1).reshape(-1, 4)
        polys = list(quads)
        count = len(positions[0])
        for row, nz in ((0, -1.0), (n_phi, 1.0)):
            ring = gid[:, row] if nz > 0 else gid[::-1, row]
            positions.append(grid.reshape(-1, 3)[ring])
            normals.append(np.broadcast_to([0.0, 0.0, nz], (n_theta, 3)))
            vertex_ids.append(ring)
            polys.append(count + np.arange(n_theta))
            count += n_theta
        tris, tri_poly = [], []
        for k, poly in enumerate(polys):
            corner = np.array([[0, 1, 2], [0, 2, 3]]) if len(poly) == 4 else balanced_triangulation(len(poly))
            tris.append(np.asarray(poly)[corner])
            tri_poly.append(np.full(len(corner), k))
        offsets = np.concatenate([[0], np.cumsum([len(p) for p in polys])])
        return Mesh(positions=np.concatenate(positions), normals=np.ascontiguousarray(np.concatenate(normals)),
                    triangles=np.concatenate(tris).astype(np.int64),
                    triangle_polygon=np.concatenate(tri_poly).astype(np.int64),
                    polygon_indices=np.concatenate(polys).astype(np.int64), polygon_offsets=offsets.astype(np.int64),
                    vertex_ids=np.concatenate(vertex_ids).astype(np.int64), angles=theta,
                    max_deviation=self.bound(n_theta, n_phi), tolerance=tolerance, body=self)

    def volume(self) -> float:
        R, r = self.R, self.r
        return 2 * math.pi * (r * R * R + math.pi * r * r * R / 2 + 2 * r ** 3 / 3)

    def area(self) -> float:
        R, r = self.R, self.r
        return 2 * math.pi * R * R + 2 * math.pi ** 2 * r * R + 4 * math.pi * r * r

    def centre(self) -> np.ndarray:
        return np.zeros(3)

    def __repr__(self) -> str:
        return f"TorusHull(R={self.R!r}, r={self.r!r})"
