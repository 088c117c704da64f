"""shadelab in a notebook (#31): a scene shows itself, the numpy-first calls, the
interactive view driven with jupyter_rfb's event dicts as a browser would send them."""
from __future__ import annotations

import base64
import io
import math
import re

import numpy as np
import pytest
from hypothesis import given, strategies as st

from shadelab import Renderer, Scene, SceneError
from shadelab.probe import probe_pixel

W, H = 96, 72  # small frames: the tests check pixels, not looks
SMALL = {"render.width": W, "render.height": H}


def _decode_png(data: bytes) -> np.ndarray:
    from PIL import Image

    with Image.open(io.BytesIO(data)) as im:
        assert im.format == "PNG"
        return np.asarray(im.convert("RGB"))


def _data_uris(html: str) -> list[bytes]:
    return [base64.b64decode(m) for m in re.findall(r'src="data:image/png;base64,([A-Za-z0-9+/=]+)"', html)]


def _rx(d):
    c, s = math.cos(math.radians(d)), math.sin(math.radians(d))
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(d):
    c, s = math.cos(math.radians(d)), math.sin(math.radians(d))
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(d):
    c, s = math.cos(math.radians(d)), math.sin(math.radians(d))
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _euler_matrix(xyz) -> np.ndarray:
    """R = Rz Ry Rx, X applied first (the scene's object.rotation), written out here."""
    return _rz(xyz[2]) @ _ry(xyz[1]) @ _rx(xyz[0])


def _rodrigues(axis, angle) -> np.ndarray:
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx


def _ball(x, y, w, h) -> np.ndarray:
    """The arcball's sphere point under pixel (x, y), in closed form (inside the ball)."""
    r = 0.5 * min(w, h)
    u, v = (x - 0.5 * w) / r, (0.5 * h - y) / r
    return np.array([u, v, math.sqrt(1 - u * u - v * v)])


# ---- a scene shows itself ----------------------------------------------------------------
def test_repr_png_decodes_to_the_rendered_frame():
    scene = Scene(SMALL)
    assert np.array_equal(_decode_png(scene._repr_png_()), Renderer().render(scene))


def test_repr_html_holds_the_same_png_and_the_certificate_of_the_body():
    from shadelab.solid import body_of, mesh_of

    scene = Scene(SMALL | {"tessellation.tolerance": 0.01, "material.model": "phong"})
    html = scene._repr_html_()
    (png,) = _data_uris(html)
    assert np.array_equal(_decode_png(png), Renderer().render(scene))
    mesh = mesh_of(scene, body_of(scene))  # tessellated again, not read from the display's renderer
    rows = dict(re.findall(r"<th[^>]*>(\w+)</th><td[^>]*>(.*?)</td>", html))
    assert set(rows) == {"body", "certificate", "model"}
    assert f"max deviation ≤ {mesh.max_deviation:.6g}" in rows["certificate"]
    assert mesh.max_deviation <= 0.01 and f"{mesh.segments} segments" in rows["certificate"]
    assert "a = 1, b = 0.6, height = 2" in rows["body"]
    assert rows["model"].startswith("phong (shininess 51.2)")  # gold's shininess


@pytest.mark.parametrize("preset, words", [("sphere", "ellipsoid: a = 1, b = 1, height = 2"),
                                          ("truncated_pyramid", "5-sided pyramid: a = 1, b = 1, height = 2, "
                                                                "1 cutting plane")])
def test_the_table_describes_the_other_bodies_and_their_certificates(preset, words):
    from shadelab.solid import body_of, mesh_of

    scene = Scene(SMALL | {"body.preset": preset})
    rows = dict(re.findall(r"<th[^>]*>(\w+)</th><td[^>]*>(.*?)</td>", scene._repr_html_()))
    mesh = mesh_of(scene, body_of(scene))
    assert rows["body"] == words
    assert rows["certificate"] == (f"max deviation ≤ {mesh.max_deviation:.6g} (certified; asked: tolerance 0.002); "
                                   f"{len(mesh.polygon_offsets) - 1} polygons, {len(mesh.triangles)} triangles")


