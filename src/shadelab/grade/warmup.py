"""``shadelab warmup``: compile every kernel ahead (for a grader image's setup.sh), by
drawing small real frames through the public Renderer: every kernel key (model, and for
Cook-Torrance D x G x F x normalisation) x interpolation, with its float buffers (the
probe's and the term views' kernels), every mode, every term view, supersampling and
sRGB, and the scalar S the grader's post-processes and the plots use. numba specialises
on types, never on sizes, so a 24 x 18 frame compiles what an 800 x 600 one needs."""
from __future__ import annotations

import itertools
import time
from typing import Callable

__all__ = ["warmup_scenes", "warm_up"]

_SIZE = {"render.width": 24, "render.height": 18}


def warmup_scenes():
    """(label, scene, with_buffers) for every frame drawn."""
    from ..pipeline.frame import INTERPOLATIONS, MODES
    from ..scene import SCHEMA, Scene

    base = Scene.default().updated(_SIZE)
    m = {k.split(".", 1)[1]: SCHEMA[k].choices for k in ("material.distribution", "material.geometry",
                                                          "material.fresnel", "material.normalization")}
    materials = [{"material.model": model} for model in ("lambert", "phong", "blinn_phong")]
    materials += [{"material.model": "cook_torrance", "material.distribution": d, "material.geometry": g,
                   "material.fresnel": f, "material.normalization": n}
                  for d, g, f, n in itertools.product(m["distribution"], m["geometry"], m["fresnel"],
                                                      m["normalization"])]
    out = []
    for mat, shading in itertools.product(materials, INTERPOLATIONS):
        label = "/".join(str(v) for v in mat.values()) + f", {shading}"
        out.append((label, base.updated({**mat, "render.shading": shading}), True))
    for mode in MODES:
        out.append((f"mode {mode}", base.updated({"render.mode": mode}), False))
    for show in SCHEMA["render.show"].choices:
        out.append((f"term view {show}", base.updated({"render.show": show, "render.legend": True}), False))
    out.append(("supersampling and sRGB", base.updated({"render.ssaa": 2, "render.srgb": True}), False))
    out.append(("cull off", base.updated({"render.cull": False}), False))
    return out


def warm_up(say: Callable[[str], None] = lambda s: None) -> int:
    """Draw every warm-up frame; returns how many were drawn."""
    import numpy as np

    from ..analysis.factor import material_params, s_many
    from ..pipeline.renderer import Renderer
    from ..scene import Scene

    r = Renderer()
    scenes = warmup_scenes()
    start = time.perf_counter()
    for i, (label, scene, with_buffers) in enumerate(scenes, 1):
        r.render(scene)
        if with_buffers:
            r.render_buffers(scene)
        say(f"[{i}/{len(scenes)}] {label} ({time.perf_counter() - start:.0f} s)")
    unit = np.array([[0.0, 0.0, 1.0]])
    s_many(material_params(Scene.default().material().with_model("phong")), unit, unit)
    return len(scenes)
