"""The fair comparison: a metric's per-pixel map, averaged inside the body and outside it.

Inside = the reference's coverage eroded by one pixel (a 3 x 3 square), outside = the
complement of the coverage dilated by one pixel: the one-pixel band along the silhouette,
where edge aliasing and another raster rule move pixels, is in neither, so it costs
nothing. The per-pixel maps are analysis/compare.py's (the `compare` command's own
measures): ꟻLIP's error map, CIEDE2000, and the level difference.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from ..analysis.compare import delta_e, difference_levels, flip_error

__all__ = ["Regions", "regions_of", "Measured", "measure", "error_map", "forgiving_distance"]

_SQUARE = np.ones((3, 3), bool)


@dataclass(frozen=True)
class Regions:
    inside: np.ndarray  # (H, W) bool
    outside: np.ndarray  # (H, W) bool


def regions_of(mask: np.ndarray) -> Regions:
    """Inside and outside of the coverage ``mask``, one pixel from its silhouette."""
    mask = np.asarray(mask, bool)
    inside = ndimage.binary_erosion(mask, _SQUARE, border_value=0)
    outside = ~ndimage.binary_dilation(mask, _SQUARE)
    return Regions(inside, outside)


def error_map(metric: str, reference: np.ndarray, test: np.ndarray, level: int) -> np.ndarray:
    """(H, W) float64 per-pixel error of ``metric`` (rubric.METRICS); for rms the squared
    difference averaged over the channels (the region's mean is square-rooted after)."""
    if metric == "flip":
        return flip_error(reference, test)[0].astype(np.float64)
    if metric == "ciede2000":
        return delta_e(reference, test)
    if metric == "share_beyond":
        return (difference_levels(reference, test) > level).astype(np.float64)
    if metric == "rms":
        d = reference.astype(np.float64) - test.astype(np.float64)
        return (d * d).mean(axis=2)
    raise ValueError(f"unknown metric {metric!r}")


@dataclass(frozen=True)
class Measured:
    inside: float
    outside: float
    inside_pixels: int
    outside_pixels: int
    map: np.ndarray  # (H, W) the per-pixel error (for rms: squared)


def _mean(values: np.ndarray, where: np.ndarray, metric: str) -> float:
    if not where.any():
        return 0.0  # an empty region has nothing that could differ
    m = float(values[where].mean())
    return math.sqrt(m) if metric == "rms" else m


def measure(metric: str, reference: np.ndarray, test: np.ndarray, regions: Regions, level: int) -> Measured:
    values = error_map(metric, reference, test, level)
    return Measured(_mean(values, regions.inside, metric), _mean(values, regions.outside, metric),
                    int(regions.inside.sum()), int(regions.outside.sum()), values)


def forgiving_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Mean over the pixels of the smallest level difference (max over channels) between a
    pixel of ``b`` and the 3 x 3 neighbourhood of the same pixel in ``a``: a one-pixel
    shift of an edge costs nothing (GMU's course grader forgives aliasing this way). The
    diagnosis's distance between a submission and each known mistake, in levels."""
    a16, b16 = a.astype(np.int16), b.astype(np.int16)
    h, w, channels = a16.shape
    padded = np.pad(a16, ((1, 1), (1, 1), (0, 0)), mode="edge")
    best = np.full((h, w), np.iinfo(np.int16).max, np.int16)
    d = np.empty_like(b16)
    for dy in range(3):
        for dx in range(3):
            np.subtract(padded[dy:dy + h, dx:dx + w], b16, out=d)
            np.abs(d, out=d)
            # The max over the channels one channel at a time: ndarray.max(axis=2) over a
            # last axis of 3 was 18 times slower, and the grader calls this 50 times an image.
            m = d[..., 0]
            for k in range(1, channels):
                m = np.maximum(m, d[..., k])
            np.minimum(best, m, out=best)
    return float(best.mean())
