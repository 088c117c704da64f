"""Mesh exports read back by other programs: trimesh, MeshLab (pymeshlab), a plain GLB
parser written here, and the Khronos glTF validator. Expected values come from the
body's geometry (the cone's implicit equation, its apex, its planes), not from the
exporter."""
import json
import math
import shutil
import struct
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings, strategies as st

DEFAULT_PLANE = (0.0, 0.3, 1.0, -1.2)  # the default scene's body.plane

from shadelab import Scene, SceneError, TruncatedEllipticCone
from shadelab.geometry import MeshForm, PbrMaterial, export_mesh
from shadelab.solid import mesh_of

from conftest import valid_bodies

ROOT = Path(__file__).resolve().parents[1]
METALS = {"gold", "copper", "silver", "brass", "chrome"}  # conductors, by what they are
SCENE = Scene.default().updated({"tessellation.segments": 12})


_MESHLAB: list = []  # the one reader process (meshlab_read.py on standard input), once started


def _meshlab_reader() -> subprocess.Popen:
    if not _MESHLAB or _MESHLAB[0].poll() is not None:
        # stderr to a file: a pipe nobody reads could fill and stop the reader
        err = tempfile.TemporaryFile("w+")
        p = subprocess.Popen([sys.executable, str(ROOT / "tests" / "meshlab_read.py")], stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, stderr=err, text=True)
        p.err = err
        if p.stdout.readline().strip() != "ready":
            p.wait(timeout=60)
            if p.returncode == 3:
                pytest.skip(_said(p))
            raise AssertionError(f"meshlab_read.py did not start: {_said(p)}")
        _MESHLAB[:] = [p]
    return _MESHLAB[0]


def _said(p: subprocess.Popen) -> str:
    p.err.seek(0)
    return p.err.read().strip()


@pytest.fixture(scope="module", autouse=True)
def _end_the_meshlab_reader():
    yield
    for p in _MESHLAB:
        p.stdin.close()
        assert p.wait(timeout=60) == 0, _said(p)
    _MESHLAB.clear()


def meshlab(*paths):
    """What MeshLab makes of each file: counts, topology, volume, polygons, positions
    (read in a process of its own, meshlab_read.py, one for the whole module: each file
    into a MeshSet of its own)."""
    reader = _meshlab_reader()
    found = []
    for path in paths:
        assert "\n" not in str(path)
        reader.stdin.write(f"{path}\n")
        reader.stdin.flush()
        line = reader.stdout.readline()
        while line and not line.startswith("{"):  # anything else pymeshlab itself prints
            line = reader.stdout.readline()
        assert line, f"meshlab_read.py ended: {_said(reader)}"
        found.append(json.loads(line))
        assert "error" not in found[-1], found[-1]["error"]
    for f in found:
        f["positions"] = np.array(f["positions"], dtype=float).reshape(-1, 3)
        f["polygons"] = [np.array(p, dtype=np.int64) for p in f["polygons"]]
    return found[0] if len(paths) == 1 else found


def glb_parts(path):
    """(JSON tree, binary chunk) of a GLB, parsed by the container layout (glTF 2.0, 4.4)."""
    data = Path(path).read_bytes()
    magic, version, length = struct.unpack_from("<4sII", data, 0)
    assert (magic, version, length) == (b"glTF", 2, len(data))
    json_len, json_type = struct.unpack_from("<I4s", data, 12)
    assert json_type == b"JSON"
    bin_len, bin_type = struct.unpack_from("<I4s", data, 20 + json_len)
    assert bin_type == b"BIN\x00"
    return json.loads(data[20:20 + json_len]), data[28 + json_len:28 + json_len + bin_len]


