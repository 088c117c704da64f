"""One empty kernel cache, filled step by step by fresh processes, for the tests that check
what a cold cache does: tests/test_prefill.py (the companion's split of a first frame),
tests/test_kernel_cache.py (each choice compiles its own kernels only, and a second
process compiles nothing), tests/test_cli_render.py (the compile notice) and
tests/test_warmup.py (an empty cache reads cold, the viewer's first frame leaves it warm).
Each first frame into an empty cache compiles the stages, about 30 CPU-s; one cache serves
all four files, so the stages are compiled once instead of four times.

The order is what each test's assertions need from the cache before it:
0. cache_is_warm in a fresh process, on the cache still empty: False, and no file made;
1. the companion's work alone (``pipeline/prefill.py``'s main, the default kernel key),
   then a first frame of the default scene: this frame must load what the companion
   compiled and compile the rest (the vertex stage, the set-up) itself, so nothing before
   it may have drawn a frame;
2. per choice, a 48 x 36 frame in a fresh process, which compiles that choice's own kernels
   (the stages are cached by step 1, which test_kernel_cache checks too); then one more
   fresh process draws every choice's frame again, in turn, and each compiles nothing (a
   kernel one of them still needed is compiled, and counted, by the first frame that
   needs it: one process for the second frames fails as one each would, and cost one
   process less, about 1.7 CPU-s);
3. tests/test_cli_render.py's compile notice: ``shadelab render`` of a wireframe frame
   twice through the console script (the first compiles the line kernels, which nothing
   before drew, and says so; the second loads them and is quiet), then the notice's own
   probe. (That test had an empty cache of its own, whose first wireframe frame compiled
   every stage again: the three files' processes took 56.2 CPU-s with it, 49.2 without,
   one run each on the loaded VM.)
4. the viewer's first frame (pipeline/warmup.py's steps, the supersampling left to later
   as the viewer leaves it), then cache_is_warm in a fresh process, as the viewer's next
   start asks: True. Last, because its light marker draws lines (step 3 needs them
   uncompiled). What the steps before drew adds no kernel module that frame leaves out:
   no torus (pipeline/normal_field.py, the tube field, whose module once counted made a
   warm cache read cold), no instrument; so a module that warm.py should not count but
   does still reads cold here. (That test had an empty cache of its own: 21.5 CPU-s in
   the clean-clone profile of 453a661.)
The job runs once per test run (conftest.py's ``early`` marker), whichever of the
files asks first; under pytest-xdist the other worker reads its result."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

# Renders one small frame per choice (argv: a JSON list of assignment lists), in turn, and after
# each lists every shadelab kernel (float32 twin, entry point) numba had to compile for it (cache
# misses; the aborted first try of a literal-keyed kernel, typed with a plain str, is not a
# compilation) and which terms got compiled at all: a JSON list, one result a choice.
PROBE = r"""
import json, sys
import numba
from numba.core.registry import CPUDispatcher
from shadelab import Renderer, Scene
from shadelab.scene import apply_assignments
import shadelab.shading.terms as terms
from shadelab.jit.twins import made_twins
from shadelab.shading.entry_points import made_entries  # the row kernels' entry points, compiled on their own

def compiled_so_far():
    twins = made_twins()  # the per-pixel pass's float32 twins (jit/twins.py), counted as their kernels
    compiled, misses = set(), set()
    for name, mod in list(sys.modules.items()):
        if not name.startswith("shadelab"):
            continue
        for attr, f in vars(mod).items():
            if isinstance(f, CPUDispatcher) and f.py_func.__module__ == name:
                for g in (f, twins.get(f)):
                    if not isinstance(g, CPUDispatcher):
                        continue
                    real = [s for s in g.stats.cache_misses if not any(t == numba.types.unicode_type for t in s)]
                    misses |= {(f"{name}.{g.py_func.__name__}", str(s)) for s in real}
                    if g.signatures and mod is terms:
                        compiled.add(attr)
    misses |= {(f"shadelab.shading.entry_points.{kind}_entry({key})", "") for (kind, key), entry in made_entries().items()
               if entry.cache_hits == 0}
    return misses, compiled

results, before = [], (set(), set())
for choice in json.loads(sys.argv[1]):
    scene = apply_assignments(Scene.default(), choice + ["render.width=48", "render.height=36"])
    Renderer().render(scene)
    now = compiled_so_far()
    results.append({"misses": sorted({name for name, _ in now[0] - before[0]}), "terms": sorted(now[1] - before[1])})
    before = now
print(json.dumps(results))
"""

# (assignments, the terms it must compile, terms it must not): test_kernel_cache.py's choices.
CHOICES = [
    (["material.model=cook_torrance", "material.distribution=ggx", "material.geometry=smith"],
     {"d_ggx", "g1_smith_ggx", "f_schlick"}, {"d_beckmann", "d_beckmann_text", "g_v_cavity", "g1_smith_beckmann"}),
    (["material.model=phong"], set(), {"d_ggx", "d_beckmann_text", "g_v_cavity", "f_schlick"}),
]

# numba's compile events: every kernel (and callee) a process compiles, by qualified name.
LISTEN = r"""
import json, sys
from numba.core import event
compiled = []
class Listener(event.Listener):
    def on_start(self, ev):
        compiled.append(ev.data["dispatcher"].py_func.__qualname__)
    def on_end(self, ev):
        pass
