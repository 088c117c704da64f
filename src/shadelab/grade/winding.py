"""The mesh with its winding reversed: what a renderer whose winding rule is the wrong
way round culls and keeps (the back_faces_drawn mistake)."""
from __future__ import annotations

from dataclasses import replace

import numpy as np

__all__ = ["reversed_winding"]


def reversed_winding(mesh):
    """``mesh`` with every triangle's winding reversed and nothing else: culling then keeps
    the faces turned away."""
    return replace(mesh, triangles=np.ascontiguousarray(mesh.triangles[:, ::-1]))