def glb_attribute(path, name):
    """An attribute of the first primitive as float32 (N, 3), or the indices as (T, 3)."""
    tree, blob = glb_parts(path)
    primitive = tree["meshes"][0]["primitives"][0]
    accessor = tree["accessors"][primitive["indices"] if name == "indices" else primitive["attributes"][name]]
    view = tree["bufferViews"][accessor["bufferView"]]
    dtype = {5126: "<f4", 5125: "<u4"}[accessor["componentType"]]
    start = view.get("byteOffset", 0) + accessor.get("byteOffset", 0)
    count = accessor["count"] * (1 if accessor["type"] == "SCALAR" else 3)
    return np.frombuffer(blob, dtype=dtype, count=count, offset=start).reshape(-1, 3)


def cone_normal(body, p):
    """Outward unit normals of the cone's side at points p: the gradient of
    (x/a)^2 + (y/b)^2 - (1 - z/h)^2."""
    g = np.stack([2 * p[:, 0] / body.quadric.a ** 2, 2 * p[:, 1] / body.quadric.b ** 2,
                  2 * (1 - p[:, 2] / body.quadric.h) / body.quadric.h], axis=1)
    return g / np.linalg.norm(g, axis=1, keepdims=True)


def on_cut(body, p, tol):
    A, B, C, D = DEFAULT_PLANE
    return np.abs(p @ np.array([A, B, C]) + D) <= tol * math.sqrt(A * A + B * B + C * C)


def export(tmp_path, name, scene=SCENE, form=MeshForm()):
    path = tmp_path / name
    mesh = mesh_of(scene)
    export_mesh(mesh, path, form, PbrMaterial.from_scene(scene))
    return path, mesh


# ---- OBJ: closed and sharp at once -------------------------------------------------------------

def test_obj_is_one_closed_piece_with_sharp_normals(tmp_path):
    path, mesh = export(tmp_path, "cone.obj", Scene.default())
    info = mesh.statistics()
    text = path.read_text()
    assert sum(line.startswith("v ") for line in text.splitlines()) == info["vertices"] == 2 * mesh.segments
    ml = meshlab(path)
    assert ml["vertices"] == info["vertices"]
    assert ml["components"] == 1 and ml["boundary_edges"] == 0 and ml["manifold"]
    assert ml["volume"] == pytest.approx(info["volume"], rel=1e-12)
    assert ml["volume"] == pytest.approx(info["true_volume"], rel=1e-2)

    # trimesh gives each distinct (position, normal) corner its own vertex: that shows the
    # normals; merged by position alone it is one watertight body again.
    tm = trimesh.load(path, process=False)
    body = mesh.body
    corners = tm.vertices[tm.faces]  # (T, 3, 3)
    corner_normals = tm.vertex_normals[tm.faces]
    in_base = np.all(np.abs(corners[..., 2]) <= 1e-12, axis=1)
    in_cut = np.all(on_cut(body, corners.reshape(-1, 3), 1e-12).reshape(-1, 3), axis=1)
    side = ~in_base & ~in_cut
    assert in_base.sum() == in_cut.sum() == mesh.segments - 2 and side.sum() == 2 * mesh.segments
    np.testing.assert_allclose(corner_normals[in_base], np.broadcast_to([0, 0, -1], corners[in_base].shape), atol=1e-12)
    cut_normal = np.array(DEFAULT_PLANE[:3]) * np.sign(DEFAULT_PLANE[2]) / np.linalg.norm(DEFAULT_PLANE[:3])
    np.testing.assert_allclose(corner_normals[in_cut], np.broadcast_to(cut_normal, corners[in_cut].shape), atol=1e-12)
    np.testing.assert_allclose(corner_normals[side].reshape(-1, 3), cone_normal(body, corners[side].reshape(-1, 3)),
                               atol=1e-12)
    merged = trimesh.Trimesh(tm.vertices, tm.faces, process=False)
    merged.merge_vertices(merge_norm=True)
    assert len(merged.vertices) == info["vertices"] and merged.is_watertight and merged.body_count == 1


