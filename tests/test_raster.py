"""Clipping, the fill rule, depth and perspective-correct interpolation, driven through
the pipeline's own stages with triangles made here."""
import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, strategies as st

from shadelab.pipeline.framebuffer import VisBuffer
from shadelab.pipeline.raster import band_layout, raster_bands, screen_barycentrics
from shadelab.pipeline.setup import (GUARD, ROW_HI, ROW_LO, SUB, X0, Y0, X1, Y1, X2, Y2, Z0, Z1, Z2, Bands,
                                     bin_triangles, setup_triangles)


def rasterize(p_clip, tris, width, height, cull=False):
    """Run set-up, binning and raster; returns (vis_tri (H, W), depth, tri_i)."""
    setup = setup_triangles(np.asarray(p_clip, float), np.asarray(tris, np.int64), width, height, cull)
    band, order = band_layout(height, 2)
    starts, entries = bin_triangles(setup.tri_i, band, len(order))
    buffers = VisBuffer.cleared(height, width)
    raster_bands(setup, Bands(starts, entries, band, order), buffers)
    return buffers.tri, buffers.depth, setup.tri_i


def ndc_from_window(x, y, w, h):
    return 2 * x / w - 1, 1 - 2 * y / h


def coverage_count(polys_window, width, height):
    """Per-pixel count of triangles covering it, rasterising each triangle on its own."""
    count = np.zeros((height, width), np.int32)
    for tri in polys_window:
        p = [(*ndc_from_window(x, y, width, height), 0.0, 1.0) for x, y in tri]
        vis, _, _ = rasterize(p, [[0, 1, 2]], width, height)
        count += vis >= 0
    return count


def inside_convex(poly, px, py):
    """Exact: strictly inside (1), on the boundary (0) or outside (-1) of a convex polygon."""
    signs = []
    for (ax, ay), (bx, by) in zip(poly, poly[1:] + poly[:1]):
        signs.append((bx - ax) * (py - ay) - (by - ay) * (px - ax))
    if all(s > 0 for s in signs) or all(s < 0 for s in signs):
        return 1
    if all(s >= 0 for s in signs) or all(s <= 0 for s in signs):
        return 0
    return -1


def fan(centre, ring):
    return [(centre, ring[k], ring[(k + 1) % len(ring)]) for k in range(len(ring))]


def check_fan(centre, ring, width, height):
    count = coverage_count(fan(centre, ring), width, height)
    assert count.max() <= 1, "a pixel was drawn twice"
    for y in range(height):
        for x in range(width):
            where = inside_convex(ring, Fraction(2 * x + 1, 2), Fraction(2 * y + 1, 2))
            if where == 1:
                assert count[y, x] == 1, f"crack at pixel ({x}, {y})"
            elif where == -1:
                assert count[y, x] == 0


@pytest.mark.slow  # seconds of work: left out of `make test-fast`
def test_fan_with_edges_through_pixel_centres_covers_each_pixel_once():
    # Centre and ring on pixel centres: every spoke passes through many pixel centres.
    c = (16.5, 16.5)
    ring = [(16.5 + 12 * math.cos(a), 16.5 + 12 * math.sin(a)) for a in np.arange(16) * math.pi / 8]
    ring = [(round(x - 0.5) + 0.5, round(y - 0.5) + 0.5) for x, y in ring]
    check_fan(c, [(Fraction(x), Fraction(y)) for x, y in ring], 33, 33)


@pytest.mark.slow  # seconds of work: left out of `make test-fast`
@given(st.integers(3, 40), st.floats(0, 1), st.floats(0, 1), st.integers(0, 2 ** 16))
def test_random_fans_cover_each_pixel_once(n, cx, cy, seed):
    rng = np.random.default_rng(seed)
    width = height = 24
    centre = (8 + 8 * cx, 8 + 8 * cy)
    angles = np.sort(rng.uniform(0, 2 * math.pi, n))
    if np.max(np.diff(np.append(angles, angles[0] + 2 * math.pi))) >= math.pi:
        angles = np.linspace(0, 2 * math.pi, n, endpoint=False) + rng.uniform(0, 0.1)
    radius = rng.uniform(4, 14, n)
    # Snap to the 1/256 grid so the exact reference sees the same vertices as the rasterizer.
    snap = lambda v: Fraction(round(v * SUB), SUB)
    ring = [(snap(centre[0] + r * math.cos(a)), snap(centre[1] + r * math.sin(a))) for a, r in zip(angles, radius)]
    c = (snap(centre[0]), snap(centre[1]))
    # The ring is not convex in general: check the star-shaped fan against its own triangles.
    count = coverage_count(fan(c, ring), width, height)
    assert count.max() <= 1
    for tri in fan(c, ring):
        # Only the pixel centres within the triangle's bounding box can be inside it.
        half = Fraction(1, 2)
        xs, ys = [v[0] for v in tri], [v[1] for v in tri]
        x_range = range(max(0, math.floor(min(xs) - half)), min(width, math.ceil(max(xs) - half) + 1))
        for y in range(max(0, math.floor(min(ys) - half)), min(height, math.ceil(max(ys) - half) + 1)):
            for x in x_range:
                if inside_convex(list(tri), Fraction(2 * x + 1, 2), Fraction(2 * y + 1, 2)) == 1:
                    assert count[y, x] == 1


