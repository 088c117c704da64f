"""The term kernel: every intermediate quantity of the lighting, per sample, from the same
functions as the row kernel ``models.shade_samples``: its float32 twin (the per-pixel
buffers, the term views) with the row kernel's own literal key, the float64 kernel (flat
and Gouraud points, the probe) with ``shader.term_rows_key``'s (Cook-Torrance's terms
chosen at run time: one compile for every choice).

``shade_terms(key, ...)`` is ``shade_samples`` with its intermediate values kept: the
directions come from ``models.directions``, the half vector from ``models.half_vector``,
D, F, G and S from ``models.specular_terms`` (the overload that puts them together from
the very term functions ``specular`` uses, chosen by the same literal key), and the three
summands of the colour (``models.summands``: ka Ia, kd Id max(0, n.l), ks Is S) kept apart. The
probe, the float buffers and the term views read it (through Shader.term_points and
Shader.terms_entry); the image's colour comes from ``shade_samples`` itself.
"""
from __future__ import annotations

from numba import literally, njit

from ..jit.wrappers import keep_python_wrapper
from .models import ROW_FASTMATH, directions, half_vector, specular_terms, summands

__all__ = ["shade_terms", "TERM_ROWS", "N_TERM_ROWS"]

# Rows of the kernel's output, (N_TERM_ROWS, count): name -> (first row, width).
TERM_ROWS = {"L": (0, 3), "V": (3, 3), "H": (6, 3), "n_dot_l": (9, 1), "n_dot_v": (10, 1), "n_dot_h": (11, 1),
             "v_dot_h": (12, 1), "D": (13, 1), "F": (14, 1), "G": (15, 1), "S": (16, 1), "ambient": (17, 3),
             "diffuse": (20, 3), "specular": (23, 3)}
N_TERM_ROWS = 26


@njit(cache=True, error_model="numpy", nogil=True, fastmath=ROW_FASTMATH)
def shade_terms(key, params, count, n, p, out):
    """The model ``key`` names over ``count`` samples, n, p (3, count) unit normals and
    world points: out (N_TERM_ROWS, count) as TERM_ROWS lays out."""
    literally(key)
    for i in range(count):
        nx, ny, nz = n[0, i], n[1, i], n[2, i]
        lx, ly, lz, vx, vy, vz = directions(params, nx, ny, nz, p[0, i], p[1, i], p[2, i])
        hx, hy, hz = half_vector(nx, ny, nz, lx, ly, lz, vx, vy, vz)
        d, f, g, s = specular_terms(key, params, nx, ny, nz, lx, ly, lz, vx, vy, vz)
        nl = nx * lx + ny * ly + nz * lz
        diffuse = max(0.0, nl)
        out[0, i], out[1, i], out[2, i] = lx, ly, lz
        out[3, i], out[4, i], out[5, i] = vx, vy, vz
        out[6, i], out[7, i], out[8, i] = hx, hy, hz
        out[9, i] = nl
        out[10, i] = nx * vx + ny * vy + nz * vz
        out[11, i] = nx * hx + ny * hy + nz * hz
        out[12, i] = vx * hx + vy * hy + vz * hz
        out[13, i], out[14, i], out[15, i], out[16, i] = d, f, g, s
        for c in range(3):  # the three summands of the colour, kept apart
            out[17 + c, i], out[20 + c, i], out[23 + c, i] = summands(params, c, diffuse, s)


keep_python_wrapper(shade_terms)  # as shade_samples (jit/wrappers.py)
