"""Wavefront OBJ text: one ``v`` per polyhedron vertex, normals indexed on their own.

Written by hand because trimesh's OBJ exporter gives a vertex and its normal the same
index, so sharp rims would need split (open) vertices. OBJ lets a face corner name a
position and a normal separately (``f v//vn``); that keeps one closed, watertight piece
and still gives every face its own normal at the rims. Numbers are printed with 17
significant digits, so they read back as the very float64 values that were written.
"""
from __future__ import annotations

import numpy as np

__all__ = ["obj_text"]


def _rows(tag: str, values: np.ndarray) -> str:
    """``tag x y z`` lines for an (N, 3) float array, formatted in one call."""
    row = f"{tag} %.17g %.17g %.17g\n"
    return (row * len(values)) % tuple(values.ravel().tolist())


def _face_rows(v_ids: np.ndarray, vn_ids: np.ndarray | None) -> str:
    """``f`` lines for an (F, k) block of 0-based position indices (and normal indices)."""
    if v_ids.size == 0:
        return ""
    if vn_ids is None:
        row = "f" + " %d" * v_ids.shape[1] + "\n"
        numbers = v_ids + 1
    else:
        row = "f" + " %d//%d" * v_ids.shape[1] + "\n"
        numbers = np.stack([v_ids + 1, vn_ids + 1], axis=-1)
    return (row * len(v_ids)) % tuple(numbers.ravel().tolist())


def obj_text(positions: np.ndarray, faces: list[tuple[np.ndarray, np.ndarray | None]],
             normals: np.ndarray | None = None, comment: str = "") -> str:
    """OBJ text of ``positions`` (V, 3), ``normals`` (M, 3) or None, and ``faces``: blocks
    of equal corner count, each ((F, k) position indices, (F, k) normal indices or None),
    0-based, corners counter-clockwise seen from outside."""
    parts = [f"# {line}\n" for line in comment.splitlines()]
    parts.append(_rows("v", positions))
    if normals is not None:
        parts.append(_rows("vn", normals))
    parts.extend(_face_rows(v, vn if normals is not None else None) for v, vn in faces)
    return "".join(parts)