def test_ipython_shows_a_loaded_scene_file_as_png_and_html(tmp_path):
    from IPython.core.formatters import DisplayFormatter

    path = tmp_path / "lab.toml"
    path.write_text(Scene(SMALL | {"material.model": "lambert"}).to_toml())
    scene = Scene.load(path)
    data, _ = DisplayFormatter().format(scene)
    frame = Renderer().render(scene)
    assert np.array_equal(_decode_png(data["image/png"]), frame)
    assert [np.array_equal(_decode_png(p), frame) for p in _data_uris(data["text/html"])] == [True]


def test_a_refused_frame_shows_one_error_line_and_no_image(monkeypatch):
    import threading

    from shadelab.notebook import display

    class Refusing:
        lock = threading.RLock()

        def render(self, scene):
            raise SceneError("object.scale, camera.distance: this combination gives a frame that <is> not finite")

    monkeypatch.setattr(display, "shared_renderer", Refusing)
    scene = Scene(SMALL | {"object.scale": 3.5})  # not shown before, so not in the display's cache
    assert scene._repr_png_() is None
    assert scene._repr_html_() == ('<pre class="shadelab-error">shadelab: error: object.scale, camera.distance: '
                                   'this combination gives a frame that &lt;is&gt; not finite</pre>')


# ---- the numpy-first API ------------------------------------------------------------------
def test_replace_joins_table_and_key_with_a_double_underscore():
    scene = Scene(SMALL)
    changed = scene.replace(material__model="phong", light__position=np.array([1.0, 2.0, 3.0]),
                            body__a=np.float32(1.5), render__width=np.int64(50))
    assert changed.values == scene.updated({"material.model": "phong", "light.position": (1.0, 2.0, 3.0),
                                            "body.a": 1.5, "render.width": 50}).values
    assert type(changed["body.a"]) is float and type(changed["render.width"]) is int
    with pytest.raises(SceneError, match=r'"material.modle"'):
        scene.replace(material__modle="phong")
    with pytest.raises(SceneError, match=r"material.model = \"gauss\""):
        scene.replace(material__model="gauss")


def test_replace_takes_0d_arrays_as_the_numbers_they_hold():
    # Scene validation's 0-d arrays are #33's (values.py); this is the notebook's side of it.
    changed = Scene(SMALL).replace(body__a=np.array(1.5), render__height=np.array(40), material__model=np.array("phong"))
    assert (changed["body.a"], changed["render.height"], changed["material.model"]) == (1.5, 40, "phong")
    assert type(changed["render.height"]) is int


def test_render_buffers_and_probe_take_numpy_integers():
    from shadelab.notebook import buffers, probe, render

    scene = Scene(SMALL)
    reference = Renderer()
    image = render(scene, np.int64(64), np.array(48))
    assert np.array_equal(image, reference.render(scene, 64, 48))
    got = buffers(scene, np.int32(64), 48)
    want = reference.render_buffers(scene, 64, 48)
    assert set(got) == set(want) and all(np.array_equal(got[k], want[k], equal_nan=True) for k in want)
    record = probe(scene, np.int64(32), np.array(24), 64, 48)
    colour = reference.render(scene, 64, 48)
    assert record == probe_pixel(reference, reference.frame_for(scene, 64, 48), 32, 24)[0]
    assert record["hit"] and record["colour_8bit"] == [int(v) for v in colour[24, 32]]


@pytest.mark.parametrize("value", [2.5, True, -1, "3", np.array([1, 2]), 96])
def test_a_pixel_outside_the_frame_or_not_an_integer_is_refused_naming_it(value):
    from shadelab.notebook import probe

    with pytest.raises(SceneError, match=r"^x = .*: must be an integer >= 0 and < 96$"):
        probe(Scene(SMALL), value, 0)


# ---- gestures: the viewer's arcball and roll, from event dicts -----------------------------
@given(st.floats(-0.6, 0.6), st.floats(-0.6, 0.6), st.floats(-0.6, 0.6), st.floats(-0.6, 0.6),
       st.tuples(st.floats(-170, 170), st.floats(-80, 80), st.floats(-170, 170)))
