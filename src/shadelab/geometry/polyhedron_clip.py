"""A convex polyhedron (vertices, polygon faces with a tag each) cut by half-spaces, exactly
in topology: every new vertex is the crossing of one old edge with the plane, made once per
edge (a dict keyed by the edge), so the faces on both sides of an edge share it and the
result stays watertight without merging points by distance.

Each cut keeps n . x + d <= 0. A vertex within ``eps`` of the plane counts as on it (kept,
and a corner of the new face there). The new face on the plane is the convex polygon of the
vertices lying on it, in angular order about their mean (all of them are corners of that
face: the polyhedron is convex).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Polyhedron", "clip"]


@dataclass
class Polyhedron:
    """``points`` (N, 3); ``faces`` lists of indices into points, counter-clockwise seen
    from outside; ``tags`` one per face (whatever the caller names its surfaces by)."""

    points: np.ndarray
    faces: list
    tags: list
    # (the faces' indices end to end, each face's start in it, its length): made once, or
    # given by a maker that has them as arrays already (a grid of 1e6 faces).
    flat: tuple | None = field(default=None, repr=False, compare=False)

    def flattened(self) -> tuple:
        if self.flat is None:
            self.flat = _flat(self.faces)
        return self.flat

    def compact(self) -> "Polyhedron":
        """Drops the points no face uses."""
        if not self.faces:
            return Polyhedron(np.zeros((0, 3)), [], [])
        flat, starts, _ = self.flattened()
        used = np.unique(flat)
        new = np.full(len(self.points), -1)
        new[used] = np.arange(len(used))
        return Polyhedron(self.points[used], np.split(new[flat], starts[1:]), list(self.tags))


def _ordered_on_plane(points, ids, normal):
    """``ids`` (points on a plane of unit ``normal``) in counter-clockwise order about
    ``normal``, duplicates by position removed."""
    x = points[ids]
    c = x.mean(axis=0)
    u = np.cross(normal, [1.0, 0.0, 0.0] if abs(normal[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    ang = np.arctan2((x - c) @ v, (x - c) @ u)
    return [ids[k] for k in np.argsort(ang, kind="stable")]


def _area_vector(points, face):
    p = points[np.asarray(face)]
    q = p[np.r_[1:len(p), 0]]  # (the cross products written out: np.cross costs more on a few rows)
    return 0.5 * np.array([(p[:, 1] * q[:, 2] - p[:, 2] * q[:, 1]).sum(), (p[:, 2] * q[:, 0] - p[:, 0] * q[:, 2]).sum(),
                           (p[:, 0] * q[:, 1] - p[:, 1] * q[:, 0]).sum()])


def _flat(faces):
    """(the faces' indices end to end, each face's start in it, its length)."""
    sizes = np.fromiter(map(len, faces), np.int64, len(faces))
    starts = np.zeros(len(faces), np.int64)
    np.cumsum(sizes[:-1], out=starts[1:])
    return np.concatenate(faces).astype(np.int64), starts, sizes


def clip(poly: Polyhedron, plane, tag, eps: float) -> Polyhedron:
    """``poly`` cut by the half-space plane[:3] . x + plane[3] <= 0 (plane[:3] a unit
    normal); the new face gets ``tag``. Faces left with no area are dropped; an empty
    result has no faces.

    Which faces the plane leaves whole, removes or cuts is decided for all faces at once
    (a fine grid has 1e5 faces and a cut crosses few of them); only the cut ones are
    walked edge by edge."""
    n, d = np.asarray(plane[:3], float), float(plane[3])
    f = poly.points @ n + d
    outside = f > eps
    on = np.abs(f) <= eps
    if not outside.any():
        return poly
    flat, starts, sizes = poly.flattened()
    n_out = np.add.reduceat(outside[flat].astype(np.int64), starts)
    n_on = np.add.reduceat(on[flat].astype(np.int64), starts)
    whole, gone = n_out == 0, n_out == sizes
    points = []  # the new crossings, numbered after poly's points
    base = len(poly.points)
    crossings: dict = {}

    def crossing(a, b):
        key = (a, b) if a < b else (b, a)
        if key not in crossings:
            p, q = poly.points[key[0]], poly.points[key[1]]
            fp, fq = f[key[0]], f[key[1]]
            points.append(p + (fp / (fp - fq)) * (q - p))
            crossings[key] = base + len(points) - 1
        return crossings[key]

    faces, tags = [], []
    on_plane = set(np.nonzero(on)[0].tolist())
    # A face kept whole and lying in the plane already is the cap.
    coplanar_face = bool(np.any(whole & (n_on == sizes)))
    for k in np.flatnonzero(~gone).tolist():
        face, tag_ = poly.faces[k], poly.tags[k]
        if whole[k]:  # most faces, away from the cut
            faces.append(face)
            tags.append(tag_)
            continue
        out = []
        m = len(face)
        for i in range(m):
            a, b = int(face[i]), int(face[(i + 1) % m])
            if not outside[a]:
                out.append(a)
            if (outside[a] and not outside[b] and not on[b]) or (not outside[a] and not on[a] and outside[b]):
                c = crossing(a, b)
                out.append(c)
                on_plane.add(c)
        if len(out) >= 3:
            ring = np.array([poly.points[v] if v < base else points[v - base] for v in out])
            if np.linalg.norm(_area_vector(ring, np.arange(len(out)))) > eps * eps:
                faces.append(out)
                tags.append(tag_)
                if all(v in on_plane for v in out):
                    coplanar_face = True
    pts = np.concatenate([poly.points, np.array(points).reshape(-1, 3)])
    if not faces:
        return Polyhedron(np.zeros((0, 3)), [], [])
    used = np.zeros(len(pts), bool)
    flat_kept = _flat(faces)
    used[flat_kept[0]] = True
    cap = [v for v in sorted(on_plane) if used[v]]
    if len(cap) >= 3 and not coplanar_face:
        cap = _ordered_on_plane(pts, cap, n)
        if np.linalg.norm(_area_vector(pts, cap)) > eps * eps:
            faces.append(cap)
            tags.append(tag)
            flat_kept = None
    return Polyhedron(pts, faces, tags, flat_kept).compact()
