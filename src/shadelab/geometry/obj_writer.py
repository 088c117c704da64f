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


_CHUNK = 1 << 16  # rows formatted per call: fast, and a fine mesh never needs a tuple of all its numbers


def _formatted(row: str, numbers: np.ndarray) -> str:
    """``row % numbers[i]`` for every row i of a 2-D array, joined, in chunked calls."""
    return "".join((row * len(part)) % tuple(part.ravel().tolist())
                   for part in (numbers[i:i + _CHUNK] for i in range(0, len(numbers), _CHUNK)))


def _rows(tag: str, values: np.ndarray) -> str:
    """``tag x y z`` lines for an (N, 3) float array."""
    return _formatted(f"{tag} %.17g %.17g %.17g\n", values)


def _face_rows(v_ids: np.ndarray, vn_ids: np.ndarray | None) -> str:
    """``f`` lines for an (F, k) block of 0-based position indices (and normal indices)."""
    k = v_ids.shape[1]
    if vn_ids is None:
        return _formatted("f" + " %d" * k + "\n", v_ids + 1)
    return _formatted("f" + " %d//%d" * k + "\n", np.stack([v_ids + 1, vn_ids + 1], axis=-1).reshape(len(v_ids), -1))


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
