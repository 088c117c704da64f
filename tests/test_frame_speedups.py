"""What the per-frame speed-ups (docs/performance.md) must not change: the attribute planes
solved in parallel equal the serial solve bit for bit; the set-up from the vertex stage's
per-vertex projections equals the set-up that projects each triangle's vertices itself;
the numba face-normal transform is the rotation of the normals; the Material kept between
frames is always the one the scene's keys make."""
import math

import numpy as np
import pytest
from hypothesis import given, strategies as st

from shadelab import Renderer, Scene
from shadelab.pipeline import attribute_planes as ap
from shadelab.pipeline.draw import surface_of
from shadelab.pipeline.setup import ROW_HI, ROW_LO, setup_triangles
from shadelab.pipeline.shade_pass import per_pixel_inputs
from shadelab.pipeline.vertex_stage import transform_directions, vertex_stage

# A curved body: a polygon (and an attribute-plane key) per triangle, about 3,000 rows
# drawn, so that both the serial and the parallel solve have work.
ELLIPSOID = {"body.kind": "ellipsoid", "body.a": 1.0, "body.b": 0.6, "body.height": 1.6,
             "tessellation.tolerance": 1e-3, "render.width": 320, "render.height": 240,
             "object.rotation": [-30.0, 20.0, 10.0], "camera.distance": 3.5}


@pytest.fixture(scope="module")
def drawn_ellipsoid():
    r = Renderer()
    r.render(Scene.default().updated(ELLIPSOID))
    return r.last.frame, r.drawn


def test_parallel_and_serial_attribute_planes_are_identical(drawn_ellipsoid, monkeypatch):
    frame, drawn = drawn_ellipsoid
    surface = surface_of(frame, drawn)
    results = []
    for rows in (1, 10 ** 9):  # every solve parallel, then every solve serial
        monkeypatch.setattr(ap, "PARALLEL_ROWS", rows)
        results.append(per_pixel_inputs(frame, drawn, surface)[1])
    (par_row, par_planes, *_), (ser_row, ser_planes, *_) = results  # (then the normal field's arrays, None here)
    assert len(par_planes) > 2000  # the parallel path had rows to share out
    assert np.array_equal(par_row, ser_row)
    assert np.array_equal(par_planes, ser_planes)
    # One row per drawn set-up triangle of a curved body, none for the empty slots.
    tri_i = drawn.setup.tri_i
    drawn_slots = tri_i[:, ROW_LO] <= tri_i[:, ROW_HI]
    assert (par_row[~drawn_slots] == -1).all() and (par_row[drawn_slots] >= 0).all()


def test_setup_from_the_vertex_stage_equals_setup_on_its_own(drawn_ellipsoid):
    frame, _ = drawn_ellipsoid
    w, h = frame.samples
    data = frame.mesh
    p_world, p_clip, n_world, window = vertex_stage(frame.world_from_model, frame.clip_from_world,
                                                    data.mesh.positions, frame.vertex_normals, w, h)
    for cull in (True, False):
        given_window = setup_triangles(p_clip, data.mesh.triangles, w, h, cull, window)
        own = setup_triangles(p_clip, data.mesh.triangles, w, h, cull)
        used = own.tri_i[:, ROW_LO] <= own.tri_i[:, ROW_HI]
        assert used.any()
        assert np.array_equal(given_window.tri_i[:, ROW_LO] <= given_window.tri_i[:, ROW_HI], used)
        assert np.array_equal(given_window.tri_i[used], own.tri_i[used])
        assert np.array_equal(given_window.tri_f[used], own.tri_f[used])


@given(angles=st.tuples(*[st.floats(-180.0, 180.0)] * 3), scale=st.floats(1e-3, 1e3))
def test_face_normals_are_the_rotated_normals(angles, scale):
    from shadelab.linalg import Quaternion

    rotation = Quaternion.from_euler_xyz(angles).matrix3()
    m = np.eye(4)
    m[:3, :3] = scale * rotation
    rng = np.random.default_rng(7)
    d = rng.normal(size=(50, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    out = transform_directions(m, d)
    np.testing.assert_allclose(out, d @ rotation.T, atol=1e-14)  # scale cancels: unit in, unit out


def test_the_material_follows_the_scene_between_frames():
    r = Renderer()
    base = Scene.default().updated({"render.width": 32, "render.height": 24, "material.preset": "none"})
    first = r.frame_for(base.updated({"material.shininess": 10.0}))
    again = r.frame_for(base.updated({"material.shininess": 10.0, "object.rotation": [5.0, 0.0, 0.0]}))
    changed = r.frame_for(base.updated({"material.shininess": 50.0}))
    assert first.material.shininess == again.material.shininess == 10.0
    assert changed.material.shininess == 50.0


@pytest.mark.slow  # 4-17 s in a warm-cache `make test-fast` (loaded VM): left out of it
@given(steps=st.lists(st.tuples(st.sampled_from(["none", "gold", "copper"]), st.sampled_from(
    ["cook_torrance", "phong", "blinn_phong", "lambert"]), st.floats(0.0, 200.0), st.floats(0.05, 1.0)),
    min_size=1, max_size=6))
def test_every_frame_has_the_material_its_scene_makes(steps):
    r = Renderer()
    base = Scene.default().updated({"render.width": 16, "render.height": 12})
    for preset, model, shininess, roughness in steps:
        scene = base.updated({"material.preset": preset, "material.model": model,
                              "material.shininess": shininess, "material.roughness": roughness})
        assert r.frame_for(scene).material == scene.material()
        assert math.isfinite(r.frame_for(scene).material.shininess)
