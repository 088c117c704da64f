"""The polyhedron as drawn: render vertices, triangles, and the polygons they came from."""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

__all__ = ["Mesh"]


@dataclass(frozen=True, eq=False)
class Mesh:
    """A polyhedral mesh in model space.

    positions (N, 3) float64 and normals (N, 3) float64 (unit) per render vertex: the
    surface's normals, what mesh files carry; interpolation_normals (N, 3) float64: what
    per-pixel shading interpolates linearly and renormalises (on the cone's side, the top
    rim's normals are shortened so that the interpolation runs along the generatrices, see
    tessellate.py; the same as normals where nothing is weighted, and by default);
    triangles (T, 3) int64 counter-clockwise seen from outside; triangle_polygon (T,)
    the polygon each triangle belongs to; polygons in CSR form: polygon k is
    polygon_indices[polygon_offsets[k]:polygon_offsets[k + 1]]; vertex_ids (N,) maps
    render vertices to geometric vertices (copies of a rim point share an id);
    angles (n,) the rim parameters; max_deviation the certified bound (model units);
    normal_field: None, or a field the per-pixel pass evaluates at each pixel's point
    instead of interpolating normals, on the triangles it names (normal_field.TorusTube:
    the torus hull's tube, whose normal no interpolation follows)."""

    positions: np.ndarray
    normals: np.ndarray
    triangles: np.ndarray
    triangle_polygon: np.ndarray
    polygon_indices: np.ndarray
    polygon_offsets: np.ndarray
    vertex_ids: np.ndarray
    angles: np.ndarray
    max_deviation: float | None
    tolerance: float | None
    body: object = None
    interpolation_normals: np.ndarray | None = None
    normal_field: object = None

    def __post_init__(self):
        # C order, whatever made them: the pipeline's kernels are compiled per array layout,
        # and a mesh whose triangles came out in Fortran order (a random scene of the fuzz
        # test did) made its first frame compile the set-up and shading passes again, 16 s.
        shared = self.interpolation_normals is None or self.interpolation_normals is self.normals
        for name in ("positions", "normals", "triangles", "triangle_polygon"):
            object.__setattr__(self, name, np.ascontiguousarray(getattr(self, name)))
        object.__setattr__(self, "interpolation_normals",
                           self.normals if shared else np.ascontiguousarray(self.interpolation_normals))

    @property
    def segments(self) -> int:
        return len(self.angles)

    @property
    def polygons(self) -> list[np.ndarray]:
        return np.split(self.polygon_indices, self.polygon_offsets[1:-1])

    @cached_property
    def polygon_next(self) -> np.ndarray:
        """For each entry of polygon_indices, the position of the next vertex of its polygon
        (the last one closes back to the first): polygon_indices[polygon_next] follows."""
        off = self.polygon_offsets
        nxt = np.arange(len(self.polygon_indices)) + 1
        nxt[off[1:] - 1] = off[:-1]
        return nxt

    @cached_property
    def edges(self) -> tuple[np.ndarray, np.ndarray]:
        """Polygon edges, each once: ((E, 2) render vertex indices, (E, 2) the two polygons).

        Edges are matched by geometric vertex, so a rim edge (whose cap and side copies
        are different render vertices) is one edge between its two faces."""
        idx, off = self.polygon_indices, self.polygon_offsets
        counts = np.diff(off)
        poly_of = np.repeat(np.arange(len(counts)), counts)
        a, b = idx, idx[self.polygon_next]
        ga, gb = self.vertex_ids[a], self.vertex_ids[b]
        key = np.minimum(ga, gb) * (int(self.vertex_ids.max()) + 1) + np.maximum(ga, gb)
        order = np.argsort(key, kind="stable")
        key_sorted = key[order]
        first = np.concatenate([[True], key_sorted[1:] != key_sorted[:-1]])
        starts = order[first]
        group = np.cumsum(first) - 1
        faces = np.full((len(starts), 2), -1, dtype=np.int64)
        faces[:, 0] = poly_of[starts]
        second = ~first
        faces[group[second], 1] = poly_of[order[second]]
        return np.stack([a[starts], b[starts]], axis=1), faces

    def merged(self):
        """(V, 3) geometric vertex positions and (T, 3) triangles over them."""
        count = int(self.vertex_ids.max()) + 1
        pos = np.empty((count, 3))
        pos[self.vertex_ids] = self.positions
        return pos, self.vertex_ids[self.triangles]

    def to_trimesh(self, merge: bool = False):
        """A trimesh.Trimesh; split render vertices with their normals, or merged."""
        import trimesh

        if merge:
            pos, tri = self.merged()
            return trimesh.Trimesh(pos, tri, process=False)
        return trimesh.Trimesh(self.positions, self.triangles, vertex_normals=self.normals, process=False)

    def volume(self) -> float:
        # About the vertices' mean, not the origin (the same for a closed mesh): a small body
        # far from the origin lost six digits to cancellation (check_bodies' polyhedron 740,
        # a tetrahedron 2e-3 across at z = 1.8: 2.3e-6 relative).
        p = self.positions[self.triangles] - self.positions.mean(axis=0)
        return float(np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6.0)

    def area(self) -> float:
        p = self.positions[self.triangles]
        return float(0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1).sum())

    def statistics(self) -> dict:
        """The certificate: counts, accuracy, measures, and trimesh's checks."""
        import trimesh

        # trimesh's checks use absolute tolerances: look at the mesh scaled to about unit
        # size (by a power of two, so that no coordinate is rounded), which they are made for.
        pos, tri = self.merged()
        extent = float(np.abs(pos).max())
        unit = 2.0 ** -round(math.log2(extent)) if extent > 0 else 1.0
        merged = trimesh.Trimesh(pos * unit, tri, process=False)
        edges, _ = self.edges
        stats = {
            "segments": self.segments,
            "vertices": int(self.vertex_ids.max()) + 1,
            "render_vertices": len(self.positions),
            "edges": len(edges),
            "faces": len(self.polygon_offsets) - 1,
            "triangles": len(self.triangles),
            "tolerance": self.tolerance,
            "max_deviation": self.max_deviation,
            "volume": self.volume(),
            "area": self.area(),
            "watertight": bool(merged.is_watertight),
            "convex": bool(merged.is_convex),
            "euler_characteristic": int(merged.euler_number),
        }
        if self.body is not None and self.body.volume() is not None:
            stats["true_volume"] = float(self.body.volume())
            stats["true_area"] = float(self.body.area())
        return stats