def test_obj_closed_has_no_normals(tmp_path):
    path, mesh = export(tmp_path, "cone.obj", form=MeshForm(closed=True))
    text = path.read_text()
    assert "vn " not in text and "//" not in text
    tm = trimesh.load(path, process=False)
    assert len(tm.vertices) == 2 * mesh.segments and tm.is_watertight


# ---- --closed PLY and GLB ------------------------------------------------------------------------

@pytest.mark.parametrize("ext", ["ply", "glb"])
def test_closed_ply_and_glb_are_watertight(tmp_path, ext):
    path, mesh = export(tmp_path, f"cone.{ext}", Scene.default(), MeshForm(closed=True))
    info = mesh.statistics()
    tm = trimesh.load(path, force="mesh", process=False)
    assert len(tm.vertices) == info["vertices"] and tm.is_watertight and tm.body_count == 1
    assert tm.volume == pytest.approx(info["volume"], rel=1e-6)  # float32 coordinates
    ml = meshlab(path)
    assert ml["vertices"] == info["vertices"] and ml["components"] == 1 and ml["boundary_edges"] == 0
    assert ml["volume"] == pytest.approx(info["volume"], rel=1e-6)
    if ext == "ply":
        assert b"property float nx" not in path.read_bytes().split(b"end_header")[0]
    else:
        assert "NORMAL" not in glb_parts(path)[0]["meshes"][0]["primitives"][0]["attributes"]


@pytest.mark.parametrize("ext", ["ply", "glb"])
def test_default_ply_and_glb_split_the_rims_for_sharp_normals(tmp_path, ext):
    path, mesh = export(tmp_path, f"cone.{ext}")
    ml = meshlab(path)
    # each cap and the side are pieces of their own: 2n vertices become 4n
    assert ml["vertices"] == 4 * mesh.segments and ml["components"] == 3


# ---- GLB: Y-up and the material ------------------------------------------------------------------

def test_glb_is_y_up_with_the_apex_towards_plus_y(tmp_path):
    path, mesh = export(tmp_path, "cone.glb", Scene.default())
    body = mesh.body
    p = glb_attribute(path, "POSITION").astype(float)
    n = glb_attribute(path, "NORMAL").astype(float)
    tri = glb_attribute(path, "indices").astype(np.int64)
    base = np.abs(p[:, 1]) <= 1e-7
    assert base.sum() == 2 * mesh.segments  # the base rim's cap and side copies
    # the base ellipse lies in the x-z plane: x up to a, z up to b
    assert np.abs(p[base, 0]).max() == pytest.approx(body.quadric.a, rel=1e-6)
    assert np.abs(p[base, 2]).max() == pytest.approx(body.quadric.b, rel=1e-3)
    assert (p[~base, 1] > 0).all() and p[:, 1].max() < body.quadric.h
    # every side face lies in a plane through the apex, which is (0, height, 0) in glTF
    corners = p[tri]
    side = ~np.all(np.abs(corners[..., 1]) <= 1e-7, axis=1)
    side &= np.ptp(corners[..., 1], axis=1) > 0.1 * corners[..., 1].max(axis=1)  # not a cut-cap triangle
    normal = np.cross(corners[side, 1] - corners[side, 0], corners[side, 2] - corners[side, 0])
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    apex = np.array([0.0, body.quadric.h, 0.0])
    assert np.abs(np.einsum("ij,ij->i", normal, apex - corners[side, 0])).max() < 1e-5
    # outward windings survive (a reflection would flip the volume's sign): a rotation
    assert trimesh.Trimesh(p, tri, process=False).volume == pytest.approx(mesh.volume(), rel=1e-6)
    # the base cap's normal is glTF's -Y, and normals are outward
    base_cap = base & (np.abs(n[:, 1] + 1) < 1e-6)
    assert base_cap.sum() == mesh.segments
    centre = p.mean(axis=0)
    assert (np.einsum("ij,ij->i", n, p - centre) > 0).all()


@pytest.mark.parametrize("preset", ["gold", "copper", "silver", "brass", "chrome",
                                    "plastic_red", "plastic_white", "plastic_cyan", "none"])
