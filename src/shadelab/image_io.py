"""Images to bytes (Pillow)."""
from __future__ import annotations

import io

import numpy as np

__all__ = ["encode_png"]


def encode_png(image: np.ndarray) -> bytes:
    """(H, W, 3) uint8 -> PNG bytes."""
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(image), "RGB").save(buf, format="PNG")
    return buf.getvalue()