event.register("numba:compile", Listener())
"""
# A first frame after the companion (the viewer's: 1 x 1 samples, no marker, what draw.py
# runs for it): what it compiled itself, whether it loaded the companion's entry point, and
# how each pass was launched (work_queue.py: the pool or a numba-parallel twin).
FRAME_AFTER = LISTEN + r"""
from shadelab import Scene
from shadelab.pipeline import Renderer, work_queue
from shadelab.jit.entry_points import made_entries
from shadelab.shading.models import kernel_key
Renderer().render(Scene.default().updated({"render.ssaa": 1}), 8, 6)
entry = made_entries()[("lit", kernel_key(Scene.default().material()))]
print(json.dumps({"compiled": compiled, "entry_cache_hits": entry.cache_hits,
                  "launches": {l.kernel.py_func.__name__: l.parallel is not None for l in work_queue.launches()}}))
"""
# The companion's work alone, and what it compiled.
PREFILL = LISTEN + r"""
from shadelab.pipeline.prefill import main
main(sys.argv[1:])
print(json.dumps({"compiled": compiled}))
"""


def _environment(cache: Path) -> dict:
    return dict(os.environ, NUMBA_CACHE_DIR=str(cache), PYTHONPATH=os.pathsep.join(p for p in sys.path if p))


def probe(cache: Path, *choices: list) -> list:
    """PROBE's results for ``choices`` (assignment lists), drawn in turn in one fresh process."""
    r = subprocess.run([sys.executable, "-c", PROBE, json.dumps(list(choices))], env=_environment(cache),
                       capture_output=True, text=True, timeout=1200)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


def first_frames_into_an_empty_cache(folder: Path) -> dict:
    """The module's steps in ``folder``/cache: {"prefill": the companion's process, "frame":
    the first frame's, "choices": {tuple(assignments): (first probe, second probe)}}."""
    from shadelab import Scene
    from shadelab.shading.models import kernel_key

    cache = folder / "cache"
    env = _environment(cache)
    key = kernel_key(Scene.default().material())
    cache.mkdir()
    cold = subprocess.run([sys.executable, "-c", IS_WARM], capture_output=True, text=True, env=env, timeout=600)
    cold_files = sorted(str(p.relative_to(cache)) for p in cache.rglob("*") if p.is_file())
    prefill = subprocess.run([sys.executable, "-c", PREFILL, key], capture_output=True, text=True, env=env,
                             timeout=1200)
    frame = subprocess.run([sys.executable, "-c", FRAME_AFTER], capture_output=True, text=True, env=env,
                           timeout=1200)
    firsts = [probe(cache, choice)[0] for choice, _, _ in CHOICES]
    seconds = probe(cache, *(choice for choice, _, _ in CHOICES))
    choices = {tuple(choice): (first, second) for (choice, _, _), first, second in zip(CHOICES, firsts, seconds)}
    notice = _notice_runs(folder, env)
    viewer = subprocess.run([sys.executable, "-c", VIEWER_FIRST_FRAME], capture_output=True, text=True, env=env,
                            timeout=1200)
    warm = subprocess.run([sys.executable, "-c", IS_WARM], capture_output=True, text=True, env=env, timeout=600)
    return {"cold": (cold, cold_files), "prefill": prefill, "frame": frame, "choices": choices, "notice": notice,
            "viewer_first_frame": viewer, "warm_after": warm}


# Steps 0 and 4: what the viewer asks at its start (jit/warm.py), and its first frame.
IS_WARM = "from shadelab.pipeline.warmup import cache_is_warm; print(cache_is_warm())"
VIEWER_FIRST_FRAME = """
from shadelab import Scene
from shadelab.pipeline import Renderer
from shadelab.pipeline.warmup import compile_steps
for name, step in compile_steps(Scene.default(), Renderer()):
    if name != 'supersampling':
        step()
"""


# The compile notice's probe (renderer._CompileNotice), in a cache that holds the wireframe
# frame's kernels. Quiet however long loading takes (on a busy machine it took 1.5-2.5 s,
# more than the notice's delay): loading the cached kernels is not compiling; a real
# compile is. Kernels cached on disk (a module file: numba caches nothing made by -c or a
# lambda), and an uncached one, which is compiled on every run and so must not say "first
# run only".
NOTICE_PROBE = """
import sys
sys.path.insert(0, sys.argv[1])
from numba import njit
from probe_kernels import plus_one, twice, thrice
from shadelab import Scene
from shadelab.pipeline import renderer
notice = renderer._CompileNotice(delay=3600.0)
renderer.Renderer().render(Scene.default().updated({'render.width': 32, 'render.height': 24,
                                                    'render.mode': 'wireframe'}))
loaded = notice.compiled
njit(lambda x: x + 1)(1)
uncached = notice.compiled
plus_one(1)
print(loaded, uncached, notice.compiled)
notice.stop()
# A compile that starts after the delay has passed is announced then, once.
import time
late = renderer._CompileNotice(delay=0.0)
time.sleep(0.1)
twice(3)
thrice(3)
late.stop()
"""


def _notice_runs(folder: Path, env: dict) -> list:
    """Step 3: [the first wireframe render, the second, the probe] (CompletedProcess each)."""
    from test_cli import SCRIPT

    frame = ["--set", "render.width=32", "--set", "render.height=24", "--set", "render.mode=wireframe"]
    renders = [subprocess.run([SCRIPT, "render", "-o", str(folder / name), *frame], env=env, capture_output=True,
                              text=True, timeout=600) for name in ("a.png", "b.png")]
    (folder / "probe_kernels.py").write_text(
        "from numba import njit\n"
        + "".join(f"@njit(cache=True)\ndef {name}(x):\n    return x {op}\n" for name, op in
                  (("plus_one", "+ 1"), ("twice", "* 2"), ("thrice", "* 3"))))
    return renders + [subprocess.run([sys.executable, "-c", NOTICE_PROBE, str(folder)], env=env, capture_output=True,
                                     text=True, timeout=600)]
