"""Fill the kernel cache before the test suite, on both cores, each kernel compiled once.

On a clean clone (CI) the kernel cache is empty, and the suite's two pytest workers each
compiled the kernels the first of their tests needed, often the same ones at the same
moment (numba saves a kernel only once it is compiled, so neither finds the other's):
the first frame of each worker cost 40 s, and the first test of each new model, buffer
or term view paid its compile inside a test. ``make test`` runs this first
(``python tests/fill_kernel_cache.py``): it draws tiny real frames (8 x 6 pixels: numba
specialises on types, never on sizes, pipeline/warmup.py) through the one way in,
``Renderer.render_frame``, in two processes whose work does not overlap:

- this process: the stages (vertex stage, set-up, raster, attribute planes, the float
  buffers' read-back, term views, edges, the light marker, supersampling, tone maps, the
  torus hull's normal field) with the default scene's material, at every interpolation
  and mode, then the numba-parallel twins of the passes it launched (compile_parallel,
  as the viewer's background warm-up does last);
- the second (the companion of jit/companion.py, which this process waits for where
  it claimed a kernel, as a cold viewer does): pipeline/prefill.py's steps (the binning,
  the raster, the per-pixel pass) and the default key's buffers entry point, then
  the row kernels' entry points (``lit`` for the image, ``terms`` for the buffers) of
  the kernel keys the suite draws (LIT_KEYS, TERMS_KEYS), which need no stage at all,
  the float64 row kernels and the built-in albedo kernel (the viewer's Plots dock).

What it leaves out (model files, the float64 test-only kernels, other array types) is
compiled by the tests that use it, as before. It asserts nothing: the tests do. The
tests that need an EMPTY cache make their own (NUMBA_CACHE_DIR in their subprocesses).

    python tests/fill_kernel_cache.py     # prints its wall and CPU time
"""
from __future__ import annotations

import os
import resource
import sys
import time
from pathlib import Path

_SRC = Path(__file__).resolve().parents[1] / "src"


def _keys_part(argv: list[str]) -> int:
    """The companion's work (``main(["--keys", default_key])``): the default key's claims
    first, saying "compiled NAME" after each (pipeline/prefill.py's steps), then every
    other built-in key's entry points."""
    from shadelab.jit.entry_points import entry_name
    from shadelab.pipeline import prefill
    from shadelab.shading.entry_points import lit_entry, terms_entry

    first = argv[0]
    steps = prefill.compile_steps(first) + [([entry_name("terms", first)], lambda: terms_entry(first))]
    for names, step in steps:
        step()
        for name in names:
            print(f"compiled {name}", flush=True)
    for key in LIT_KEYS:
        if key != first:
            lit_entry(key)
    for key in TERMS_KEYS:
        if key != first:
            terms_entry(key)
    _float64_rows("lit", slice(_ROWS_HERE, None))
    # The buffers' entry points and the term rows all here since the partner compiles the
    # passes' twins (about 30 CPU-s): with the twins there, that one took 92 CPU-s and this
    # one 46; with the term rows moved here, 83 and 64 (loaded VM, one run each). The
    # partner's frames (drawn first) compiled the default key's term rows: found here.
    _float64_rows("terms", slice(None))
    # The built-in albedo kernel (analysis/albedo.py), which the viewer's Plots dock computes
    # in a thread of its own: compiled there, inside a viewer test, it held numba's compiler
    # lock for 13-25 s (loaded VM) and a frame's compile in the render thread waited past
    # tests/test_viewer_session.py's 10 s (test_a_frame_that_compiles_a_kernel_no_use_...).
    from shadelab import Scene
    from shadelab.analysis import albedo

    albedo.albedo(Scene.default().material(), [45.0])
    return 0


# The kernel keys whose entry points the suite makes (``made_entries()`` of both workers at
# the end of a full run, 2026-12-24): 15 of the 27 for the image, 13 for the buffers. A key
# a new test draws is compiled in that test, as before; one no test draws costs the fill a
# compile (about 2 s) for nothing.
_CT = "cook_torrance/"
LIT_KEYS = ["lambert", "phong", "blinn_phong"] + [_CT + k for k in (
    "beckmann/smith/schlick/text", "beckmann/smith/simple/physical", "beckmann/smith/simple/text",
    "beckmann/v_cavity/schlick/physical", "beckmann/v_cavity/schlick/text", "beckmann/v_cavity/schlick_vh/text",
    "ggx/smith/schlick_vh/physical", "ggx/smith/schlick_vh/text", "ggx/smith/simple/physical",
    "ggx/v_cavity/schlick/physical", "ggx/v_cavity/schlick/text", "ggx/v_cavity/simple/text")]
TERMS_KEYS = [k for k in LIT_KEYS if k not in (_CT + "beckmann/smith/schlick/text",
                                                _CT + "beckmann/v_cavity/schlick_vh/text")]

# The float64 row kernels (shading/models.py's shade_samples, term_kernel.py's shade_terms),
# which the renderer calls for flat polygons, Gouraud's vertices, their float buffers and
# the probe, and tests for every key (tests/test_single.py and tests/test_shading_kernels.py
# each loop over all 27 keys, in the same order, and the buffers' tests over the models: run
# side by side on two workers they can meet the same key at the same moment, and each
# compiles it for itself). shade_samples is keyed by a literal, so compiled once per key
# (0.6-1 CPU-s each); shade_terms has four keys (shader.term_rows_key).
_ROWS_HERE = 3  # KERNEL_KEYS[:3] in the first process, the rest in the companion (with its
# four term row keys, the companion was the lighter one)


