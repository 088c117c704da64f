"""The per-pixel gather (pipeline/attribute_planes.py): each sample's normal and point are
where the pixel centre's ray meets the surface, computed again here from the geometry in
float64; the keys group triangles exactly where the normals are affine; ill-conditioned
planes fall back to the raster's own interpolation; nothing the gather writes is ever
non-finite."""
import numpy as np
import pytest
from hypothesis import assume, given, settings, strategies as st

from shadelab import Renderer, Scene
from shadelab.pipeline import FrameRequest
from shadelab.errors import SceneError
from shadelab.pipeline.attribute_planes import (GATHER, PLANE_COLS, AttributePlanes, attribute_planes, gather_span,
                                                gathered, plane_keys)
from shadelab.pipeline.setup import ORIG, WREF
from shadelab.pipeline.shade_pass import Surface, original_barycentrics, single_frame
from shadelab.pipeline.vertex_stage import transform_directions
from shadelab.solid import body_of, mesh_of

SMALL = {"render.width": 64, "render.height": 48}


def ray_hits(frame, drawn, ys, xs):
    """Per sample (ys[i], xs[i]) of a frame drawn as ``drawn``: (world point where the
    ray through the pixel centre meets the plane of the original triangle seen there,
    that triangle's vertex normals interpolated there, renormalised and negated on a
    back face, and the sample's side and clipping kind). float64 throughout, from the
    inverse of the frame's clip matrix: nothing of the raster or the gather."""
    width, height = frame.samples
    vis, setup, tris = drawn.vis, drawn.setup, frame.mesh.mesh.triangles
    t = vis.tri[ys, xs]
    o, wref = setup.tri_i[t, ORIG].astype(np.int64), setup.tri_i[t, WREF]
    sign = np.where(o < 0, -1.0, 1.0)
    orig = np.where(o < 0, -1 - o, o)
    x_ndc, y_ndc = 2.0 * (xs + 0.5) / width - 1.0, 1.0 - 2.0 * (ys + 0.5) / height
    world_from_clip = np.linalg.inv(frame.clip_from_world)
    ends = []
    for z in (-1.0, 1.0):
        h = np.stack([x_ndc, y_ndc, np.full_like(x_ndc, z), np.ones_like(x_ndc)], axis=1) @ world_from_clip.T
        ends.append(h[:, :3] / h[:, 3:])
    a, b = ends
    v = tris[orig]
    p0, p1, p2 = (drawn.p_world[v[:, k]] for k in range(3))
    plane_n = np.cross(p1 - p0, p2 - p0)
    s = np.einsum("ij,ij->i", p0 - a, plane_n) / np.einsum("ij,ij->i", b - a, plane_n)
    hit = a + s[:, None] * (b - a)

    def area(u, v_, w):
        return np.einsum("ij,ij->i", np.cross(v_ - u, w - u), plane_n)

    total = area(p0, p1, p2)
    q = np.stack([area(hit, p1, p2), area(p0, hit, p2), area(p0, p1, hit)], axis=1) / total[:, None]
    n = np.einsum("ik,ikc->ic", q, drawn.n_world[v])
    n = sign[:, None] * n / np.linalg.norm(n, axis=1, keepdims=True)
    return hit, n, sign, np.where(wref >= 0, "clipped", wref.astype(str))


class _Drawn:
    """The renderer's last frame as ray_hits reads it."""

    def __init__(self, renderer):
        self.vis, self.setup = renderer.framebuffer.vis, renderer.drawn.setup
        self.p_world, self.n_world = renderer.drawn.p_world, renderer.drawn.n_world


