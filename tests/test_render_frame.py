"""The one way in: every door to the pipeline gives what render_frame gives for the same
frame (the image, a tile or strip, the float buffers, a term view, the probe, the viewer's
refinement strips); and the output is byte-identical across thread counts and runs."""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from shadelab import Scene
from shadelab.pipeline import FrameRequest, Renderer, render_frame
from shadelab.pipeline.buffers import BUFFER_KEYS, FLAG_KEYS, encode_colour, encode_view
from shadelab.pipeline.term_views import term_view
from shadelab.probe import probe_pixel

SMALL = {"render.width": 72, "render.height": 54, "tessellation.segments": 24}
SCENES = {
    "colour": {},
    "gouraud": {"render.shading": "gouraud", "material.model": "phong"},
    "flat_ssaa": {"render.shading": "flat", "render.ssaa": 2, "render.mode": "shaded_edges"},
    "term_view": {"render.show": "n_dot_l"},
    "term_view_log": {"render.show": "S", "render.legend": True},
}


def scene_of(name):
    return Scene.default().updated({**SMALL, **SCENES[name]})


@pytest.fixture(scope="module")
def renderer():
    return Renderer()


def equal_buffers(a: dict, b: dict) -> bool:
    return set(a) == set(b) == set(BUFFER_KEYS) | set(FLAG_KEYS) and all(np.array_equal(a[k], b[k]) for k in a)


@pytest.mark.parametrize("name", list(SCENES))
def test_render_is_render_frames_image(renderer, name):
    scene = scene_of(name)
    image = renderer.render(scene)
    want = render_frame(renderer.frame_for(scene)).image  # a Renderer of its own
    assert image.shape == (54, 72, 3) and np.array_equal(image, want)
    assert image.std() > 0  # not a blank frame


@pytest.mark.parametrize("name", list(SCENES))
def test_a_tile_is_render_frames_tile_and_the_whole_frames_part(renderer, name):
    """A strip of a term-view scene is the term view (its ranges the whole frame's), cut
    exactly; a strip of a colour frame is that part of the frame, up to the tile
    projection's rounding (as tests/test_viewer_refine.py allows)."""
    scene = scene_of(name)
    tile = (0, 16, 72, 40)
    strip = renderer.render_tile(scene, 72, 54, tile)
    frame = renderer.frame_for(scene)
    assert np.array_equal(strip, renderer.render_frame(frame, FrameRequest(tile=tile)).image)
    whole = renderer.render_frame(frame).image[16:40]
    diff = np.abs(strip.astype(int) - whole).max(axis=2)
    if frame.settings.show != "colour":
        assert np.array_equal(strip, whole)
    else:
        assert diff.max() <= 1 and (diff == 0).mean() > 0.99


@pytest.mark.parametrize("name", ["colour", "gouraud", "flat_ssaa", "term_view"])
def test_the_buffers_are_render_frames_buffers(renderer, name):
    scene = scene_of(name)
    b = renderer.render_buffers(scene)
    result = render_frame(renderer.frame_for(scene), FrameRequest(buffers=True))
    assert equal_buffers(b, result.buffers)
    # The colour image they were read from is their encoded colour (one sample per pixel;
    # shaded mode: edges are drawn over the image, not into the buffers).
    settings = result.frame.settings
    if settings.mode == "shaded":
        assert np.array_equal(result.colour_image, encode_colour(b["colour"], b["mask"], settings))


@pytest.mark.parametrize("name", ["term_view", "term_view_log"])
def test_a_term_view_is_its_map_of_the_colour_frames_buffers(renderer, name):
    """The term view of a scene is the view of the buffers of the same scene drawn in
    colour: one pass, read back, mapped (term_views.py), never a second renderer path."""
    scene = scene_of(name)
    result = renderer.render_frame(renderer.frame_for(scene))
    colour_scene = scene.updated({"render.show": "colour"})
    b = renderer.render_buffers(colour_scene)
    settings = result.frame.settings
    view, legend = term_view(b, settings.show, settings.show_scale, settings.background, "cook_torrance", 1.0)
    assert legend == result.legend
    if not settings.legend:
        assert np.array_equal(result.image, encode_view(view))
    else:  # the legend burnt in covers part of the frame; the rest is the view
        changed = np.any(result.image != encode_view(view), axis=2)
        assert changed.any() and not changed.all()


