"""Anti-aliased polygon edges: coverage of a one-pixel-wide line, partial levels, and lines
that stay hidden where the surface hides them."""
import math

import numpy as np
import pytest
from hypothesis import assume, example, given, strategies as st

from shadelab import Scene
from shadelab.pipeline.framebuffer import Target, VisBuffer
from shadelab.pipeline.lines import LineStyle, draw_lines

W, H = 64, 48


def _draw_one(xa, ya, xb, yb):
    """Coverage (H, W) of one segment between window points, drawn alone into black."""
    # Window -> clip with w = 1: x_ndc = 2x/W - 1, y_ndc = 1 - 2y/H.
    p_clip = np.array([[2 * xa / W - 1, 1 - 2 * ya / H, 0.0, 1.0], [2 * xb / W - 1, 1 - 2 * yb / H, 0.0, 1.0]])
    colour = np.zeros((H, W, 3), np.float32)
    depth = np.ones((H, W), np.float32)
    vis = np.full((H, W), -1, np.int32)
    empty_i = np.zeros((1, 10), np.int32)
    buffers = VisBuffer(depth, vis, np.tile([W, -1], (H, 1)))
    draw_lines(p_clip, np.array([[0, 1]]), np.full((1, 2), -1), LineStyle(1, False, 0.0, np.ones(3, np.float32)),
               buffers, empty_i, np.zeros(1, np.int64), Target(colour, np.zeros((1, 1, 3), np.uint8), False))
    return colour[..., 0].astype(float)


@pytest.mark.slow  # seconds of work: left out of `make test-fast`
@given(st.floats(0, 2 * math.pi), st.floats(8, 30), st.floats(20, 44), st.floats(14, 34))
@example(1.5, 29.0, 20.0, 16.2)  # steep and long, 1.7 pixels from the top
def test_a_line_covers_its_length_once(angle, length, cx, cy):
    """A one-pixel-wide segment well inside the frame: its coverage sums to its area (length
    x 1) whatever its angle and sub-pixel position, to within half a pixel's area that the
    two square ends can gain or lose; it never exceeds 1 anywhere, and takes intermediate
    values (it is anti-aliased)."""
    dx, dy = 0.5 * length * math.cos(angle), 0.5 * length * math.sin(angle)
    # Well inside: both ends and the line's width a pixel clear of the edges (a steep line
    # of length 30 about cy = 14 reaches y = -1, and the frame clips what lies outside).
    assume(all(1.5 <= x <= W - 1.5 for x in (cx - dx, cx + dx))
           and all(1.5 <= y <= H - 1.5 for y in (cy - dy, cy + dy)))
    cov = _draw_one(cx - dx, cy - dy, cx + dx, cy + dy)
    assert cov.max() <= 1.0 + 1e-6
    assert abs(cov.sum() - length) <= 0.5
    off_axis = abs(math.remainder(angle, math.pi / 2)) > 0.1  # a slanted line has no whole pixels to stay on
    partial = ((cov > 0.05) & (cov < 0.95)).sum()
    assert partial >= 0.5 * length or not off_axis


def test_an_axis_aligned_line_covers_its_pixels_by_area():
    cov = _draw_one(10.0, 20.5, 40.0, 20.5)  # the rectangle [10, 40] x [20, 21]
    assert np.allclose(cov[20, 10:40], 1.0) and cov.sum() == 30.0
    cov = _draw_one(10.5, 20.0, 40.25, 20.0)  # [10.5, 40.25] x [19.5, 20.5]
    assert np.allclose(cov[19:21, 11:40], 0.5)
    assert np.allclose(cov[19:21, 10], 0.25) and np.allclose(cov[19:21, 40], 0.125)


def _scene(mode):
    return Scene.default().updated({"tessellation.segments": 12, "render.width": 240, "render.height": 180,
                                    "render.mode": mode, "camera.distance": 3.5})


def _segment_distance(px, py, a, b):
    """(H, W) distance from pixel centres to the 2-D segment a-b."""
    d = b - a
    t = np.clip(((px - a[0]) * d[0] + (py - a[1]) * d[1]) / max(d @ d, 1e-12), 0, 1)
    return np.hypot(px - (a[0] + t * d[0]), py - (a[1] + t * d[1]))


