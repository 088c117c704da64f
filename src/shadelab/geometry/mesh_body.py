"""A mesh file as a body (body.kind = "mesh"): drawn as it is, with what can be checked of
it (watertight, convex, Euler characteristic, volume, area) and no deviation, since there
is no true surface to measure it against. trimesh reads the file (OBJ, PLY, STL, glTF)."""
from __future__ import annotations

import os

import numpy as np

from ..errors import SceneError, quote
from .mesh import Mesh

__all__ = ["MeshBody", "MESH_SUFFIXES"]

MESH_SUFFIXES = ("obj", "ply", "stl", "glb", "gltf", "off")
MAX_TRIANGLES = 4_000_000


class MeshBody:
    kind = "mesh"

    def __init__(self, path):
        if not path:
            raise SceneError('body.file: not given; body.kind = "mesh" needs the mesh file to draw '
                             f"({', '.join('.' + s for s in MESH_SUFFIXES)})")
        self.path = os.fspath(path)
        shown = quote(self.path)
        ext = os.path.splitext(self.path)[1].lower().lstrip(".")
        if ext not in MESH_SUFFIXES:
            raise SceneError(f"body.file = {shown}: must end in one of "
                             + ", ".join("." + s for s in MESH_SUFFIXES))
        if not os.path.isfile(self.path):
            raise SceneError(f"body.file = {shown}: no such file")
        import trimesh

        try:
            loaded = trimesh.load(self.path, force="mesh", process=False)
        except Exception as exc:  # trimesh raises many kinds for a broken file
            raise SceneError(f"body.file = {shown}: cannot be read as .{ext} ({type(exc).__name__})") from None
        faces = np.asarray(getattr(loaded, "faces", np.zeros((0, 3))))
        vertices = np.asarray(getattr(loaded, "vertices", np.zeros((0, 3))), dtype=float)
        if faces.ndim != 2 or len(faces) == 0 or len(vertices) < 3:
            raise SceneError(f"body.file = {shown}: holds no triangles")
        if len(faces) > MAX_TRIANGLES:
            raise SceneError(f"body.file = {shown}: {len(faces):,} triangles; at most {MAX_TRIANGLES:,}")
        if not np.all(np.isfinite(vertices)):
            raise SceneError(f"body.file = {shown}: holds coordinates that are not finite")
        extent = float(np.ptp(vertices, axis=0).max())
        if not extent > 0:
            raise SceneError(f"body.file = {shown}: all its vertices are one point")
        # Merged by position alone: a file's split normals or texture seams are not holes.
        # trimesh merges with an absolute tolerance (1e-8, rounded to int64), which overflows
        # past about 1e10: merged at unit size, then scaled back.
        merged = trimesh.Trimesh(vertices / extent, faces, process=True)
        self._trimesh = trimesh.Trimesh(np.asarray(merged.vertices) * extent, merged.faces, process=False)
        self.words = f"mesh {os.path.basename(self.path)}"

    def check_tolerance(self, tolerance) -> None:
        return None

    def tessellate(self, tolerance=None, segments=None) -> Mesh:
        m = self._trimesh
        pos = np.asarray(m.vertices, float)
        tri = np.asarray(m.faces, np.int64)
        # Split per triangle, with its face normal: a mesh file's own smoothing is unknown,
        # so each triangle is its own polygon and is lit flat by its plane.
        normals = np.array(m.face_normals, float)
        ok = np.isfinite(normals).all(axis=1) & (np.linalg.norm(normals, axis=1) > 0.5)
        normals[~ok] = (0.0, 0.0, 1.0)
        positions = pos[tri].reshape(-1, 3)
        render_normals = np.repeat(normals, 3, axis=0)
        count = len(tri)
        triangles = np.arange(3 * count, dtype=np.int64).reshape(-1, 3)
        return Mesh(positions=positions, normals=render_normals, triangles=triangles,
                    triangle_polygon=np.arange(count, dtype=np.int64),
                    polygon_indices=triangles.ravel().copy(), polygon_offsets=np.arange(count + 1) * 3,
                    vertex_ids=tri.ravel().copy(), angles=np.zeros(0), max_deviation=None, tolerance=None,
                    body=self)

    def volume(self):
        return None

    def area(self):
        return None

    def centre(self) -> np.ndarray:
        pos = np.asarray(self._trimesh.vertices, float)
        return 0.5 * (pos.min(axis=0) + pos.max(axis=0))

    def __repr__(self) -> str:
        return f"MeshBody({self.path!r})"
