"""PLY with polygon faces (n-gon caps, side quads), through plyfile.

trimesh's PLY exporter writes triangles only; plyfile (a maintained PLY library) writes
any face size as a ``vertex_indices`` list. The file is ASCII: trimesh's binary PLY reader
takes every face of an element to have the first face's corner count (trimesh issue
#1911), so a binary file of quads and n-gons would not load there; MeshLab, Blender and
Open3D read either. Coordinates are doubles, printed so that they read back exactly.
"""
from __future__ import annotations

import io

import numpy as np
from plyfile import PlyData, PlyElement

__all__ = ["ply_polygons_bytes"]


def ply_polygons_bytes(positions: np.ndarray, faces: list[np.ndarray], normals: np.ndarray | None = None,
                       comment: str = "") -> bytes:
    """PLY of ``positions`` (V, 3), optional per-vertex ``normals`` (V, 3) and ``faces``:
    blocks of equal corner count, (F, k) 0-based indices, counter-clockwise outside."""
    fields = [("x", "<f8"), ("y", "<f8"), ("z", "<f8")]
    if normals is not None:
        fields += [("nx", "<f8"), ("ny", "<f8"), ("nz", "<f8")]
    vertex = np.empty(len(positions), dtype=fields)
    for axis, name in enumerate("xyz"):
        vertex[name] = positions[:, axis]
        if normals is not None:
            vertex["n" + name] = normals[:, axis]
    count = sum(len(block) for block in faces)
    face = np.empty(count, dtype=[("vertex_indices", "O")])
    # fromiter keeps each row one object; a plain assignment would broadcast equal-length rows
    face["vertex_indices"] = np.fromiter((row for block in faces for row in block.astype("<i4")),
                                         dtype=object, count=count)
    # The corner count is a uchar where every face allows it (what most readers expect),
    # else a uint32: a cap of a fine tessellation has up to a million corners.
    widest = max((block.shape[1] for block in faces), default=3)
    elements = [PlyElement.describe(vertex, "vertex"),
                PlyElement.describe(face, "face", len_types={"vertex_indices": "u1" if widest < 256 else "u4"},
                                    val_types={"vertex_indices": "i4"})]
    out = io.BytesIO()
    PlyData(elements, text=True, comments=comment.splitlines()).write(out)
    return out.getvalue()