def test_glb_carries_the_material(tmp_path, preset):
    scene = SCENE.updated({"material.preset": preset})
    path, _ = export(tmp_path, "cone.glb", scene)
    tree, _ = glb_parts(path)
    (material,) = tree["materials"]
    pbr = material["pbrMetallicRoughness"]
    expected = scene.material()
    assert pbr["baseColorFactor"] == [*expected.diffuse, 1.0]
    assert pbr["metallicFactor"] == (1.0 if preset in METALS else 0.0)
    assert pbr["roughnessFactor"] == expected.roughness
    assert tree["meshes"][0]["primitives"][0]["material"] == 0
    assert tree["meshes"][0]["name"] == "truncated_elliptic_cone"
    # and trimesh's reader sees the same (its colours are 8-bit)
    loaded = trimesh.load(path, process=False)
    read = loaded.geometry["truncated_elliptic_cone"].visual.material
    np.testing.assert_allclose(read.baseColorFactor[:3] / 255.0, expected.diffuse, atol=0.5 / 255 + 1e-9)
    assert read.metallicFactor == pbr["metallicFactor"] and read.roughnessFactor == pytest.approx(expected.roughness)


def test_explicit_material_keys_win_in_the_glb(tmp_path):
    scene = SCENE.updated({"material.preset": "gold", "material.diffuse": [0.1, 0.2, 0.3],
                           "material.roughness": 0.7})
    pbr = glb_parts(export(tmp_path, "cone.glb", scene)[0])[0]["materials"][0]["pbrMetallicRoughness"]
    assert pbr["baseColorFactor"] == [0.1, 0.2, 0.3, 1.0]
    assert pbr["roughnessFactor"] == 0.7 and pbr["metallicFactor"] == 1.0


def validator_report(path):
    if shutil.which("node") is None:
        pytest.skip("node is not installed: the Khronos glTF validator (npm gltf-validator) was not run")
    r = subprocess.run(["node", str(ROOT / "tests" / "validate_gltf.js"), str(path)],
                       capture_output=True, text=True, timeout=120)
    if r.returncode == 3:
        pytest.skip(r.stderr.strip())
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


@pytest.mark.slow  # node and the Khronos validator
@pytest.mark.parametrize("preset, closed", [("gold", False), ("plastic_red", True), ("none", False)])
def test_khronos_validator_finds_nothing(tmp_path, preset, closed):
    path, mesh = export(tmp_path, "cone.glb", Scene.default().updated({"material.preset": preset}),
                        MeshForm(closed=closed))
    report = validator_report(path)
    issues = report["issues"]
    assert (issues["numErrors"], issues["numWarnings"], issues["numInfos"], issues["numHints"]) == (0, 0, 0, 0), \
        issues["messages"]
    assert report["info"]["materialCount"] == 1
    assert report["info"]["totalTriangleCount"] == len(mesh.triangles)


# ---- polygons ------------------------------------------------------------------------------------

def cyclic_equal(a, b):
    """The same cycle of rows, starting anywhere."""
    return len(a) == len(b) and any(np.array_equal(np.roll(a, k, axis=0), b) for k in range(len(a)))