def test_hidden_lines_stay_hidden_and_visible_ones_are_anti_aliased(renderer):
    """On the convex body an edge is visible exactly when one of its two faces faces the
    eye. Away from the visible edges' footprints (1.5 px: half the line's width plus the
    filter's reach), the hidden-line image is the background, exactly, even on the back
    edges that the wireframe draws there; on them, it has partial levels."""
    img = renderer.render(_scene("hidden_line")).astype(int)
    frame, data = renderer.frame, renderer.mesh_data
    covered = renderer.framebuffer.vis_tri >= 0
    m = frame.world_from_model
    p_world = renderer.mesh.positions @ m[:3, :3].T + m[:3, 3]
    clip = np.c_[p_world, np.ones(len(p_world))] @ frame.clip_from_world.T
    win = np.stack([(clip[:, 0] / clip[:, 3] + 1) / 2 * 240, (1 - clip[:, 1] / clip[:, 3]) / 2 * 180], axis=1)
    n_world = data.polygon_normals @ m[:3, :3].T
    centres = data.polygon_centroids @ m[:3, :3].T + m[:3, 3]
    facing = np.einsum("ij,ij->i", n_world, frame.camera.eye_world - centres) > 0
    py, px = np.mgrid[0:180, 0:240] + 0.5
    near_front = np.zeros((180, 240), bool)
    near_back = np.zeros((180, 240), bool)
    for (i, j), (f0, f1) in zip(data.edges, data.edge_faces):
        dist = _segment_distance(px, py, win[i], win[j])
        if facing[f0] or facing[f1]:
            near_front |= dist < 1.5
        else:
            near_back |= dist < 0.5
    bg = np.round(np.array(_scene("hidden_line")["render.background"]) * 255).astype(int)
    off = ~near_front
    assert (np.abs(img[off] - bg) == 0).all()
    hidden_back = near_back & off & covered
    assert hidden_back.sum() > 100
    wire = renderer.render(_scene("wireframe")).astype(int)
    assert (np.abs(wire[hidden_back] - bg).max(axis=1) > 20).mean() > 0.5  # the wireframe draws them there
    # Anti-aliased: many line pixels sit between the background (31) and the line (235).
    level = img[..., 1]
    line = near_front & (level > bg[1] + 2)
    partial = line & (level < 0.8 * 235)
    assert line.sum() > 500 and partial.sum() > 0.3 * line.sum()


def test_crowded_edges_near_a_silhouette_blend(renderer):
    """256 side edges: where they crowd at the silhouette, a hard line would paint every
    pixel it touches full black; here a pixel darkens by what the edges cover."""
    scene = Scene.default().updated({"tessellation.segments": 256, "render.width": 200, "render.height": 150,
                                     "render.mode": "shaded_edges", "camera.distance": 3.5})
    edges = renderer.render(scene).astype(float)
    shaded = renderer.render(scene.updated({"render.mode": "shaded"})).astype(float)
    body = renderer.framebuffer.vis_tri >= 0
    darkened = body & (shaded.sum(axis=2) > 60)
    ratio = edges.sum(axis=2)[darkened] / shaded.sum(axis=2)[darkened]
    assert ((ratio > 0.1) & (ratio < 0.9)).mean() > 0.3  # blended, neither untouched nor black
    assert (ratio < 0.02).mean() < 0.5


def test_a_line_of_no_polygon_is_depth_tested_alone_and_reads_no_polygon_table():
    """The light marker's guide line belongs to no polygon (faces -1) and comes with an
    empty polygon table. Behind the surface it is hidden, wherever the pixel's triangle
    is, and the table is never indexed (numba checks no bounds: a read past its end made
    the marker flicker with the memory there). Run as plain Python, which does check."""
    from shadelab.pipeline.lines import _visible
    from shadelab.pipeline.setup import ORIG, TRI_I_COLS

    depth = np.full((2, 2), 0.25, np.float32)
    tri = np.array([[0, 5], [-1, 7]], np.int32)  # triangle 7 is far past a table of one entry
    vis = VisBuffer(depth, tri, np.array([[0, 1], [0, 1]]))
    tri_i = np.zeros((8, TRI_I_COLS), np.int32)
    tri_i[:, ORIG] = np.arange(8)
    no_table = np.zeros(0, np.int64)
    for px, py in ((0, 0), (1, 0), (1, 1)):
        assert not _visible.py_func(px, py, 0.5, -1, -1, 0.0, vis, tri_i, no_table)  # behind: hidden
        assert _visible.py_func(px, py, 0.2, -1, -1, 0.0, vis, tri_i, no_table)  # in front: seen
    assert _visible.py_func(0, 1, 0.5, -1, -1, 0.0, vis, tri_i, no_table)  # no surface there
    # An edge of polygon 3 stays visible on its own polygon's triangle (the table is read).
    table = np.array([0, 0, 0, 0, 0, 3, 0, 9])
    assert _visible.py_func(1, 0, 0.5, 3, -1, 0.0, vis, tri_i, table)
    assert not _visible.py_func(1, 1, 0.5, 3, -1, 0.0, vis, tri_i, table)
