"""How far apart two 8-bit RGB images are, by the measures the issue names.

All are over every pixel of two (H, W, 3) uint8 images of the same size, A the
reference and B the test:

- ``psnr`` (dB): 10 log10(255^2 / MSE), MSE the mean of (A - B)^2 over all pixels and
  all three channels (one MSE for the image, as scikit-image's
  ``peak_signal_noise_ratio(data_range=255)``). Identical images have no finite PSNR:
  it is reported as ``None`` (``null`` in JSON).
- ``max_diff``, ``mean_diff`` (levels): per pixel the largest |A - B| over the channels;
  its maximum and its mean over the pixels. ``pixels_differing``: pixels where it is > 0.
- ``delta_e_mean``, ``delta_e_max``: CIEDE2000 (scikit-image ``deltaE_ciede2000``, kL =
  kC = kH = 1) between ``rgb2lab`` of the images read as sRGB (level / 255, D65, 2 deg
  observer) -- what a display shows for the PNG, whether or not render.srgb encoded it.
- ``flip_mean``: the mean of NVIDIA's LDR-FLIP error map (``flip_evaluator``, inputs as
  sRGB, its default 67 pixels per degree), 0 for identical images, at most 1.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Comparison", "compare_images", "difference_levels", "psnr", "delta_e", "flip_error"]

PEAK = 255.0


@dataclass(frozen=True)
class Comparison:
    metrics: dict  # the numbers above, JSON-ready (finite floats, ints, or None for psnr)
    difference: np.ndarray  # (H, W) uint8: per pixel max over channels of |A - B|
    flip_map: np.ndarray | None  # (H, W) float32 in [0, 1], when asked for


def _check(a: np.ndarray, b: np.ndarray) -> None:
    if a.shape != b.shape or a.ndim != 3 or a.shape[2] != 3 or a.dtype != np.uint8 or b.dtype != np.uint8:
        raise ValueError(f"images must be (H, W, 3) uint8 of one size, got {a.shape} {a.dtype} and "
                         f"{b.shape} {b.dtype}")


def difference_levels(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per pixel max over channels of |A - B|, in levels."""
    _check(a, b)
    return np.abs(a.astype(np.int16) - b.astype(np.int16)).max(axis=2).astype(np.uint8)


def psnr(a: np.ndarray, b: np.ndarray) -> float | None:
    _check(a, b)
    mse = float(np.mean((a.astype(np.float64) - b.astype(np.float64)) ** 2))
    return None if mse == 0.0 else 10.0 * math.log10(PEAK * PEAK / mse)


def delta_e(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(H, W) CIEDE2000 between the images read as sRGB."""
    from skimage.color import deltaE_ciede2000, rgb2lab

    _check(a, b)
    # Only where the pixels differ (identical colours are 0 apart): most of a comparison
    # of two renders of one scene is identical background, and Lab conversion is the cost.
    differs = np.any(a != b, axis=2)
    out = np.zeros(a.shape[:2])
    if differs.any():
        lab_a = rgb2lab(a[differs][:, None, :] / PEAK)
        lab_b = rgb2lab(b[differs][:, None, :] / PEAK)
        out[differs] = deltaE_ciede2000(lab_a, lab_b)[:, 0]
    return out


def flip_error(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, float]:
    """LDR-FLIP error map (H, W) and its mean, A the reference."""
    import flip_evaluator

    _check(a, b)
    ref = np.ascontiguousarray(a, dtype=np.float32) / np.float32(PEAK)
    test = np.ascontiguousarray(b, dtype=np.float32) / np.float32(PEAK)
    error_map, mean, _ = flip_evaluator.evaluate(ref, test, "LDR", inputsRGB=True, applyMagma=False,
                                                 computeMeanError=True)
    return np.asarray(error_map, dtype=np.float32).reshape(a.shape[:2]), float(mean)


def compare_images(a: np.ndarray, b: np.ndarray, with_flip: bool = True) -> Comparison:
    """Every measure above; ``with_flip=False`` skips FLIP (``flip_mean`` is then None)."""
    diff = difference_levels(a, b)
    de = delta_e(a, b)
    flip_map, flip_mean = flip_error(a, b) if with_flip else (None, None)
    metrics = {
        "psnr": psnr(a, b),
        "max_diff": int(diff.max()),
        "mean_diff": float(diff.mean()),
        "delta_e_mean": float(de.mean()),
        "delta_e_max": float(de.max()),
        "flip_mean": flip_mean,
        "pixels_differing": int(np.count_nonzero(diff)),
    }
    bad = [k for k, v in metrics.items() if isinstance(v, float) and not math.isfinite(v)]
    if bad:  # never reaches a file: the measures are finite for any two 8-bit images
        raise ArithmeticError(f"non-finite comparison measures {bad}")
    return Comparison(metrics, diff, flip_map)