def test_a_drag_turns_the_body_by_the_arcball_closed_form(u0, v0, u1, v1, start):
    from shadelab.notebook.gestures import Gestures

    w, h = 640, 480
    r = 0.5 * min(w, h)
    x0, y0, x1, y1 = 320 + u0 * r, 240 - v0 * r, 320 + u1 * r, 240 - v1 * r
    if math.hypot(x1 - x0, y1 - y0) < 3.0:  # a click, not a drag
        return
    scene = Scene(SMALL | {"object.rotation": start})
    g = Gestures()
    g.handle({"type": "pointer_down", "x": x0, "y": y0, "button": 1, "modifiers": ()}, scene, w, h)
    action = g.handle({"type": "pointer_move", "x": x1, "y": y1, "button": 1, "modifiers": ()}, scene, w, h)
    p0, p1 = _ball(x0, y0, w, h), _ball(x1, y1, w, h)
    axis = np.cross(p0, p1)
    if np.linalg.norm(axis) < 1e-9:
        return
    turn = _rodrigues(axis, math.atan2(np.linalg.norm(axis), p0 @ p1))
    assert np.allclose(turn @ p0, p1, atol=1e-9)  # the surface under the cursor follows it
    got = _euler_matrix(action.changes["object.rotation"])
    assert np.allclose(got, turn @ _euler_matrix(start), atol=1e-9)


@pytest.mark.parametrize("button, modifiers", [(2, ()), (1, ("Shift",))])
def test_a_right_or_shift_drag_rolls_about_the_view_axis_by_the_angle_turned(button, modifiers):
    from shadelab.notebook.gestures import Gestures

    w, h = 640, 480
    scene = Scene(SMALL)
    g = Gestures()
    g.handle({"type": "pointer_down", "x": 420.0, "y": 240.0, "button": button, "modifiers": modifiers}, scene, w, h)
    # From 100 px right of the centre to 100 px above it: a quarter turn, counter-clockwise on screen.
    action = g.handle({"type": "pointer_move", "x": 320.0, "y": 140.0, "button": button, "modifiers": modifiers},
                      scene, w, h)
    got = _euler_matrix(action.changes["object.rotation"])
    assert np.allclose(got, _rz(90.0) @ _euler_matrix(scene["object.rotation"]), atol=1e-9)


def test_the_wheel_zooms_by_a_tenth_a_notch_and_a_click_probes():
    from shadelab.notebook.gestures import Gestures

    scene = Scene(SMALL)
    g = Gestures()
    up = g.handle({"type": "wheel", "x": 5, "y": 5, "dx": 0, "dy": -200.0}, scene, 640, 480, radius_model=1.0)
    assert up.changes == {"object.scale": pytest.approx(1.1 ** 2)}
    g.handle({"type": "pointer_down", "x": 10.0, "y": 20.0, "button": 1, "modifiers": ()}, scene, 640, 480)
    g.handle({"type": "pointer_move", "x": 11.0, "y": 21.0, "button": 1, "modifiers": ()}, scene, 640, 480)
    click = g.handle({"type": "pointer_up", "x": 11.0, "y": 21.0, "button": 1, "modifiers": ()}, scene, 640, 480)
    assert click.probe == (11, 21) and not click.changes


# ---- the interactive view ------------------------------------------------------------------
@pytest.fixture
def view():
    import shadelab

    return shadelab.show(Scene(SMALL | {"material.model": "blinn_phong"}), 160, 120)


def _drag(view, points, button=1):
    (x0, y0), *rest = points
    view.handle_event({"type": "pointer_down", "x": x0, "y": y0, "button": button, "buttons": (button,),
                       "modifiers": ()})
    for x, y in rest:
        view.handle_event({"type": "pointer_move", "x": x, "y": y, "button": button, "buttons": (button,),
                           "modifiers": ()})
        view.frame()  # what jupyter_rfb asks for after each draw request
    view.handle_event({"type": "pointer_up", "x": rest[-1][0], "y": rest[-1][1], "button": button,
                       "buttons": (), "modifiers": ()})


def test_the_view_turns_by_the_arcball_and_shows_the_scene_it_holds(view):
    start = view.scene["object.rotation"]
    _drag(view, [(80.0, 60.0), (90.0, 62.0), (100.0, 65.0)])
    p0, p1 = _ball(80, 60, 160, 120), _ball(100, 65, 160, 120)  # the press to the last point
    axis = np.cross(p0, p1)
    turn = _rodrigues(axis, math.atan2(np.linalg.norm(axis), p0 @ p1))
    assert np.allclose(_euler_matrix(view.scene["object.rotation"]), turn @ _euler_matrix(start), atol=1e-9)
    assert np.array_equal(view.frame(), Renderer().render(view.scene, 160, 120, light_marker=True))


