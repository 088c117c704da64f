"""Tone mapping: from the lit colour (linear, unbounded above) to display values in [0, 1].

Applied per channel in linear light, where the lab clamps (per pixel after lighting; at
the vertices for Gouraud; per polygon for flat), so supersampling averages and sRGB
encoding come after it. ``render.exposure`` scales the colour by 2^exposure first.

    clamp     min(1, x)                                  the lab's per-channel clamp
    reinhard  x / (1 + x)                                Reinhard, Stark, Shirley & Ferwerda 2002,
                                                          "Photographic tone reproduction for
                                                          digital images", eq. 3 (applied per channel)
    aces      x (2.51 x + 0.03) / (x (2.43 x + 0.59) + 0.14), then clamped to [0, 1]:
              K. Narkowicz's fit of the ACES filmic curve (RRT + sRGB ODT, pre-exposed so
              that 1 maps to about 0.8), "ACES Filmic Tone Mapping Curve", blog, 6 Jan 2016

Background and line colours are display colours, not light: they are not tone-mapped.
"""
from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["TONEMAPS", "tone_settings", "tone_map", "tone_map_rows", "is_plain_clamp"]

TONEMAPS = ("clamp", "reinhard", "aces")
CLAMP, REINHARD, ACES = 0, 1, 2
_ACES_SATURATES = 10.0  # the fit reaches 1 at x = 7.24 and stays above: 1 from here on (no inf / inf)


def tone_settings(tonemap: str, exposure: float) -> np.ndarray:
    """(2,) float64: the operator's code and the exposure gain 2^exposure."""
    return np.array([float(TONEMAPS.index(tonemap)), 2.0 ** exposure])


@njit(cache=True, error_model="numpy", inline="always")
def is_plain_clamp(tone) -> bool:
    """The lab's clamp at exposure 0: the pixel loops keep their old, branch-free store."""
    return tone[0] == CLAMP and tone[1] == 1.0


@njit(cache=True, error_model="numpy", inline="always")
def tone_map(x, op, gain):
    """One channel of linear colour x >= 0 (possibly inf) to [0, 1]; op and gain as in
    tone_settings."""
    x = max(x * gain, 0.0)
    if op == CLAMP:
        return min(x, 1.0)
    if op == REINHARD:
        return 1.0 - 1.0 / (1.0 + x)  # = x / (1 + x), and 1 at x = inf rather than inf / inf
    if x >= _ACES_SATURATES:
        return 1.0
    return min(x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14), 1.0)


@njit(cache=True, error_model="numpy", nogil=True)
def tone_map_rows(lit, count, tone):
    """Tone-map lit (3, >= count) in place, its first ``count`` columns."""
    op, gain = tone[0], tone[1]
    for c in range(3):
        for i in range(count):
            # From the float32 value the float buffers store (pipeline/buffers.py), so
            # that their colour, tone-mapped, is exactly the image's.
            lit[c, i] = tone_map(np.float32(lit[c, i]), op, gain)
