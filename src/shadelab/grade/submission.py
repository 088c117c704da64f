"""Reading a student's files: a failure is a message for that test, never an exception
that ends the run."""
from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np

__all__ = ["SubmissionProblem", "check_file", "read_image", "read_mesh", "MAX_IMAGE_PIXELS", "MAX_FILE_BYTES"]

MAX_IMAGE_PIXELS = 1 << 24  # as the float buffers allow
MAX_FILE_BYTES = 256 << 20


class SubmissionProblem(Exception):
    """What is wrong with a submitted file, in words for the student."""


def check_file(path: Path, what: str) -> None:
    """SubmissionProblem unless ``path`` is a regular, non-empty file of a readable size."""
    if not path.exists():
        raise SubmissionProblem(f"the {what} {path.name!r} is missing from the submission")
    if not path.is_file():
        raise SubmissionProblem(f"the {what} {path.name!r} is not a regular file")
    size = path.stat().st_size
    if size > MAX_FILE_BYTES:
        raise SubmissionProblem(f"the {what} {path.name!r} is {size:,} bytes; at most {MAX_FILE_BYTES:,} are read")
    if size == 0:
        raise SubmissionProblem(f"the {what} {path.name!r} is empty")


def read_image(path: Path) -> np.ndarray:
    """(H, W, 3) uint8 from a PNG (grey, palette, 16-bit and alpha are converted: alpha
    is dropped, 16-bit scaled to 8), or SubmissionProblem."""
    from PIL import Image

    check_file(path, "image")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # a decompression bomb warning is a refusal here
            with Image.open(path) as im:
                if im.format != "PNG":
                    raise SubmissionProblem(f"the image {path.name!r} is {im.format or 'not an image'}, not a PNG")
                w, h = im.size
                if w * h > MAX_IMAGE_PIXELS:
                    raise SubmissionProblem(f"the image {path.name!r} is {w} x {h}; at most {MAX_IMAGE_PIXELS:,} "
                                            "pixels are read")
                im.load()
                if im.mode in ("I;16", "I;16B", "I"):
                    data = np.asarray(im, dtype=np.float64)
                    grey = np.clip(np.round(data / 257.0), 0, 255).astype(np.uint8)
                    return np.repeat(grey[..., None], 3, axis=2)
                return np.ascontiguousarray(np.asarray(im.convert("RGB"), dtype=np.uint8))
    except SubmissionProblem:
        raise
    except Exception as e:  # noqa: BLE001 - any decoder failure is the file's problem
        raise SubmissionProblem(f"the image {path.name!r} cannot be read as a PNG "
                                f"({e.__class__.__name__}: {str(e)[:120]})") from None


def read_mesh(path: Path):
    """(vertices (V, 3) float64, faces (F, 3) int64) of an OBJ, PLY or STL, vertices merged
    where they coincide (trimesh's processing), or SubmissionProblem."""
    import trimesh

    check_file(path, "mesh")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            loaded = trimesh.load(os.fspath(path), force="mesh", process=True)
            # A vertex written once with a normal per face (OBJ's v//vn) is one vertex:
            # merge by position alone, whatever normals or texture coordinates it carries.
            loaded.merge_vertices(merge_tex=True, merge_norm=True)
    except Exception as e:  # noqa: BLE001
        raise SubmissionProblem(f"the mesh {path.name!r} cannot be read ({e.__class__.__name__}: "
                                f"{str(e)[:120]})") from None
    vertices = np.asarray(getattr(loaded, "vertices", np.zeros((0, 3))), dtype=np.float64)
    faces = np.asarray(getattr(loaded, "faces", np.zeros((0, 3))), dtype=np.int64)
    if len(faces) == 0 or len(vertices) < 3:
        raise SubmissionProblem(f"the mesh {path.name!r} holds no triangles")
    if not np.isfinite(vertices).all():
        raise SubmissionProblem(f"the mesh {path.name!r} has coordinates that are not finite numbers")
    return vertices, faces
