"""Scene files, --set values and Scene.updated: one validation for all of them."""
import math
import tomllib

import pytest
from hypothesis import given, strategies as st

from shadelab import Scene, SceneError
from shadelab.scene import SCHEMA, parse_assignment


def test_default_scene_round_trips_through_toml(tmp_path):
    scene = Scene.default()
    path = tmp_path / "s.toml"
    path.write_text(scene.to_toml())
    assert Scene.load(path).values == scene.values
    # Every table is written, with comments.
    text = scene.to_toml()
    for section in ("body", "tessellation", "object", "camera", "light", "material", "render"):
        assert f"[{section}]" in text
    assert text.count("#") >= len(SCHEMA)


def test_default_values_are_documented_ones():
    s = Scene.default()
    assert (s.body.a, s.body.b, s.body.height) == (1.0, 0.6, 2.0)
    assert s["tessellation.tolerance"] == 0.002 and s["tessellation.segments"] is None


def test_changed_scene_round_trips(tmp_path):
    scene = Scene.default().updated({"tessellation.segments": 17, "material.preset": "copper",
                                     "material.roughness": 0.5, "render.srgb": True})
    path = tmp_path / "s.toml"
    path.write_text(scene.to_toml())
    again = Scene.load(path)
    assert again.values == scene.values
    assert again["tessellation.tolerance"] is None and again["tessellation.segments"] == 17