def test_a_click_on_the_view_shows_the_probe_record_of_that_pixel(view):
    view.handle_event({"type": "pointer_down", "x": 80.0, "y": 60.0, "button": 1, "modifiers": ()})
    view.handle_event({"type": "pointer_up", "x": 80.0, "y": 60.0, "button": 1, "modifiers": ()})
    r = Renderer()
    want = probe_pixel(r, r.frame_for(view.scene, 160, 120), 80, 60)[0]
    assert view.record == want and want["hit"]
    assert f"{want['n_dot_h']:.6g}" in view.probe_table.value and "formula S" in view.probe_table.value
    # The record follows the scene: a model chosen from the list probes the pixel again.
    view.controls["material.model"].value = "cook_torrance"
    assert view.scene["material.model"] == "cook_torrance" and view.record["D"] is not None


def test_the_controls_change_the_scene_and_a_preset_resets_the_sliders(view):
    from shadelab.shading.presets import PRESETS

    view.controls["light.position.0"].value = -1.25
    view.controls["material.roughness"].value = 0.5
    assert view.scene["light.position"][0] == -1.25 and view.scene["material.roughness"] == 0.5
    view.controls["material.preset"].value = "copper"
    assert view.scene["material.roughness"] is None  # the override dropped, as Scene.updated does
    assert view.controls["material.roughness"].value == PRESETS["copper"]["roughness"]
    assert view.controls["material.shininess"].value == pytest.approx(PRESETS["copper"]["shininess"])


def test_the_views_last_frame_output_is_refreshed_and_shown_only_on_an_exported_page(view):
    class Handle:
        bundles = []

        def update(self, data, raw):
            self.bundles.append(data)

    view._handle = Handle()
    try:
        view.handle_event({"type": "wheel", "x": 5, "y": 5, "dx": 0, "dy": 100.0})
    finally:
        view._handle = None
    (data,) = Handle.bundles  # refreshed at once where no event loop runs
    assert view.scene["object.scale"] == pytest.approx(1 / 1.1)
    frame = Renderer().render(view.scene, 160, 120, light_marker=True)
    assert [np.array_equal(_decode_png(p), frame) for p in _data_uris(data["text/html"])] == [True]
    # Hidden in a live notebook, where the widget is; shown under nbconvert's lab template.
    assert '<div class="shadelab-view-snapshot" style="display:none">' in data["text/html"]
    assert "body.jp-Notebook:not([data-voila]) .shadelab-view-snapshot {display: block !important}" in data["text/html"]


def test_a_probe_outside_the_views_frame_is_refused_not_wrapped_round(view):
    with pytest.raises(SceneError, match=r"^x = -1: must be an integer >= 0 and < 160$"):
        view.probe(-1, 0)
    with pytest.raises(SceneError, match=r"^y = 120: must be an integer >= 0 and < 120$"):
        view.probe(0, np.int64(120))
    assert view.record is None


def test_a_click_on_a_frame_shown_smaller_probes_the_frame_pixel_under_it(view):
    # The browser showed the 160 x 120 frame at half size (jupyter_rfb's resize event says so).
    view.handle_event({"type": "resize", "width": 80.0, "height": 60.0, "pixel_ratio": 1.0})
    view.handle_event({"type": "pointer_down", "x": 40.0, "y": 30.0, "button": 1, "modifiers": ()})
    view.handle_event({"type": "pointer_up", "x": 40.0, "y": 30.0, "button": 1, "modifiers": ()})
    assert view.record["pixel"] == [80, 60]


def test_a_view_on_one_numba_thread_draws_the_same_frame_and_leaves_the_setting_alone():
    import numba

    import shadelab

    before = numba.get_num_threads()
    view = shadelab.show(Scene(SMALL), 160, 120, threads=1)
    _drag(view, [(80.0, 60.0), (95.0, 70.0)])
    assert numba.get_num_threads() == before
    assert np.array_equal(view.frame(), Renderer().render(view.scene, 160, 120, light_marker=True))
    with pytest.raises(SceneError, match=r"^threads = 0: must be an integer >= 1"):
        shadelab.show(Scene(SMALL), 160, 120, threads=0)