def _term_row_keys() -> list[str]:
    """The float64 term kernel's keys (shader.term_rows_key): the three models' own and
    Cook-Torrance's one run-time choice."""
    from shadelab.shading.models import KERNEL_KEYS
    from shadelab.shading.shader import term_rows_key

    return list(dict.fromkeys(map(term_rows_key, KERNEL_KEYS)))


def _float64_rows(kind: str, keys: slice) -> None:
    """Compile ``kind``'s float64 row kernel for those ``keys`` of its list with the argument types of
    Shader.lit_points / term_points (C-ordered float64 arrays; no sample, so nothing is
    computed)."""
    import numpy as np

    from shadelab.jit.specialise import call_keyed
    from shadelab.shading.models import KERNEL_KEYS, N_PARAMS, shade_samples
    from shadelab.shading.term_kernel import N_TERM_ROWS, shade_terms

    kernel, rows, listed = ((shade_samples, 3, list(KERNEL_KEYS)) if kind == "lit"
                            else (shade_terms, N_TERM_ROWS, _term_row_keys()))
    n, p, out = np.zeros((3, 0)), np.zeros((3, 0)), np.zeros((rows, 0))
    for key in listed[keys]:
        call_keyed(kernel, 0, key, np.zeros(N_PARAMS), 0, n, p, out)


def _stages_part() -> None:
    """The stages and instruments, drawn with the default scene's material."""
    from shadelab import Scene
    from shadelab.pipeline import FrameRequest, Renderer
    from shadelab.pipeline.term_views import SHOWS

    renderer = Renderer()
    Renderer._warm = True  # this script says what it compiles: no "first run only" notice
    base = Scene.default()
    scenes = []
    for shading in ("phong", "gouraud", "flat"):
        for mode in ("shaded", "wireframe", "hidden_line", "shaded_edges"):
            scenes.append({"render.shading": shading, "render.mode": mode})
    scenes += [{"render.srgb": True}, {"render.ssaa": 2}, {"render.ssaa": 3}, {"render.tonemap": "reinhard"},
               {"render.tonemap": "aces"}, {"render.side_interpolation": "triangle"},
               {"camera.projection": "orthographic"}, {"render.cull": False},
               # the eye near the body: triangles cross the near plane, so the set-up's
               # clipping kernels (_assemble, _clip_polygon), which the 23:00 profile saw
               # compiled in both workers (tests/test_hostile*.py, test_single.py)
               {"camera.distance": 0.6},
               # the torus hull: its tube's normal field rides in the per-pixel pass's planes
               # (normal_field.py), kernels of their own (the viewer's warm-up and
               # tests/test_parallel_launch.py draw it; the general pass below)
               {"body.preset": "torus_hull"}]
    scenes += [{"render.show": show} for show in SHOWS if show != "colour"]
    for changes in scenes:
        scene = base.updated({"render.width": 8, "render.height": 6, **changes})
        renderer.render_frame(renderer.frame_for(scene, 8, 6), FrameRequest(buffers=True))
    # The light marker's lines (the viewer's frames), once.
    renderer.render_frame(renderer.frame_for(base, 8, 6, None, True), FrameRequest())
    _float64_rows("lit", slice(None, _ROWS_HERE))
    # The passes' numba-parallel twins (pipeline/work_queue.py) of every launch drawn above:
    # what the viewer's background warm-up makes last, and tests/test_parallel_launch.py
    # compiled in its worker (25-30 CPU-s); there it now loads them from the disk cache.
    from shadelab.pipeline.work_queue import compile_parallel

    compile_parallel()
    # The torus hull's general per-pixel pass (a supersampled colour frame; the buffers'
    # frames above take the plain one), which the viewer's warm-up draws (field_items):
    # after compile_parallel, since no test draws its twin.
    torus = base.updated({"render.width": 8, "render.height": 6, "body.preset": "torus_hull", "render.ssaa": 2})
    renderer.render_frame(renderer.frame_for(torus, 8, 6), FrameRequest())


def main(argv: list[str]) -> int:
    if argv[:1] == ["--keys"]:
        return _keys_part(argv[1:])
    start, cpu0 = time.perf_counter(), resource.getrusage(resource.RUSAGE_SELF)
    from shadelab import Scene
    from shadelab.jit import companion
    from shadelab.jit.entry_points import entry_name
    from shadelab.pipeline import prefill
    from shadelab.shading.shader import built_in_key

    key = built_in_key(Scene.default().material())
    # The companion imports this file by its module name: tests/ on its path.
    here = str(Path(__file__).resolve().parent)
    os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (here, str(_SRC), os.environ.get("PYTHONPATH")) if p)
    companion.start("fill_kernel_cache", ["--keys", key], prefill.claims(key) + [entry_name("terms", key)])
    _stages_part()
    # The rest of the keys: wait for the companion to finish them.
    process = companion._current._process
    status = process.wait() if process is not None else 0
    me, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    mine = me.ru_utime + me.ru_stime - cpu0.ru_utime - cpu0.ru_stime
    theirs = children.ru_utime + children.ru_stime
    print(f"fill_kernel_cache: {time.perf_counter() - start:.0f} s wall, {mine + theirs:.0f} s CPU (both processes:"
          f" this one {mine:.0f}, the second {theirs:.0f}; the wall is the larger while each has a core)"
          + ("" if status == 0 else f"; the second process failed ({status}): the tests compile what it left"))
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(_SRC))
    raise SystemExit(main(sys.argv[1:]))
