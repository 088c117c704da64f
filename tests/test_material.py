"""The typed Material: built by the scene, validated, and Blinn-Phong's own exponent b."""
import math
import tomllib

import numpy as np
import pytest
from hypothesis import given, strategies as st

from shadelab import Scene
from shadelab.errors import SceneError
from shadelab.shading.material import Material
from shadelab.shading.models import pack_params, shade

LIGHT = dict(position=(0.0, 3.0, 4.0), ambient=(0.0,) * 3, diffuse=(0.0,) * 3, specular=(1.0,) * 3)


def test_the_scene_builds_the_preset_resolved_material():
    m = Scene.default().updated({"material.preset": "silver", "material.diffuse": [0.1, 0.2, 0.3]}).material()
    assert isinstance(m, Material) and m.preset == "silver"
    assert m.diffuse == (0.1, 0.2, 0.3) and m.shininess == 51.2 and m.roughness == 0.2


@given(st.floats(0.0, 10000.0))
def test_blinn_shininess_absent_means_shininess(a):
    """A scene written before the key existed keeps its meaning: b = a."""
    m = Scene.default().updated({"material.shininess": a}).material()
    assert m.blinn_shininess == a == m.shininess


def test_blinn_shininess_given_wins_over_the_preset_and_shininess():
    scene = Scene.default().updated({"material.shininess": 10.0, "material.blinn_shininess": 40.0})
    assert (scene.material().shininess, scene.material().blinn_shininess) == (10.0, 40.0)
    # a preset change drops explicit overrides of the preset's keys, never b (no preset has one)
    assert scene.updated({"material.preset": "gold"}).material().blinn_shininess == 40.0


@pytest.mark.parametrize("model, exponent", [("phong", 10.0), ("blinn_phong", 40.0)])
def test_each_model_reads_its_own_exponent(model, exponent):
    """Closed forms at a point where r.v and n.h are known: the light at 30 degrees, the
    eye at 50 (r.v = cos 20, n.h = cos 10); Phong raises to a, Blinn-Phong to b."""
    t_l, t_v = math.radians(-30.0), math.radians(50.0)
    light = dict(LIGHT, position=(1e6 * math.sin(t_l), 0.0, 1e6 * math.cos(t_l)))
    eye = (1e6 * math.sin(t_v), 0.0, 1e6 * math.cos(t_v))
    m = Material(model=model, ambient=(0, 0, 0), diffuse=(0, 0, 0), specular=(1, 1, 1), shininess=10.0,
                 blinn_shininess=40.0)
    base = math.cos(math.radians(20.0 if model == "phong" else 10.0))
    rgb = shade(pack_params(m, light, eye), 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
    assert rgb[0] == pytest.approx(base ** exponent, rel=1e-9)


def test_the_scene_file_says_b_and_round_trips():
    scene = Scene.default().updated({"material.shininess": 12.0})
    text = scene.to_toml()
    assert "# blinn_shininess = 12.0" in text  # commented: equal to shininess
    assert Scene.from_dict(tomllib.loads(text)).material() == scene.material()
    given_b = scene.updated({"material.blinn_shininess": 48.0})
    assert Scene.from_dict(tomllib.loads(given_b.to_toml())).material().blinn_shininess == 48.0


@pytest.mark.parametrize("change, key", [
    ({"model": "toon"}, "material.model"), ({"ambient": (0.0, 2.0, 0.0)}, "material.ambient"),
    ({"diffuse": (0.1, 0.2)}, "material.diffuse"), ({"shininess": -1.0}, "material.shininess"),
    ({"blinn_shininess": math.nan}, "material.blinn_shininess"), ({"roughness": 0.0}, "material.roughness"),
    ({"f0": 1.5}, "material.f0"), ({"fresnel": "exact"}, "material.fresnel"), ({"shininess": True}, "material.shininess"),
])
def test_a_bad_value_is_refused_naming_its_key(change, key):
    with pytest.raises(SceneError, match=f"^{key} = "):
        Material(**change)


def test_the_material_is_frozen_and_typed():
    m = Material(ambient=[0, 0.5, 1], shininess=3)
    assert m.ambient == (0.0, 0.5, 1.0) and isinstance(m.shininess, float)
    with pytest.raises(AttributeError):
        m.model = "phong"  # type: ignore[misc]
    assert np.array_equal(pack_params(m, LIGHT, (0, 0, 1)), pack_params(Material.of(m.__dict__), LIGHT, (0, 0, 1)))
