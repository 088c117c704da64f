"""Buffers of one frame, and the resolve: supersample average, optional sRGB, 8 bits."""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from .work_queue import run_shared, take

__all__ = ["Framebuffer", "VisBuffer", "Target", "Background", "resolve", "store_rgb", "put_rgb", "to_8bit",
           "flat_rows", "fill_row", "DEPTH_CLEAR"]

# Cleared depth: finite (fastmath code may assume no infinities) and beyond any z in [0, 1].
DEPTH_CLEAR = np.float32(2.0)


class VisBuffer(NamedTuple):
    """The z-buffer and the visibility buffer, (H, W) samples each: what the raster pass
    writes and the shading, edge and marker passes read.

    ``spans`` bounds what the raster drew: outside columns [spans[y, 0], spans[y, 1]] of
    row y (none where first > last), depth is DEPTH_CLEAR and tri -1, always. So the
    raster clears only the last frame's spans, and the shading passes fill a row where
    nothing was drawn with the background in one copy, reading none of its samples."""

    depth: np.ndarray  # float32 window depth, smaller is nearer
    tri: np.ndarray  # int32 set-up triangle seen, -1 where none (its barycentrics: raster.screen_barycentrics)
    spans: np.ndarray  # (H, 2) int64 first and last column the raster may have drawn in each row

    @classmethod
    def cleared(cls, height: int, width: int, memory: "_Memory | None" = None) -> "VisBuffer":
        """Buffers with nothing drawn, cut from ``memory`` where given (its arrays are
        reused when they are large enough)."""
        memory = memory or _Memory()
        shape = (height, width)
        buffers = cls(memory.view("depth", np.float32, shape), memory.view("tri", np.int32, shape),
                      memory.view("spans", np.int64, (height, 2)))
        buffers.depth.fill(DEPTH_CLEAR)
        buffers.tri.fill(-1)
        buffers.spans[:, 0], buffers.spans[:, 1] = width, -1
        return buffers


class _Memory:
    """Flat arrays, one per buffer, that buffers of any size up to theirs are views of.

    The viewer alternates frame sizes during a drag (reduced frames, and a full-size one
    now and then to re-measure it). Fresh arrays for each new size cost the page faults of
    first touching them, on the frame's own time. At 1920 x 1080 / 512 segments on the
    2-core VM (3 rounds of 15 frames, 2026-12-20), a full-size frame after a reduced one
    took 10.2-12.6 ms against 7.4-8.3 without one between, and frames at 0.5-0.84 of a
    side 7.8-9.6; cut from memory already touched, 8.7-8.9 and 4.8-6.5 (the clear left:
    0.4 ms at full size)."""

    def __init__(self):
        self._flat: dict[str, np.ndarray] = {}

    def view(self, name: str, dtype, shape: tuple[int, ...]) -> np.ndarray:
        """A C-contiguous array of ``shape``, uninitialised, at the start of ``name``'s memory."""
        size = int(np.prod(shape))
        flat = self._flat.get(name)
        if flat is None or flat.size < size:
            flat = self._flat[name] = np.empty(size, dtype)
        return flat[:size].reshape(shape)


class Background(NamedTuple):
    """One row of the background colour, as each kind of target stores it: the shading
    passes copy it into the rows where nothing was drawn (``fill_row``)."""

    row_8bit: np.ndarray  # (3 W,) uint8, channels interleaved, rounded as put_rgb rounds
    row_float: np.ndarray  # (3 W,) float32, likewise

    @classmethod
    def of(cls, rgb, width: int) -> "Background":
        as_float = np.asarray(rgb, np.float64).astype(np.float32)  # as the float colour buffer holds it
        as_8bit = np.array([to_8bit(c) for c in as_float], np.uint8)
        return cls(np.tile(as_8bit, width), np.tile(as_float, width))


class Target(NamedTuple):
    """Where samples go: straight to 8 bits (``direct``) or to float colour for the resolve;
    the unused one is a 1 x 1 placeholder."""

    colour: np.ndarray  # (H, W, 3) float32
    image: np.ndarray  # (H, W, 3) uint8
    direct: bool


class Framebuffer:
    """Depth, visibility and colour buffers of (height, width) samples, reused while the
    size stays the same, and their memory reused for a smaller size (``resize``).

    Colours go straight to 8 bits when nothing is left to do with them (one sample per
    pixel, linear output): ``direct``. Otherwise they are kept as float32 in ``colour``
    for the resolve (supersample average, sRGB encoding)."""

    def __init__(self, width: int, height: int):
        self._memory = _Memory()
        self.direct = True
        self.image = None
        self.resize(width, height)

    def resize(self, width: int, height: int) -> None:
        """Buffers of a new size, nothing drawn, in the memory of the old ones where it fits."""
        self.width, self.height = width, height
        self._vis = VisBuffer.cleared(height, width, self._memory)
        self.depth, self.vis_tri, _ = self._vis
        self._colour = None
        self._background = None  # (rgb, Background) of the last frame

    def begin(self, direct: bool) -> None:
        """Start a frame: a fresh 8-bit image (the caller keeps it), float colour if needed."""
        self.direct = direct
        if direct:
            self.image = np.empty((self.height, self.width, 3), np.uint8)
        elif self._colour is None:
            self._colour = self._memory.view("colour", np.float32, (self.height, self.width, 3))

    @property
    def colour(self) -> np.ndarray | None:
        """The float colour samples (the resolve's input); None in direct frames."""
        return None if self.direct else self._colour

    @property
    def vis(self) -> VisBuffer:
        return self._vis

    @property
    def target(self) -> Target:
        if self.direct:
            return Target(_PLACEHOLDER_F, self.image, True)
        return Target(self._colour, _PLACEHOLDER_U8, False)

    def background(self, rgb) -> Background:
        """The Background of ``rgb`` at this width, kept while the colour stays: it is the
        same frame after frame, and making it took 44-55 us (0.7% of a 64-segment frame)."""
        key = tuple(float(c) for c in rgb)
        if self._background is None or self._background[0] != key:
            self._background = (key, Background.of(key, self.width))
        return self._background[1]

    def fill(self, rgb) -> None:
        """Every sample to the background ``rgb`` (a frame without fills)."""
        row = self.background(rgb)
        if self.direct:
            self.image[:] = row.row_8bit.reshape(1, self.width, 3)
        else:
            self._colour[:] = row.row_float.reshape(1, self.width, 3)

    def finish(self, k: int, srgb: bool) -> np.ndarray:
        return self.image if self.direct else resolve(self._colour, k, srgb)


