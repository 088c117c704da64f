"""The viewer's mesh export: the file dialog's type filter chooses the form, and the
scene's material goes into a .glb."""
import json
import struct

import pytest
import trimesh
from PySide6.QtWidgets import QFileDialog, QMessageBox

from shadelab import Scene
from shadelab.viewer.exports import MESH_FILTERS
from viewer_support import isolate, shown_window


@pytest.fixture
def window(qtbot, tmp_path, monkeypatch):
    isolate(tmp_path, monkeypatch)
    with shown_window(qtbot, Scene.default().updated({"tessellation.segments": 16, "material.preset": "copper"}),
                      size=None) as w:
        yield w


def choose(monkeypatch, path, label):
    offered = []

    def dialog(parent, caption, directory, filters):
        offered.extend(filters.split(";;"))
        return str(path), next(f for f in offered if f.startswith(label))

    monkeypatch.setattr(QFileDialog, "getSaveFileName", dialog)
    return offered


def test_closed_filter_writes_a_closed_glb_with_the_material(window, tmp_path, monkeypatch):
    out = tmp_path / "m.glb"
    offered = choose(monkeypatch, out, "Closed")
    window.docs.export_mesh()
    assert len(offered) == 3
    tm = trimesh.load(out, force="mesh", process=False)
    assert len(tm.vertices) == 32 and tm.is_watertight
    data = out.read_bytes()
    (json_len,) = struct.unpack_from("<I", data, 12)
    pbr = json.loads(data[20:20 + json_len])["materials"][0]["pbrMetallicRoughness"]
    assert pbr["baseColorFactor"] == [*window.scene.material().diffuse, 1.0] and pbr["metallicFactor"] == 1.0


def test_polygon_filter_writes_polygons(window, tmp_path, monkeypatch):
    out = tmp_path / "m.obj"
    choose(monkeypatch, out, "Polygons")
    window.docs.export_mesh()
    faces = [line.split()[1:] for line in out.read_text().splitlines() if line.startswith("f ")]
    assert sorted(len(f) for f in faces) == [4] * 16 + [16, 16]


def test_polygons_into_stl_is_refused_with_a_message(window, tmp_path, monkeypatch):
    out = tmp_path / "m.stl"
    choose(monkeypatch, out, "Polygons")
    shown = []
    monkeypatch.setattr(QMessageBox, "warning", lambda parent, title, text: shown.append(text))
    window.docs.export_mesh()
    assert not out.exists() and len(shown) == 1 and "--polygons" in shown[0] and ".obj and .ply" in shown[0]


def test_every_filter_names_a_form():
    assert len(MESH_FILTERS) == 3 and len(set(MESH_FILTERS.values())) == 3
