"""Writing the polyhedron to mesh files through trimesh's exporters, atomically."""
from __future__ import annotations

import os
from pathlib import Path

from ..errors import SceneError, quote
from ..files import write_atomic

__all__ = ["export_mesh", "MESH_FORMATS"]

MESH_FORMATS = ("obj", "ply", "stl", "glb")


def export_mesh(mesh, path: str | os.PathLike) -> None:
    """Write ``mesh`` in model coordinates; the format follows the extension
    (.obj, .ply with vertex normals, .stl, .glb)."""
    p = Path(path)
    ext = p.suffix.lower().lstrip(".")
    if ext not in MESH_FORMATS:
        raise SceneError(f"output {quote(os.fsdecode(p))}: unknown extension {quote(p.suffix)}; allowed are "
                         + ", ".join("." + f for f in MESH_FORMATS))
    tm = mesh.to_trimesh(merge=(ext == "stl"))
    data = tm.export(file_type=ext)
    write_atomic(p, data if isinstance(data, bytes) else data.encode("utf-8"))