def check_polygons(path, mesh, closed):
    """MeshLab reads n side quads and two n-gon caps; each quad is planar in a plane
    through the apex, each cap lies in its plane, and corners run the way the
    polyhedron's polygons do."""
    body, n = mesh.body, mesh.segments
    ml = meshlab(path)
    p = ml["positions"]
    sizes = sorted(len(poly) for poly in ml["polygons"])
    assert sizes == sorted([4] * n + [n, n])
    apex = np.array([0.0, 0.0, body.quadric.h])
    for poly in ml["polygons"]:
        q = p[poly]
        if len(poly) == 4 and not (np.abs(q[:, 2]).max() < 1e-9 or on_cut(body, q, 1e-9).all()):
            normal = np.cross(q[1] - q[0], q[2] - q[0])
            normal /= np.linalg.norm(normal)
            assert abs(normal @ (apex - q[0])) < 1e-9 and abs(normal @ (q[3] - q[0])) < 1e-9
        else:
            assert np.abs(q[:, 2]).max() < 1e-9 or on_cut(body, q, 1e-9).all()
    # the same cycles as the polyhedron's polygons (up to where MeshLab starts each one)
    key = {tuple(np.round(v, 9)) for v in mesh.positions}
    assert {tuple(np.round(v, 9)) for v in p} == key
    if closed:
        assert ml["vertices"] == 2 * n and ml["components"] == 1 and ml["boundary_edges"] == 0
        assert ml["volume"] == pytest.approx(mesh.volume(), rel=1e-12)
    expected = [np.round(mesh.positions[poly], 9) for poly in mesh.polygons]
    assert all(any(cyclic_equal(np.round(p[got], 9), want) for want in expected) for got in ml["polygons"])


@pytest.mark.parametrize("closed", [False, True])
def test_obj_polygons(tmp_path, closed):
    path, mesh = export(tmp_path, "cone.obj", form=MeshForm(closed=closed, polygons=True))
    check_polygons(path, mesh, closed=True)  # an OBJ is closed either way
    tm = trimesh.load(path, process=False)
    merged = trimesh.Trimesh(tm.vertices, tm.faces, process=False)
    merged.merge_vertices(merge_norm=True)
    assert len(tm.faces) == len(mesh.triangles) and merged.is_watertight
    assert merged.volume == pytest.approx(mesh.volume(), rel=1e-12)


@pytest.mark.parametrize("closed", [False, True])
def test_ply_polygons(tmp_path, closed):
    path, mesh = export(tmp_path, "cone.ply", form=MeshForm(closed=closed, polygons=True))
    check_polygons(path, mesh, closed)
    tm = trimesh.load(path, process=False)  # trimesh triangulates the polygons
    assert len(tm.faces) == len(mesh.triangles)
    assert tm.volume == pytest.approx(mesh.volume(), rel=1e-12)
    assert len(tm.vertices) == (2 if closed else 4) * mesh.segments
    assert tm.is_watertight == closed
    if not closed:
        side = ~(np.abs(tm.vertices[:, 2]) < 1e-12) & ~on_cut(mesh.body, tm.vertices, 1e-12)
        np.testing.assert_allclose(tm.vertex_normals[side], cone_normal(mesh.body, tm.vertices[side]), atol=1e-12)


def test_polygons_with_more_corners_than_a_byte_counts(tmp_path):
    path, mesh = export(tmp_path, "cone.ply", SCENE.updated({"tessellation.segments": 300}),
                        MeshForm(closed=True, polygons=True))
    tm = trimesh.load(path, process=False)
    assert len(tm.vertices) == 600 and tm.is_watertight
    assert tm.volume == pytest.approx(mesh.volume(), rel=1e-12)


@pytest.mark.parametrize("ext", ["stl", "glb"])
def test_polygons_refused_where_the_format_has_none(tmp_path, ext):
    with pytest.raises(SceneError, match=r"\.%s stores triangles only; polygons \(--polygons\) can be written to \.obj and \.ply" % ext):
        export(tmp_path, f"cone.{ext}", form=MeshForm(polygons=True))
    assert list(tmp_path.iterdir()) == []


# ---- over the bodies' parameter space -------------------------------------------------------------