_PLACEHOLDER_F = np.zeros((1, 1, 3), np.float32)
_PLACEHOLDER_U8 = np.zeros((1, 1, 3), np.uint8)


@njit(cache=True, error_model="numpy", inline="always")
def clamp01(x):
    """Clamp to [0, 1]; NaN (which the shaders never make) would map to 0."""
    if x > 1.0:
        return 1.0
    if x >= 0.0:
        return x
    return 0.0


@njit(cache=True, error_model="numpy", inline="always")
def to_8bit(v):
    """[0, 1] -> 0..255, rounded to nearest (out-of-range values clamped)."""
    return np.uint8(min(max(v, 0.0), 1.0) * 255.0 + 0.5)


# Inlined into the per-pixel loops, with the target's arrays, not the bundle: a call per
# pixel, or numba inlining a function that takes a tuple, cost the shading pass half its
# speed (and the latter gave wrong colours).
@njit(cache=True, error_model="numpy", inline="always")
def put_rgb(colour, image, direct, y, x, r, g, b):
    """Write one sample: quantised to 8 bits (direct) or kept as float for the resolve.
    Direct samples are rounded to float32 first, as the float colour buffer stores them,
    so that a pixel is the same 8 bits either way (and equals the float buffers' colour)."""
    if direct:
        image[y, x, 0] = to_8bit(np.float32(r))
        image[y, x, 1] = to_8bit(np.float32(g))
        image[y, x, 2] = to_8bit(np.float32(b))
    else:
        colour[y, x, 0] = r
        colour[y, x, 1] = g
        colour[y, x, 2] = b


@njit(cache=True, error_model="numpy", nogil=True)
def flat_rows(target):
    """The Target's 8-bit and float arrays as (H, 3 W) views, each row's channels
    interleaved: what ``fill_row`` copies a Background row into."""
    image, colour = target.image, target.colour
    return (image.reshape((image.shape[0], 3 * image.shape[1])),
            colour.reshape((colour.shape[0], 3 * colour.shape[1])))


# A flat copy, which LLVM makes a vector copy: a loop over pixels and channels took 1.3 ms
# to fill a 1920 x 1080 frame on the 2-core VM, this 0.2. Arrays only, and the views made
# once per pass (flat_rows), outside its parallel loop: a reshape, or a call taking the
# bundles, in the per-row code defeated numba's pruning of reference counts, and the
# atomic counts both threads then updated cost the 800 x 600, 64-segment frame 1 ms.
@njit(cache=True, error_model="numpy", inline="always")
def fill_row(flat_8bit, flat_float, direct, background_8bit, background_float, y):
    """Row y of the frame (flat_rows' views) to the background (a Background's rows)."""
    if direct:
        for i in range(flat_8bit.shape[1]):
            flat_8bit[y, i] = background_8bit[i]
    else:
        for i in range(flat_float.shape[1]):
            flat_float[y, i] = background_float[i]


@njit(cache=True, error_model="numpy")
def store_rgb(target, y, x, r, g, b):
    """put_rgb into a Target (for the passes that write few samples: lines, the marker)."""
    put_rgb(target.colour, target.image, target.direct, y, x, r, g, b)


@njit(cache=True, error_model="numpy")
def _encode_srgb(x):
    """IEC 61966-2-1 sRGB transfer function for x in [0, 1]."""
    if x <= 0.0031308:
        return 12.92 * x
    return 1.055 * x ** (1.0 / 2.4) - 0.055


@njit(cache=True, error_model="numpy", nogil=True)
def _resolve_rows(queue, colour, k, srgb, out):
    """resolve's work in one thread: output rows taken from ``queue`` until none is left."""
    height, width = out.shape[0], out.shape[1]
    inv = 1.0 / (k * k)
    y = take(queue)
    while y < height:
        for x in range(width):
            for c in range(3):
                acc = 0.0
                for dy in range(k):
                    for dx in range(k):
                        acc += colour[y * k + dy, x * k + dx, c]
                v = min(max(acc * inv, 0.0), 1.0)  # averaged in linear light
                if srgb:
                    v = _encode_srgb(v)
                out[y, x, c] = to_8bit(v)
        y = take(queue)


def resolve(colour: np.ndarray, k: int, srgb: bool) -> np.ndarray:
    """(H k, W k, 3) float32 in [0, 1] -> (H, W, 3) uint8, box-filtered k x k."""
    out = np.empty((colour.shape[0] // k, colour.shape[1] // k, 3), np.uint8)
    run_shared(_resolve_rows, out.shape[0], colour, k, srgb, out)  # rows in parallel (work_queue.py)
    return out