@pytest.mark.parametrize("changes", [
    {},
    {"render.side_interpolation": "triangle"},  # a key per side triangle
    {"camera.distance": 0.4, "render.cull": False},  # the eye inside: the near plane clips, inner faces seen
    {"camera.distance": 0.6},  # the near plane clips the outer faces
    {"camera.projection": "orthographic"},
    {"object.rotation": [90.0, 0.0, 0.0], "tessellation.segments": 256},  # a cap nearly edge-on, slivers
])
def test_the_gather_is_where_the_pixel_ray_meets_the_surface(changes):
    """Read back through the float buffers (which run the shading pass's gather): at
    every covered pixel, the normal and point are the exact ray-plane values within
    float32's rounding."""
    r = Renderer()
    frame = r.frame_for(Scene.default().updated({**SMALL, **changes}))
    b = r.render_frame(frame, FrameRequest(buffers=True)).buffers
    ys, xs = np.nonzero(r.framebuffer.vis_tri >= 0)
    assert len(ys) > 200
    hit, n, sign, kind = ray_hits(frame, _Drawn(r), ys, xs)
    assert np.abs(b["normal"][ys, xs] - n).max() < 2e-6
    space = single_frame(frame.shader, r.drawn.p_world)  # the float32 pass's frame: its unit is this
    reach = 1.0 / space.scale
    assert np.abs(b["position"][ys, xs] - hit).max() < 1e-6 * reach
    # Not vacuous: clipped triangles, and the inner faces (back faces) were sampled.
    if "camera.distance" in changes:
        assert "clipped" in set(kind)
    assert (-1.0 in set(sign)) == (changes.get("render.cull") is False)


@pytest.mark.slow  # seconds of work: left out of `make test-fast`
@settings(max_examples=25, deadline=None)
@given(a=st.floats(0.3, 3.0), b=st.floats(0.3, 3.0), height=st.floats(0.5, 4.0),
       plane=st.tuples(st.floats(-0.5, 0.5), st.floats(-0.5, 0.5), st.just(1.0), st.floats(-0.9, -0.1)))
def test_keys_group_a_polygon_exactly_where_its_normals_are_affine(a, b, height, plane):
    """With the weighted normals (side interpolation "generatrix"), every polygon is one
    key; with the unit normals, a polygon stays one key exactly where its vertex normals
    are all equal (the caps), and each side polygon, whose rulings' normals differ, is a
    key per triangle; each key's representative is one of its triangles."""
    try:
        scene = Scene.default().updated({"body.a": a, "body.b": b, "body.height": height,
                                         "body.plane": [plane[0], plane[1], plane[2], plane[3] * height]})
        mesh = mesh_of(scene, body_of(scene))
    except SceneError:  # a plane that leaves no body: not this test's concern
        assume(False)
    n_polys = len(mesh.polygon_offsets) - 1
    weighted = plane_keys(mesh, mesh.interpolation_normals)
    assert len(weighted.representative) == n_polys
    assert (weighted.key[weighted.representative] == np.arange(n_polys)).all()
    assert len(np.unique(weighted.key)) == n_polys
    assert all(len(set(weighted.key[mesh.triangle_polygon == k])) == 1 for k in range(n_polys))
    unit = plane_keys(mesh, mesh.normals)
    assert (unit.key[unit.representative] == np.arange(len(unit.representative))).all()
    for k, polygon in enumerate(mesh.polygons):
        own = mesh.triangle_polygon == k
        flat = np.ptp(mesh.normals[polygon], axis=0).max() < 1e-12
        assert len(set(unit.key[own])) == (1 if flat else own.sum()), k


def _planes_of(r, frame, p_clip=None):
    drawn = r.drawn
    data = frame.mesh
    surface = Surface(data.mesh.triangles, data.mesh.triangle_polygon, drawn.p_world, drawn.n_world,
                      transform_directions(frame.world_from_model, data.polygon_normals),
                      np.zeros((2, 1, 3)), np.zeros((2, 1, 3)))
    space = single_frame(frame.shader, drawn.p_world)
    keys = data.plane_keys(frame.settings.weighted_side_normals)
    width, height = frame.samples
    planes = attribute_planes(drawn.setup, surface, keys, drawn.p_clip if p_clip is None else p_clip, space,
                              width, height)
    return planes, space, keys


def _gather_all(vis, planes):
    """{(y, x): (normal, point)} of every covered sample, through gather_span."""
    scratch, out = gathered(), {}
    for y in range(vis.tri.shape[0]):
        x, last = int(vis.spans[y, 0]), int(vis.spans[y, 1])
        while x <= last:
            count, x = gather_span(vis, planes, y, x, last, scratch)
            for i in range(count):
                out[y, int(scratch.columns[i])] = (scratch.normals[:, i].copy(), scratch.points[:, i].copy())
    return out