def test_top_left_rule_on_a_pixel_aligned_square():
    # Two triangles of the square [2, 6] x [2, 6] (window units; pixel centres at +0.5):
    # centres 2.5 .. 5.5 are inside; the square's edges pass between pixel centres.
    sq = [(Fraction(2), Fraction(2)), (Fraction(6), Fraction(2)), (Fraction(6), Fraction(6)), (Fraction(2), Fraction(6))]
    count = coverage_count([(sq[0], sq[1], sq[2]), (sq[0], sq[2], sq[3])], 8, 8)
    assert count.sum() == 16 and count[2:6, 2:6].min() == 1
    # A square whose edges run through pixel centres: [2.5, 6.5]^2 owns its top and left edges only.
    sq = [(Fraction(5, 2), Fraction(5, 2)), (Fraction(13, 2), Fraction(5, 2)),
          (Fraction(13, 2), Fraction(13, 2)), (Fraction(5, 2), Fraction(13, 2))]
    count = coverage_count([(sq[0], sq[1], sq[2]), (sq[0], sq[2], sq[3])], 10, 10)
    assert count.max() == 1
    ys, xs = np.nonzero(count)
    assert (xs.min(), xs.max(), ys.min(), ys.max()) == (2, 5, 2, 5)  # row 2 and column 2 are top and left


def test_depth_test_keeps_the_nearest_in_any_order():
    # Two overlapping triangles at different depths, submitted in both orders.
    near = [(-0.9, -0.9, -0.5, 1), (0.9, -0.9, -0.5, 1), (0, 0.9, -0.5, 1)]
    far = [(-0.9, 0.9, 0.5, 1), (-0.9, -0.9, 0.5, 1), (0.9, 0.0, 0.5, 1)]
    a, da, _ = rasterize(near + far, [[0, 1, 2], [3, 4, 5]], 32, 32)
    b, db, _ = rasterize(far + near, [[3, 4, 5], [0, 1, 2]], 32, 32)
    assert np.array_equal(da, db)
    assert np.allclose(da[a >= 0][da[a >= 0] < 0.5], 0.25)  # z_ndc -0.5 -> window 0.25


def test_triangles_wholly_outside_are_dropped_early():
    outside = [(-3, -3, 0, 1), (-2, -3, 0, 1), (-3, -2, 0, 1)]  # left of the viewport, inside the guard band
    behind = [(0, 0, -2, 1), (1, 0, -2, 1), (0, 1, -2, 1)]    # in front of the near plane: z < -w
    tri_i = setup_triangles(np.array(outside + behind, float), np.array([[0, 1, 2], [3, 4, 5]]), 16, 16, False).tri_i
    assert (tri_i[:, ROW_LO] > tri_i[:, ROW_HI]).all()
    assert len(tri_i) <= 1  # the behind one never got a slot


def test_straddling_the_near_plane_and_the_eye():
    # A triangle from in front of the eye to behind it (w < 0): clipped, finite, drawn.
    p = np.array([(-0.5, -0.5, 0.0, 1.0), (0.5, -0.5, 0.0, 1.0), (0.0, 0.5, 3.0, -2.0)])
    vis, depth, tri_i = rasterize(p, [[0, 1, 2]], 32, 32)
    assert (vis >= 0).any()
    assert np.isfinite(depth).all() and depth[vis >= 0].max() <= 1.0
    # Clipped coordinates stay inside the guard band.
    used = tri_i[tri_i[:, ROW_LO] <= tri_i[:, ROW_HI]]
    assert np.abs(used[:, :6]).max() <= (GUARD + 1) * 32 * SUB


def test_shared_edge_cut_by_the_near_plane_has_no_crack():
    # Two triangles sharing an edge that crosses the near plane.
    p = np.array([(-0.8, -0.8, -0.2, 1.0), (0.8, 0.8, -3.0, 1.0), (-0.8, 0.8, -0.2, 1.0), (0.8, -0.8, -0.2, 1.0)])
    a, _, _ = rasterize(p, [[0, 1, 2]], 40, 40)
    b, _, _ = rasterize(p, [[0, 3, 1]], 40, 40)
    both, _, _ = rasterize(p, [[0, 1, 2], [0, 3, 1]], 40, 40)
    assert not ((a >= 0) & (b >= 0)).any()
    assert ((a >= 0) | (b >= 0)).sum() == (both >= 0).sum()
    # Along every row the covered pixels form one run: no gap at the shared (clipped) edge.
    for row in (both >= 0):
        xs = np.nonzero(row)[0]
        if len(xs):
            assert xs.max() - xs.min() + 1 == len(xs)