@settings(max_examples=15)
@given(valid_bodies(), st.integers(3, 20))
def test_exports_are_closed_for_any_body(params, n):
    mesh = TruncatedEllipticCone(*params).tessellate(segments=n)
    with tempfile.TemporaryDirectory() as tmp:
        obj, glb = Path(tmp) / "c.obj", Path(tmp) / "c.glb"
        export_mesh(mesh, obj)
        export_mesh(mesh, glb, MeshForm(closed=True))
        assert sum(line.startswith("v ") for line in obj.read_text().splitlines()) == 2 * n
        tm = trimesh.load(obj, process=False)
        tm = trimesh.Trimesh(tm.vertices, tm.faces, process=False)
        tm.merge_vertices(merge_norm=True)
        assert len(tm.vertices) == 2 * n and tm.is_watertight and tm.body_count == 1
        assert tm.volume == pytest.approx(mesh.volume(), rel=1e-12)
        tm = trimesh.load(glb, force="mesh", process=False)
        assert len(tm.vertices) == 2 * n and tm.is_watertight
        assert tm.volume == pytest.approx(mesh.volume(), rel=1e-5)
        # glTF's y is the body's z, glTF's z is minus the body's y
        merged, _ = mesh.merged()
        np.testing.assert_allclose(tm.vertices, merged[:, [0, 2, 1]] * [1, 1, -1],
                                   atol=1e-6 * np.abs(merged).max())


# Bodies at the edges of the parameter space: few segments, a flat ellipse, a steep cut
# nearly touching the base rim, a cut near the apex, large and small sizes.
EDGE_BODIES = [((1.0, 0.6, 2.0, (0, 0.3, 1, -1.2)), 3), ((4.0, 0.25, 0.5, (0, 0, 1, -0.25)), 17),
               ((1.0, 1.0, 1.0, (0.95 * 0.5, 0, 1, -0.5)), 24), ((0.3, 0.5, 3.0, (0, 0, 1, -2.95)), 8),
               ((50.0, 30.0, 80.0, (-0.01, 0.01, 1, -40)), 40), ((0.01, 0.02, 0.05, (0, 0.5, 1, -0.02)), 5)]


@pytest.mark.slow  # pymeshlab in a process of its own
def test_meshlab_reads_obj_closed_ply_and_stl_as_one_closed_piece(tmp_path):
    meshes = [TruncatedEllipticCone(*params).tessellate(segments=n) for params, n in EDGE_BODIES]
    paths = []
    for i, mesh in enumerate(meshes):
        paths += [tmp_path / f"c{i}.obj", tmp_path / f"c{i}.ply", tmp_path / f"c{i}.stl"]
        export_mesh(mesh, paths[-3])
        export_mesh(mesh, paths[-2], MeshForm(closed=True))
        export_mesh(mesh, paths[-1])
    read = meshlab(*paths)
    for mesh, obj, ply, stl in zip(meshes, read[0::3], read[1::3], read[2::3]):
        for got, rel in ((obj, 1e-12), (ply, 1e-5), (stl, 1e-5)):
            assert got["vertices"] == 2 * mesh.segments and got["components"] == 1
            assert got["boundary_edges"] == 0 and got["manifold"]
            assert got["volume"] == pytest.approx(mesh.volume(), rel=rel)


# ---- the command line ----------------------------------------------------------------------------

def test_cli_closed_and_polygons(tmp_path):
    from test_cli import run

    info = json.loads(run("info", "--json").stdout)
    r = run("mesh", "-o", str(tmp_path / "c.ply"), "--closed")
    assert r.returncode == 0 and r.stderr == "", r.stderr
    tm = trimesh.load(tmp_path / "c.ply", process=False)
    assert len(tm.vertices) == info["vertices"] and tm.is_watertight
    r = run("mesh", "-o", str(tmp_path / "p.obj"), "--polygons")
    assert r.returncode == 0, r.stderr
    faces = [line for line in (tmp_path / "p.obj").read_text().splitlines() if line.startswith("f ")]
    assert len(faces) == info["faces"]


@pytest.mark.parametrize("ext", ["stl", "glb"])
def test_cli_polygons_refused_in_one_line(tmp_path, ext):
    from test_cli import assert_user_error, run

    out = tmp_path / f"c.{ext}"
    assert_user_error(run("mesh", "-o", str(out), "--polygons"), "--polygons", f".{ext}", ".obj", ".ply")
    assert not out.exists() and list(tmp_path.iterdir()) == []
