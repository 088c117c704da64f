"""Unit vectors that survive any finite input: scaled by their largest component first, so
squaring neither overflows (1e200) nor underflows (1e-200, subnormals) on the way."""
from __future__ import annotations

import numpy as np

__all__ = ["normalized"]


def normalized(v) -> np.ndarray:
    """v / |v| along the last axis, computed as (v / max|v_i|) / |v / max|v_i||. Every
    nonzero finite vector gives a finite unit vector; a zero vector stays zero."""
    v = np.asarray(v, dtype=float)
    big = np.max(np.abs(v), axis=-1, keepdims=True)
    safe = np.where(big > 0.0, big, 1.0)
    scaled = v / safe
    length = np.sqrt(np.sum(scaled * scaled, axis=-1, keepdims=True))
    return scaled / np.where(length > 0.0, length, 1.0)
