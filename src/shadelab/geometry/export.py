"""Writing the polyhedron to mesh files, atomically: which form each format gets.

A polyhedron's rim vertex belongs to a cap and to two side quads with different normals.
A format that stores one normal per vertex (PLY, glTF) can keep the rims sharp only by
splitting such vertices, which leaves the file open along the rims; OBJ indexes
normals separately and needs no split. ``MeshForm.closed`` writes one vertex per
polyhedron vertex and no normals instead (watertight; a glTF client then computes flat
normals, so it still looks sharp). ``MeshForm.polygons`` writes the polygons (two n-gon
caps, n side quads) instead of triangles, where the format has polygons (OBJ, PLY).

trimesh writes PLY triangles, STL and GLB; OBJ is written by hand (``obj_writer``) and
polygon PLY by plyfile (``ply_polygons``), since trimesh's exporters cannot express them.
OBJ, PLY and STL keep the body's own frame (+Z towards the apex); GLB is Y-up.
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import SceneError, quote
from ..files import write_atomic
from .gltf_export import PbrMaterial, glb_bytes
from .obj_writer import obj_text
from .ply_polygons import ply_polygons_bytes

__all__ = ["export_mesh", "MeshForm", "PbrMaterial", "MESH_FORMATS", "POLYGON_FORMATS"]

MESH_FORMATS = ("obj", "ply", "stl", "glb")
POLYGON_FORMATS = ("obj", "ply")


@dataclass(frozen=True)
class MeshForm:
    """How the polyhedron is written: ``closed`` (one vertex per polyhedron vertex, no
    normals) and ``polygons`` (caps and side quads rather than triangles)."""

    closed: bool = False
    polygons: bool = False


def _corner_blocks(mesh, polygons: bool) -> list[np.ndarray]:
    """The faces to write in render-vertex indices, as blocks of equal corner count."""
    if not polygons:
        return [mesh.triangles]
    offsets = mesh.polygon_offsets
    counts = np.diff(offsets)
    return [mesh.polygon_indices[offsets[:-1][counts == k][:, None] + np.arange(k)] for k in np.unique(counts)]


def _unique_rows(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distinct rows in order of first appearance, and each row's index among them."""
    _, first, inverse = np.unique(rows, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first)
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return rows[first[order]], rank[inverse.ravel()]


def _comment(mesh) -> str:
    return (f"shadelab: {mesh.body!r}\n{mesh.segments} segments, certified max deviation {mesh.max_deviation:.6g}\n"
            "model coordinates: base in z = 0, +Z towards the apex")


def _obj(mesh, form: MeshForm, material) -> bytes:
    positions, _ = mesh.merged()
    blocks = _corner_blocks(mesh, form.polygons)
    if form.closed:
        faces, normals = [(mesh.vertex_ids[b], None) for b in blocks], None
    else:
        normals, normal_of = _unique_rows(mesh.normals)
        faces = [(mesh.vertex_ids[b], normal_of[b]) for b in blocks]
    return obj_text(positions, faces, normals, _comment(mesh)).encode("ascii")


def _ply(mesh, form: MeshForm, material) -> bytes:
    if not form.polygons:
        return mesh.to_trimesh(merge=form.closed).export(file_type="ply")
    blocks = _corner_blocks(mesh, True)
    if form.closed:
        positions, _ = mesh.merged()
        return ply_polygons_bytes(positions, [mesh.vertex_ids[b] for b in blocks], None, _comment(mesh))
    return ply_polygons_bytes(mesh.positions, blocks, mesh.normals, _comment(mesh))


def _stl(mesh, form: MeshForm, material) -> bytes:
    # STL has no shared vertices or vertex normals: every reader merges corners by position.
    return mesh.to_trimesh(merge=True).export(file_type="stl")


def _glb(mesh, form: MeshForm, material) -> bytes:
    name = getattr(mesh.body, "kind", "polyhedron")
    if form.closed:
        positions, triangles = mesh.merged()
        return glb_bytes(positions, triangles, None, name, material)
    return glb_bytes(mesh.positions, mesh.triangles, mesh.normals, name, material)


_WRITERS = {"obj": _obj, "ply": _ply, "stl": _stl, "glb": _glb}


def export_mesh(mesh, path: str | os.PathLike, form: MeshForm = MeshForm(),
                material: PbrMaterial | None = None) -> None:
    """Write ``mesh`` in the ``form`` asked for; the format follows the extension (.obj,
    .ply, .stl, .glb). ``material`` goes into a .glb (the other formats carry none)."""
    p = Path(path)
    ext = p.suffix.lower().lstrip(".")
    if ext not in MESH_FORMATS:
        raise SceneError(f"output {quote(os.fsdecode(p))}: unknown extension {quote(p.suffix)}; allowed are "
                         + ", ".join("." + f for f in MESH_FORMATS))
    if form.polygons and ext not in POLYGON_FORMATS:
        raise SceneError(f"output {quote(os.fsdecode(p))}: .{ext} stores triangles only; polygons (--polygons) "
                         "can be written to " + " and ".join("." + f for f in POLYGON_FORMATS))
    data = _WRITERS[ext](mesh, form, material)
    write_atomic(p, data if isinstance(data, bytes) else data.encode("utf-8"))
