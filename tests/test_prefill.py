"""The companion process that compiles a cold first frame's per-pixel shading while the
viewer compiles the rest (jit/companion.py, pipeline/prefill.py)."""
import json

import pytest
from numba import typeof

from shadelab import Scene
from shadelab.jit.companion import Companion, kernel_name
from shadelab.jit.entry_points import entry_name
from shadelab.pipeline import Renderer, draw
from shadelab.pipeline.prefill import claims, compile_steps, raster_arguments, shading_arguments
from shadelab.pipeline.raster import raster_bands, rasterize_bands
from shadelab.pipeline.shade_pass import shade_chunks_plain, shade_per_pixel
from shadelab.shading.models import kernel_key

from cold_cache import first_frames_into_an_empty_cache


@pytest.mark.parametrize("changes", [{}, {"render.srgb": True}, {"render.ssaa": 2},
                                     {"material.model": "lambert", "render.tonemap": "aces"}])
def test_the_prefill_passes_the_types_a_real_frame_passes(monkeypatch, changes):
    """What the companion compiles is what the frame then loads: the pass's argument types
    (numba specialises on them) are those of draw.py's real call, in direct and float
    targets alike; only the entry point's address (an int64) differs by key."""
    seen = {}
    real = draw.call_fast

    def spy(kernel, *args):
        seen.setdefault(kernel, []).append(tuple(typeof(a) for a in args))
        return real(kernel, *args)

    def spy_shading(*args):
        seen.setdefault(shade_per_pixel, []).append(tuple(typeof(a) for a in args))
        return shade_per_pixel(*args)

    def spy_raster(*args):
        seen.setdefault(raster_bands, []).append(tuple(typeof(a) for a in args))
        return raster_bands(*args)

    monkeypatch.setattr(draw, "call_fast", spy)
    monkeypatch.setattr(draw, "shade_per_pixel", spy_shading)
    monkeypatch.setattr(draw, "raster_bands", spy_raster)
    scene = Scene.default().updated(changes)
    Renderer().render(scene, 8, 6)
    assert seen[shade_per_pixel] == [tuple(typeof(a) for a in shading_arguments(kernel_key(scene.material())))]
    assert seen[raster_bands] == [tuple(typeof(a) for a in raster_arguments())]


def test_the_claims_name_the_kernels_the_frame_waits_at():
    key = kernel_key(Scene.default().material())
    assert claims(key) == ["shadelab.pipeline.raster.rasterize_bands",
                           "shadelab.pipeline.shade_pass.shade_chunks_plain", f"entry lit {key}"]
    assert claims(key) == [kernel_name(rasterize_bands), kernel_name(shade_chunks_plain),
                           entry_name("lit", key)]
    # every claim is said "compiled" by one of the companion's steps, the raster first
    steps = compile_steps(key)
    assert sorted(n for names, _ in steps for n in names) == sorted(claims(key))
    assert steps[0][0] == [kernel_name(rasterize_bands)]


_SLOW_COMPANION = """
import pathlib, time
def main(argv):
    time.sleep(float(argv[0]))
    pathlib.Path(argv[1]).write_text("done")
    return 0
"""


def test_a_claimed_kernel_waits_for_the_companion_and_an_other_does_not(tmp_path, monkeypatch):
    (tmp_path / "slow_companion.py").write_text(_SLOW_COMPANION)
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))
    done = tmp_path / "done"
    c = Companion()
    assert c.start("slow_companion", ["1.0", str(done)], ["some.kernel"])
    assert not c.start("slow_companion", ["0", str(done)], ["other.kernel"])  # one a process
    c.wait_for("other.kernel")  # not claimed: no wait (the companion sleeps a second first)
    assert not done.exists() and c.returncode() is None
    c.wait_for("some.kernel")
    assert done.read_text() == "done" and c.returncode() == 0
    assert c.claimed() == frozenset()  # from now on this process compiles whatever it meets


_SAYS_THEN_SLEEPS = """
import time
def main(argv):
    print("compiled some.kernel", flush=True)
    time.sleep(60)
    return 0
"""


def test_a_kernel_the_companion_says_it_compiled_is_waited_for_no_longer(tmp_path, monkeypatch):
    (tmp_path / "says_companion.py").write_text(_SAYS_THEN_SLEEPS)
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))
    c = Companion()
    c.start("says_companion", [], ["some.kernel", "later.kernel"])
    try:
        c.wait_for("some.kernel")  # returns on the line, not at the exit a minute later
        assert c.returncode() is None
        assert c.claimed() == {"later.kernel"}  # the other claim stands while it runs
    finally:
        c.stop()
    assert c.returncode() is not None and c.claimed() == frozenset()


def test_a_companion_past_its_time_is_ended_and_frees_its_claims(tmp_path, monkeypatch):
    (tmp_path / "slow_companion.py").write_text(_SLOW_COMPANION)
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))
    c = Companion(wait_s=0.5)
    c.start("slow_companion", ["60", str(tmp_path / "done")], ["some.kernel"])
    c.wait_for("some.kernel")
    assert c.returncode() is not None and c.returncode() < 0  # killed, not finished
    assert c.claimed() == frozenset() and not (tmp_path / "done").exists()


# Kernels (and callees) of what the default first frame does not draw: the tone maps and
# the float store (shade_chunks, not shade_chunks_plain), clipping (_assemble, not
# _assemble_unclipped: nothing of the default scene reaches past the guard band or the
# near and far planes), the planes' fallback fit, the
# supersampled resolve, the other interpolations, the lines, the light marker.
_NOT_DRAWN = {"shade_chunks", "tone_map_rows", "_assemble", "_clip_polygon", "_fit_setup_triangle", "_own_rows",
              "_resolve_rows", "shade_interpolated_rows", "_draw_bands", "_line_windows", "_disc"}


@pytest.mark.slow  # two processes compile every kernel of a first frame into an empty cache
@pytest.mark.early(job=first_frames_into_an_empty_cache)
def test_the_frame_loads_what_the_companion_compiled(early):
    """In an empty kernel cache: the companion's work alone, then a first frame in a
    second process (tests/cold_cache.py's first step)."""
    prefill, frame = early["prefill"], early["frame"]
    assert prefill.returncode == 0, prefill.stderr
    assert frame.returncode == 0, frame.stderr
    out = json.loads(frame.stdout.strip().splitlines()[-1])
    assert not {"shade_chunks_plain", "gather_span", "rasterize_bands"} & set(out["compiled"])  # loaded
    assert out["entry_cache_hits"] == 1  # the row kernel's entry point too
    # the rest it compiled itself
    assert {"_vertex_stage", "_assemble_unclipped", "bin_triangles", "_solve_rows"} <= set(out["compiled"])
    # Between them the two compiled only what the frame draws (the names are those the
    # kernels really have: the companion compiled the plain pass, the frame the solve).
    companion = set(json.loads(prefill.stdout.strip().splitlines()[-1])["compiled"])
    assert {"shade_chunks_plain", "gather_span", "rasterize_bands"} <= companion
    assert not {"_vertex_stage", "_assemble_unclipped", "bin_triangles", "_solve_rows"} & companion
    assert "_solve_key" in out["compiled"]
    assert not _NOT_DRAWN & (companion | set(out["compiled"]))
    # A cold first frame compiles no parallel launch (work_queue.py): every pass by the pool.
    assert not [name for name in set(out["compiled"]) | companion if name.endswith("__parallel")]
    assert {"_vertex_stage", "rasterize_bands", "shade_chunks_plain"} <= set(out["launches"])
    assert not any(out["launches"].values())