@pytest.mark.parametrize("changes", [{}, {"camera.distance": 0.6}])  # the second clips the triangles seen
def test_ill_conditioned_planes_fall_back_to_the_rasters_interpolation(changes):
    """Where a key's representative triangle is degenerate in window space (here made so:
    its three vertices given one clip position), each of the key's set-up triangles gets
    planes of its own: the raster's perspective-correct barycentric interpolation
    (original_barycentrics, from the raster's edge functions at the sample), clipped triangles
    included; the other keys keep their shared planes."""
    r = Renderer()
    frame = r.frame_for(Scene.default().updated({"render.width": 160, "render.height": 120, **changes}))
    r.render_frame(frame)
    vis, setup, tris = r.framebuffer.vis, r.drawn.setup, frame.mesh.mesh.triangles
    planes, space, keys = _planes_of(r, frame)
    seen = vis.tri[vis.tri >= 0]
    orig = setup.tri_i[seen, ORIG]
    orig = np.where(orig < 0, -1 - orig, orig)
    # The key seen at the most samples, with more than one set-up triangle on screen.
    counts = np.bincount(keys.key[orig])
    key = int(np.argmax(counts))
    rep = int(keys.representative[key])
    p_clip = r.drawn.p_clip.copy()
    p_clip[tris[rep]] = p_clip[tris[rep][0]]
    fallback, _, _ = _planes_of(r, frame, p_clip)
    got = _gather_all(vis, fallback)
    shared = _gather_all(vis, planes)
    # Keys whose own representative shares a moved vertex change too: left out below.
    touched = np.isin(tris[keys.representative], tris[rep]).any(axis=1)
    ys, xs = np.nonzero(vis.tri >= 0)
    on_key, elsewhere, clipped = 0, 0, 0
    for y, x in zip(ys, xs):
        t = int(vis.tri[y, x])
        o = int(setup.tri_i[t, ORIG])
        sign, orig_t = (1.0, o) if o >= 0 else (-1.0, -1 - o)
        n_got, p_got = got[y, x]
        if keys.key[orig_t] == key:
            on_key += 1
            clipped += int(setup.tri_i[t, WREF] >= 0)
            q = np.asarray(original_barycentrics(setup, t, x, y))
            n = sign * (q @ r.drawn.n_world[tris[orig_t]])
            p = (q @ r.drawn.p_world[tris[orig_t]] - space.origin) * space.scale
            assert np.abs(n_got - n / np.linalg.norm(n)).max() < 2e-6
            assert np.abs(p_got - p).max() < 1e-6
        elif not touched[keys.key[orig_t]]:
            elsewhere += 1
            assert np.array_equal(n_got, shared[y, x][0]) and np.array_equal(p_got, shared[y, x][1])
    assert on_key > 50 and elsewhere > 50
    assert (clipped > 0) == bool(changes)  # not vacuous: clipped triangles fell back too
    assert len(fallback.planes) > len(planes.planes)  # rows of their own


@pytest.mark.slow  # seconds of work: left out of `make test-fast`
@settings(max_examples=60, deadline=None)
@given(rows=st.lists(st.lists(st.one_of(st.floats(allow_nan=False, allow_infinity=False),
                                        st.sampled_from([0.0, 1e300, -1e300, 1e-300])),
                              min_size=PLANE_COLS - 6, max_size=PLANE_COLS - 6), min_size=1, max_size=3),
       y=st.integers(0, 3))
def test_the_gather_writes_only_finite_values_whatever_the_planes_hold(rows, y):
    """Planes holding anything finite (extreme, zero, of any sign; ill-conditioned ones
    could): every gathered normal is finite and unit or the face's normal, every point
    within the clamp, on samples spanning more than one gather."""
    from shadelab.pipeline.framebuffer import VisBuffer

    width = GATHER + 300
    vis = VisBuffer.cleared(4, width)
    k = len(rows)
    vis.tri[y] = np.arange(width) % (3 * k) // 3  # runs of 3 on each row of the table
    vis.spans[y] = 0, width - 1
    table = np.zeros((k, PLANE_COLS))
    table[:, :PLANE_COLS - 6] = rows
    table[:, PLANE_COLS - 6:PLANE_COLS - 3] = (0.0, 0.0, 1.0)  # the face normal
    planes = AttributePlanes(np.arange(k, dtype=np.int32), table)
    got = _gather_all(vis, planes)
    assert len(got) == width
    for n, p in got.values():
        assert np.isfinite(n).all() and np.isfinite(p).all()
        assert abs(np.linalg.norm(n) - 1.0) < 1e-6
        assert np.abs(p).max() <= 4.0