def test_the_probe_is_render_frames_buffers_at_the_pixel(renderer):
    scene = scene_of("gouraud")
    frame = renderer.frame_for(scene)
    result = render_frame(frame, FrameRequest(buffers=True))
    ys, xs = np.nonzero(result.buffers["mask"])
    x, y = int(xs[len(xs) // 2]), int(ys[len(ys) // 2])
    record, probed = probe_pixel(renderer, frame, x, y)
    assert equal_buffers(probed.buffers, result.buffers)
    assert record["triangle"] == int(result.buffers["triangle"][y, x])
    assert record["colour_8bit"] == result.colour_image[y, x].tolist()


@pytest.mark.parametrize("name", ["colour", "term_view"])
def test_the_viewers_refinement_is_render_frames_supersampled_frame(qtbot, name):
    """viewer/render_worker.py draws a refinement strip by strip through render_frame:
    the strips make the k x k frame (a term view: the view itself, one sample per pixel)."""
    from shadelab.viewer.render_worker import RenderRequest, RenderWorker

    worker = RenderWorker()
    scene = scene_of(name)
    request = RenderRequest(1, scene, 72, 300, 0.0, False, samples=2)  # 300 rows: three strips
    refined = worker._refine(request)
    frame = worker.renderer.frame_for(scene.updated({"render.ssaa": 2}), 72, 300)
    whole = render_frame(frame).image
    diff = np.abs(refined.astype(int) - whole).max(axis=2)
    assert refined.shape == (300, 72, 3) and diff.max() <= 1 and (diff == 0).mean() > 0.99
    if name == "term_view":
        assert np.array_equal(refined, whole)


_BYTES = r"""
import hashlib, io, json, sys
import numba
from shadelab.cli import main
runs = []
for threads in map(int, sys.argv[2:]):  # numba.set_num_threads: up to NUMBA_NUM_THREADS, between frames
    numba.set_num_threads(threads)
    out = {"threads": numba.get_num_threads()}
    for kind in ("png", "npz"):
        path = f"{sys.argv[1]}-{threads}.{kind}"
        assert main(["render", "-o", path, "--set", "render.width=96", "--set", "render.height=72",
                     "--set", "tessellation.segments=48", "--set", "render.ssaa=2"]) == 0
        out[kind] = hashlib.sha256(open(path, "rb").read()).hexdigest()
    runs.append(out)
print(json.dumps(runs))
"""


@pytest.mark.slow
def test_png_and_npz_are_byte_identical_across_thread_counts_and_runs(tmp_path):
    """Four frames at 1, 4, 2 and 2 threads in three processes: NUMBA_NUM_THREADS=1, then
    4 (that process draws at 4 threads, then at 2 by numba.set_num_threads, over
    work_queue's launches sized for 4), then 2; the two frames at 2 threads are in
    different processes (another hash seed, other addresses), as a second run is."""
    src = str(Path(__file__).resolve().parents[1] / "src")
    seen = []
    for i, (most, threads) in enumerate(((1, [1]), (4, [4, 2]), (2, [2]))):
        env = dict(os.environ, NUMBA_NUM_THREADS=str(most), PYTHONPATH=src)
        r = subprocess.run([sys.executable, "-c", _BYTES, str(tmp_path / f"run{i}"), *map(str, threads)], env=env,
                           capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, r.stderr
        seen += json.loads(r.stdout.strip().splitlines()[-1])
    assert [s["threads"] for s in seen] == [1, 4, 2, 2]  # the thread counts took effect
    assert len({s["png"] for s in seen}) == 1 and len({s["npz"] for s in seen}) == 1
    assert seen[0]["png"] != seen[0]["npz"]


def test_renderers_share_a_bodys_polyhedron_and_a_changed_body_is_made_anew(tmp_path):
    """Renderer.mesh_for keeps the last polyhedra of the process (renderer._MESHES): the same
    body and accuracy is the same MeshData in any renderer; another accuracy, shape or
    body is tessellated again, equal to a fresh tessellation; a mesh file is read again."""
    import trimesh

    from shadelab.pipeline.vertex_stage import MeshData
    from shadelab.solid import body_of, mesh_of

    base = Scene.default().updated({"tessellation.segments": 24})
    first = Renderer().mesh_for(base)
    assert Renderer().mesh_for(base) is first
    for changes in ({"tessellation.segments": 25}, {"body.a": 1.3}, {"body.preset": "prism"}):
        other = base.updated(changes)
        got = Renderer().mesh_for(other)
        body = body_of(other)
        fresh = MeshData.of(mesh_of(other, body), body.centre())
        assert got is not first and got.mesh.positions.shape == fresh.mesh.positions.shape
        for name in ("polygon_normals", "polygon_centroids", "edges", "centre"):
            assert np.array_equal(getattr(got, name), getattr(fresh, name)), (changes, name)
        assert np.array_equal(got.mesh.positions, fresh.mesh.positions)
    path = tmp_path / "box.obj"
    trimesh.creation.box(extents=(1.0, 1.0, 1.0)).export(path)
    scene = Scene.default().updated({"body.kind": "mesh", "body.file": str(path)})
    small = Renderer().mesh_for(scene).radius
    trimesh.creation.box(extents=(2.0, 2.0, 2.0)).export(path)
    assert Renderer().mesh_for(scene).radius == pytest.approx(2 * small)
