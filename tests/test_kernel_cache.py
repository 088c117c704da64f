"""The kernels are compiled per choice, only the chosen one, and cached on disk: a second
process with the same cache compiles nothing. Run in subprocesses with an empty cache."""
import json
import os
import subprocess
import sys

import pytest

# Renders one small frame, then lists every shadelab kernel numba had to compile (cache
# misses; the aborted first try of a literal-keyed kernel, typed with a plain str, is not
# a compilation) and which terms got compiled at all.
_PROBE = r"""
import json, sys
import numba
from numba.core.registry import CPUDispatcher
from shadelab import Renderer, Scene
from shadelab.scene import apply_assignments
import shadelab.shading.terms as terms
scene = apply_assignments(Scene.default(), sys.argv[1:] + ["render.width=48", "render.height=36"])
Renderer().render(scene)
compiled, misses = [], []
for name, mod in list(sys.modules.items()):
    if not name.startswith("shadelab"):
        continue
    for attr, f in vars(mod).items():
        if isinstance(f, CPUDispatcher) and f.py_func.__module__ == name:
            real = [s for s in f.stats.cache_misses if not any(t == numba.types.unicode_type for t in s)]
            misses += [f"{name}.{attr}"] * len(real)
            if f.signatures and mod is terms:
                compiled.append(attr)
print(json.dumps({"misses": sorted(set(misses)), "terms": sorted(set(compiled))}))
"""


def probe(cache, *assignments):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    r = subprocess.run([sys.executable, "-c", _PROBE, *assignments], env=env, capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("choice, wanted, unwanted", [
    (["material.model=cook_torrance", "material.distribution=ggx", "material.geometry=smith"],
     {"d_ggx", "g1_smith_ggx", "f_schlick"}, {"d_beckmann", "d_beckmann_text", "g_v_cavity", "g1_smith_beckmann"}),
    (["material.model=phong"], set(), {"d_ggx", "d_beckmann_text", "g_v_cavity", "f_schlick"}),
])
def test_only_the_chosen_kernel_compiles_and_the_cache_holds_it(tmp_path, choice, wanted, unwanted):
    first = probe(tmp_path, *choice)
    assert first["misses"], "an empty cache must compile something"
    # Explicit specialisation: the chosen terms are in the kernel, the others never compiled.
    assert wanted <= set(first["terms"]) and not (unwanted & set(first["terms"])), first["terms"]
    second = probe(tmp_path, *choice)
    assert second["misses"] == [], f"recompiled with a warm cache: {second['misses']}"