def test_both_accuracy_keys_in_a_file_is_an_error(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text("[tessellation]\ntolerance = 0.01\nsegments = 8\n")
    with pytest.raises(SceneError, match="tolerance or segments"):
        Scene.load(path)


def test_updated_with_one_accuracy_key_replaces_the_other():
    s = Scene.default().updated({"tessellation.segments": 9})
    assert s["tessellation.tolerance"] is None
    s = s.updated({"tessellation.tolerance": 0.01})
    assert s["tessellation.segments"] is None and s["tessellation.tolerance"] == 0.01


def test_preset_resolution_and_overrides():
    s = Scene.default().updated({"material.preset": "silver"})
    assert s.material().diffuse == (0.50754, 0.50754, 0.50754)
    s = s.updated({"material.diffuse": [0.1, 0.2, 0.3]})
    assert s.material().diffuse == (0.1, 0.2, 0.3)
    assert s.material().shininess == 51.2  # the preset's, still
    # Choosing a preset again drops the explicit override.
    s = s.updated({"material.preset": "gold"})
    assert s.material().diffuse == (0.75164, 0.60648, 0.22648)


def test_updated_is_a_copy():
    s = Scene.default()
    t = s.updated({"body.a": 2.0})
    assert s.body.a == 1.0 and t.body.a == 2.0


@pytest.mark.parametrize("key, value, words", [
    ("body.a", -1.0, ">= 1e-30"), ("body.a", 0, ">= 1e-30"), ("body.a", math.nan, "finite"),
    ("body.b", math.inf, "finite"), ("body.a", "big", "finite number"), ("body.a", True, "finite number"),
    ("body.plane", [0, 0, 1], "4 finite"), ("body.plane", [0, 0, 1, -3], "above the apex"),
    ("body.plane", [0, 0, math.nan, 1], "4 finite"),
    ("tessellation.tolerance", 0.0, "> 0"), ("tessellation.tolerance", 1e-15, "would need"),
    ("tessellation.segments", 2, ">= 3"), ("tessellation.segments", 3.5, "integer"),
    ("object.rotation", [0, math.inf, 0], "finite"), ("object.scale", 0.0, ">= 1e-30"),
    ("camera.fov", 0.5, ">= 1"), ("camera.projection", "fisheye", "perspective"),
    ("light.ambient", [-0.1, 0, 0], "[0, 1e30]"), ("material.diffuse", [1.2, 0, 0], "[0, 1]"),
    ("material.roughness", 0.0, "> 0"), ("material.f0", 1.5, "<= 1"),
    ("render.width", 0, ">= 1"), ("render.height", 20000, "<= 16384"), ("render.srgb", 1, "true or false"),
    ("render.ssaa", 0, ">= 1"), ("material.model", "toon", "cook_torrance"),
])
def test_bad_values_name_key_value_and_range(key, value, words):
    with pytest.raises(SceneError) as info:
        Scene.default().updated({key: value})
    message = str(info.value)
    assert message.startswith(key) and words in message


def test_unknown_tables_and_keys(tmp_path):
    with pytest.raises(SceneError, match=r"unknown table \[lights\]"):
        Scene.from_dict({"lights": {}})
    with pytest.raises(SceneError, match='unknown key "body.radius".*a, b, height'):
        Scene.from_dict({"body": {"radius": 1}})
    with pytest.raises(SceneError, match="must be a table"):
        Scene.from_dict({"body": 3})


def test_malformed_and_missing_files(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[body\na = 1")
    with pytest.raises(SceneError, match="not valid TOML"):
        Scene.load(bad)
    with pytest.raises(SceneError, match="no such file"):
        Scene.load(tmp_path / "none.toml")


@pytest.mark.parametrize("text, expected", [
    ("body.plane=[0,0.3,1,-1.2]", ("body.plane", [0, 0.3, 1, -1.2])),
    ('material.model="phong"', ("material.model", "phong")),
    ("material.model=phong", ("material.model", "phong")),
    ("render.srgb=true", ("render.srgb", True)),
    ("tessellation.segments=12", ("tessellation.segments", 12)),
])
def test_parse_assignment(text, expected):
    assert parse_assignment(text) == expected


@given(st.floats(allow_nan=True, allow_infinity=True))
def test_any_float_for_a_size_is_valid_or_refused_cleanly(x):
    # The default cut crosses the axis at z = 1.2: a lower apex leaves nothing on the side without it.
    try:
        s = Scene.default().updated({"body.height": x})
    except SceneError as e:
        if math.isfinite(x) and 1e-30 <= x <= 1e30:  # the documented length range
            if max(1.0, x) > 1e6 * min(0.6, x):  # ... and proportions (a = 1, b = 0.6)
                assert str(e).startswith("body.a, body.b, body.height")
            else:
                assert str(e).startswith("body.plane") and x < 1.3
        else:
            assert str(e).startswith("body.height")
    else:
        assert math.isfinite(x) and 1.2 <= x <= 6e5 and s.body.height == x  # at 1.2 the plane cuts at the apex: the whole cone


@given(st.lists(st.floats(-1e6, 1e6), min_size=3, max_size=3))
def test_any_finite_rotation_is_accepted(angles):
    assert Scene.default().updated({"object.rotation": angles})["object.rotation"] == tuple(angles)


def test_toml_output_is_valid_toml_for_every_preset():
    for preset in SCHEMA["material.preset"].choices:
        text = Scene.default().updated({"material.preset": preset}).to_toml()
        assert tomllib.loads(text)["material"]["preset"] == preset


def test_turning_the_body_does_not_revalidate_it(monkeypatch):
    # A drag updates the rotation dozens of times a second; the body was checked already.
    from shadelab import scene as scene_module
    from shadelab.geometry.convex_body import ConvexBody

    scene = Scene.default()
    monkeypatch.setattr(scene_module, "_CHECKED_BODIES", {})  # nothing checked before in this process
    calls = []
    monkeypatch.setattr(ConvexBody, "check_tolerance", lambda self, tol: calls.append(tol))
    scene.updated({"object.rotation": [1.0, 2.0, 3.0], "light.position": [0.0, 1.0, 2.0]})
    assert calls == []
    scene.updated({"body.a": 1.1})
    assert calls == [0.002]


def test_a_body_that_passed_is_not_checked_again_but_what_it_depends_on_is(monkeypatch, tmp_path):
    """The bodies that passed the check are remembered with their tolerance: the same body
    again is not rebuilt, another tolerance, plane or shape of it is checked, a refused one
    is refused every time, and a mesh file's body is read again (its file may change)."""
    import trimesh

    from shadelab import scene as scene_module
    from shadelab.geometry.convex_body import ConvexBody

    monkeypatch.setattr(scene_module, "_CHECKED_BODIES", {})
    real = ConvexBody.check_tolerance
    calls = []
    monkeypatch.setattr(ConvexBody, "check_tolerance", lambda self, tol: calls.append(tol) or real(self, tol))
    Scene.default()
    Scene.default()
    Scene.from_dict({"render": {"width": 64}})
    assert calls == [0.002]
    Scene.from_dict({"tessellation": {"tolerance": 0.004}})
    Scene.from_dict({"body": {"plane": [0.1, 0.3, 1.0, -1.2]}})
    Scene.from_dict({"body": {"a": 1.25}})
    assert calls == [0.002, 0.004, 0.002, 0.002]
    for _ in range(2):  # refused, and still refused the second time
        with pytest.raises(SceneError, match="would need"):
            Scene.from_dict({"tessellation": {"tolerance": 1e-15}})
    with pytest.raises(SceneError, match="above the apex"):
        Scene.from_dict({"body": {"plane": [0, 0, 1, -3]}})
    # The default body came back first in the last four checks: still remembered.
    Scene.default()
    assert calls == [0.002, 0.004, 0.002, 0.002, 1e-15, 1e-15]
    # A mesh file's body: an unreadable file after a good one is refused.
    path = tmp_path / "box.obj"
    trimesh.creation.box(extents=(1.0, 1.0, 1.0)).export(path)
    mesh = {"body": {"kind": "mesh", "file": str(path)}}
    Scene.from_dict(mesh)
    path.write_text("not a mesh\n")
    with pytest.raises(SceneError, match="body.file"):
        Scene.from_dict(mesh)
