"""The pixels a report probes when none are given, chosen from the frame's float buffers
(Renderer.render_buffers): the highlight's peak, a grazing pixel and a pixel of the cut cap.

Each choice is the first pixel in row-major order that attains its extreme, so the same
frame always gives the same pixels.
"""
from __future__ import annotations

import numpy as np

__all__ = ["default_pixels", "REASONS"]

REASONS = ("highlight", "grazing", "cap")
_LUMA = np.array([0.2126, 0.7152, 0.0722])  # Rec. 709, as the term views weigh colours
_CAP_ALIGNMENT = 1.0 - 1e-9  # a polygon is the cap where its normal is the cap plane's
_CAP_PLACE = 1e-9  # ... and its corners lie on that plane (relative to the mesh's extent)


def _first_argmax(score: np.ndarray, mask: np.ndarray) -> tuple[int, int] | None:
    """(x, y) of the first pixel of ``mask`` with the largest finite ``score``."""
    s = np.where(mask & np.isfinite(score), score, -np.inf)
    if not np.isfinite(s).any():
        return None
    y, x = np.unravel_index(int(np.argmax(s)), s.shape)  # argmax: the first of equal maxima
    return int(x), int(y)


def _luminance(rgb: np.ndarray) -> np.ndarray:
    return np.asarray(rgb, dtype=np.float64) @ _LUMA


def _cut_plane(body):
    """The body's last cutting plane [A, B, C, D] (model space, A x + B y + C z + D <= 0
    kept, so (A, B, C) is its outward normal), or None for a body with no such cut: on a
    quadric body body.planes after the first, which is a cone's or cylinder's base (the
    truncated cone's body.plane included); on the torus hull every one of body.planes, none
    of which is its own (the discs are not in it)."""
    planes = getattr(body, "planes", None)
    torus = getattr(body, "kind", None) == "torus_hull"
    if planes is None or not (torus or getattr(body, "quadric", None) is not None):
        return None
    if len(planes) < (1 if torus else 2):
        return None
    return np.asarray(planes[-1][:4], dtype=np.float64)


def _cap_polygons(mesh) -> np.ndarray:
    """Indices of the polygons lying in the cutting plane: their vertices carry its normal
    and lie on it (a disc of the torus hull parallel to a plane that misses the body has
    the normal but not the place)."""
    plane = _cut_plane(getattr(mesh, "body", None))
    if plane is None:
        return np.zeros(0, dtype=np.int64)
    scale = float(np.linalg.norm(plane[:3]))
    normal, offset = plane[:3] / scale, plane[3] / scale
    first = mesh.polygon_indices[mesh.polygon_offsets[:-1]]
    alignment = mesh.normals[first] @ normal
    extent = float(np.abs(mesh.positions).max()) if len(mesh.positions) else 1.0
    on = np.abs(mesh.positions[first] @ normal + offset) <= _CAP_PLACE * max(extent, 1e-300)
    return np.flatnonzero((alignment >= _CAP_ALIGNMENT) & on)


def _cap_pixel(buffers: dict, mesh) -> tuple[int, int] | None:
    """The cap pixel nearest the middle of the cap's visible pixels."""
    caps = _cap_polygons(mesh)
    on_cap = buffers["mask"] & np.isin(buffers["polygon"], caps)
    if not on_cap.any():
        return None
    ys, xs = np.nonzero(on_cap)
    d2 = (xs - xs.mean()) ** 2 + (ys - ys.mean()) ** 2
    k = int(np.argmin(d2))
    return int(xs[k]), int(ys[k])


def default_pixels(buffers: dict, mesh) -> list[tuple[str, tuple[int, int]]]:
    """[(reason, (x, y))] for each of REASONS that the frame has (a frame may show no cap,
    or no lit pixel): the highlight is the largest specular luminance (the colour's where
    the model has no specular term); grazing is the smallest N.V of a lit pixel (N.L > 0)."""
    mask = buffers["mask"]
    out = []
    specular = _luminance(buffers["specular"])
    score = specular if np.any(specular[mask] > 0) else _luminance(buffers["colour"])
    peak = _first_argmax(score, mask)
    if peak is not None:
        out.append(("highlight", peak))
    lit = mask & (buffers["n_dot_l"] > 0) & (buffers["n_dot_v"] > 0)
    grazing = _first_argmax(-buffers["n_dot_v"].astype(np.float64), lit)
    if grazing is not None:
        out.append(("grazing", grazing))
    cap = _cap_pixel(buffers, mesh)
    if cap is not None:
        out.append(("cap", cap))
    return out