def test_culling_drops_clockwise_triangles():
    ccw = [(-0.5, -0.5, 0, 1), (0.5, -0.5, 0, 1), (0, 0.5, 0, 1)]
    vis, _, _ = rasterize(ccw, [[0, 1, 2]], 16, 16, cull=True)
    assert (vis >= 0).any()
    vis, _, _ = rasterize(ccw, [[0, 2, 1]], 16, 16, cull=True)
    assert not (vis >= 0).any()
    vis, _, _ = rasterize(ccw, [[0, 2, 1]], 16, 16, cull=False)
    assert (vis >= 0).any()


def _random_triangles(rng, count):
    """count triangles of random depths, some partly off screen or behind the eye."""
    p = np.column_stack([rng.uniform(-1.6, 1.6, (3 * count, 2)), rng.uniform(-1.2, 1.2, 3 * count),
                         rng.uniform(0.3, 2.0, 3 * count)])
    p[:, :3] *= p[:, 3:]  # clip coordinates: x, y, z = ndc * w
    return p, np.arange(3 * count).reshape(count, 3)


@pytest.mark.slow  # seconds of work: left out of `make test-fast`
@given(st.integers(0, 2 ** 16), st.lists(st.integers(0, 12), min_size=2, max_size=5), st.integers(3, 40),
       st.integers(3, 40))
def test_buffers_reused_across_frames_hold_what_fresh_buffers_do(seed, counts, width, height):
    """The raster clears only the last frame's spans (VisBuffer): frame after frame into one
    VisBuffer, each frame's depth and visibility are those of a fresh buffer, and every
    drawn sample lies in its row's span."""
    rng = np.random.default_rng(seed)
    reused = VisBuffer.cleared(height, width)
    band, order = band_layout(height, 2)
    for count in counts:
        p, tris = _random_triangles(rng, count)
        setup = setup_triangles(p, tris, width, height, False)
        starts, entries = bin_triangles(setup.tri_i, band, len(order))
        fresh = VisBuffer.cleared(height, width)
        for buffers in (reused, fresh):
            raster_bands(setup, Bands(starts, entries, band, order), buffers)
        assert np.array_equal(reused.tri, fresh.tri)
        assert np.array_equal(reused.depth, fresh.depth)
        ys, xs = np.nonzero(reused.tri >= 0)
        assert (reused.spans[ys, 0] <= xs).all() and (xs <= reused.spans[ys, 1]).all()


@pytest.mark.slow  # seconds of work: left out of `make test-fast`
@given(st.integers(0, 2 ** 16), st.integers(1, 12), st.integers(3, 40), st.integers(3, 40))
def test_screen_barycentrics_locate_each_drawn_sample_and_give_its_depth(seed, count, width, height):
    """screen_barycentrics (which the raster keeps none of: the Gouraud pass and the float
    buffers ask it) at every drawn sample: in float64, by a linear solve of the sample's
    centre in the snapped window triangle, the same weights to 1e-9; inside the triangle;
    and the raster's stored depth is the window depth these weights interpolate."""
    rng = np.random.default_rng(seed)
    p, tris = _random_triangles(rng, count)
    setup = setup_triangles(p, tris, width, height, False)
    band, order = band_layout(height, 2)
    starts, entries = bin_triangles(setup.tri_i, band, len(order))
    vis = VisBuffer.cleared(height, width)
    raster_bands(setup, Bands(starts, entries, band, order), vis)
    for y, x in zip(*np.nonzero(vis.tri >= 0)):
        t = int(vis.tri[y, x])
        ti, tf = setup.tri_i[t].astype(float), setup.tri_f[t]
        v0, v1, v2 = (np.array([ti[a], ti[b]]) / SUB for a, b in ((X0, Y0), (X1, Y1), (X2, Y2)))
        expected = np.linalg.solve(np.column_stack([v1 - v0, v2 - v0]), np.array([x + 0.5, y + 0.5]) - v0)
        l1, l2 = screen_barycentrics(setup.tri_i, t, x, y)
        assert np.allclose([l1, l2], expected, rtol=0, atol=1e-9)
        assert min(l1, l2, 1.0 - l1 - l2) >= -1e-9
        z = tf[Z0] + l1 * (tf[Z1] - tf[Z0]) + l2 * (tf[Z2] - tf[Z0])
        assert abs(float(vis.depth[y, x]) - z) <= 1e-6 * max(1.0, abs(z))
