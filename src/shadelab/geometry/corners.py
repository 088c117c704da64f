"""Corners of a body cut by planes: the points where three of its planes meet and every
half-space (and the solid's own inside test) keeps them. One routine for the ruled and
polyhedral bodies (body space) and the doubly curved ones (sphere space)."""
from __future__ import annotations

from itertools import combinations

import numpy as np

__all__ = ["plane_corners"]


def plane_corners(planes: np.ndarray, tol: float, inside=None) -> np.ndarray:
    """(k, 3) points where three rows of ``planes`` ([A, B, C, D] with unit normals, each
    keeping A x + B y + C z + D <= 0) meet, kept by every plane within ``tol`` and by
    ``inside(x)`` when given. Triples of (nearly) parallel planes meet nowhere."""
    pts = []
    for i, j, k in combinations(range(len(planes)), 3):
        m = planes[[i, j, k], :3]
        if abs(np.linalg.det(m)) < 1e-12:
            continue
        x = np.linalg.solve(m, -planes[[i, j, k], 3])
        if np.all(planes[:, :3] @ x + planes[:, 3] <= tol) and (inside is None or inside(x)):
            pts.append(x)
    return np.array(pts).reshape(-1, 3)
