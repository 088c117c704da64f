"""Reading back the last frame: the world point each sample sees, from the visibility
buffer and the set-up triangles (a test helper; the pipeline itself never needs it)."""
import numpy as np

from shadelab.pipeline.setup import ORIG
from shadelab.pipeline.shade_pass import original_barycentrics


def seen_world_points(renderer, ys, xs) -> np.ndarray:
    """(k, 3) world points seen at samples (ys[i], xs[i]) of the renderer's last frame."""
    fb, drawn, tris = renderer.framebuffer, renderer.drawn, renderer.mesh.triangles
    out = np.empty((len(ys), 3))
    for i, (y, x) in enumerate(zip(ys, xs)):
        t = int(fb.vis_tri[y, x])
        orig = int(drawn.setup.tri_i[t, ORIG])
        orig = orig if orig >= 0 else -1 - orig
        q = np.asarray(original_barycentrics(drawn.setup, t, x, y))
        out[i] = q @ drawn.p_world[tris[orig]]
    return out
