"""The command line: its main as a user's command runs it, and the installed console script."""
import contextlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import trimesh

from inprocess import run_main

SCRIPT = shutil.which("shadelab", path=str(Path(sys.executable).parent)) or shutil.which("shadelab")


def run(*args, cwd=None):
    """``shadelab ARGS`` run as a user's command runs, in this process (inprocess.run_main:
    the same main, stdout and stderr captured, SystemExit caught, a warning an error), in
    ``cwd``: a subprocess.CompletedProcess, as ``run_script`` gives. A subprocess spent
    1.3-2.5 s a call importing and loading kernels, which the suite's 45 calls paid."""
    with contextlib.chdir(cwd or os.getcwd()):
        r = run_main(*args)
    return subprocess.CompletedProcess(["shadelab", *args], r.status, r.out, r.err)


def run_script(*args, cwd=None):
    """``shadelab ARGS`` through the installed console script, in a process of its own."""
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen")
    return subprocess.run([SCRIPT, *args], capture_output=True, text=True, cwd=cwd, env=env, timeout=300)


def assert_user_error(result, *words):
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("shadelab: error: ")
    assert "Traceback" not in result.stderr
    for w in words:
        assert w in lines[0]


@pytest.mark.slow  # the console script in a process of its own
def test_console_script_is_installed_and_runs():
    assert SCRIPT is not None
    r = run_script("info", "--json", "--set", "tessellation.segments=8")
    assert r.returncode == 0 and r.stderr == "", r.stderr
    assert json.loads(r.stdout) == json.loads(run("info", "--json", "--set", "tessellation.segments=8").stdout)


def test_info_json_has_the_documented_keys():
    r = run("info", "--json")
    assert r.returncode == 0, r.stderr
    info = json.loads(r.stdout)
    for key in ("segments", "vertices", "edges", "faces", "triangles", "tolerance", "max_deviation",
                "volume", "area", "true_volume", "true_area", "watertight", "convex"):
        assert key in info
    assert info["watertight"] and info["convex"]
    assert info["max_deviation"] <= info["tolerance"] == 0.002
    n = info["segments"]
    assert (info["vertices"], info["edges"], info["faces"], info["triangles"]) == (2 * n, 3 * n, n + 2, 4 * n - 4)
    assert info["vertices"] - info["edges"] + info["faces"] == 2


def test_info_with_segments_set_reports_null_tolerance():
    r = run("info", "--json", "--set", "tessellation.segments=8")
    info = json.loads(r.stdout)
    assert info["segments"] == 8 and info["tolerance"] is None


def test_scene_prints_toml_that_loads_back(tmp_path):
    r = run("scene", "--set", "body.a=1.5")
    assert r.returncode == 0
    path = tmp_path / "s.toml"
    path.write_text(r.stdout)
    r2 = run("scene", str(path))
    assert r2.stdout == r.stdout
    assert "a = 1.5" in r.stdout


@pytest.mark.parametrize("ext", ["obj", "ply", "stl", "glb"])
def test_mesh_export_formats(tmp_path, ext):
    out = tmp_path / f"cone.{ext}"
    r = run("mesh", "-o", str(out), "--set", "tessellation.segments=16")
    assert r.returncode == 0, r.stderr
    loaded = trimesh.load(out, force="mesh", process=True)
    loaded.merge_vertices()
    assert len(loaded.vertices) == 32 and loaded.is_watertight
    assert loaded.volume == pytest.approx(json.loads(run("info", "--json", "--set", "tessellation.segments=16")
                                                     .stdout)["volume"], rel=1e-5)
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


def test_ply_carries_vertex_normals(tmp_path):
    out = tmp_path / "cone.ply"
    run("mesh", "-o", str(out), "--set", "tessellation.segments=16")
    header = out.read_bytes().split(b"end_header")[0]
    assert b"property float nx" in header


@pytest.mark.parametrize("args, words", [
    (["info", "--set", "body.a=-1"], ["body.a", "-1", ">= 1e-30"]),
    (["info", "--set", "body.plane=[0,0,1,5]"], ["body.plane", "below the base"]),
    (["info", "--set", "body.plane=[0,0,0,0]"], ["body.plane", "degenerate"]),
    (["info", "--set", "tessellation.segments=2.5"], ["tessellation.segments", "integer"]),
    (["info", "--set", "tessellation.tolerance=1e-13"], ["tessellation.tolerance", "would need about"]),
    (["info", "--set", "body.a=nan"], ["body.a", "nan"]),
    (["info", "--set", "render.mode=sketch"], ["render.mode", "sketch"]),
    (["info", "--set", "nonsense"], ["--set"]),
    (["info", "no-such-scene.toml"], ["no-such-scene.toml", "no such file"]),
    (["mesh", "-o", "x.xyz"], [".xyz", ".obj"]),
    (["mesh", "-o", "/no/such/dir/x.obj"], ["/no/such/dir/x.obj", "no such folder"]),
    (["frobnicate"], ["frobnicate"]),
    (["mesh"], ["-o"]),
])
def test_user_errors_are_one_line_and_status_2(tmp_path, args, words):
    assert_user_error(run(*args, cwd=tmp_path), *words)


def test_malformed_scene_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[body]\na = = 1\n")
    assert_user_error(run("info", str(bad)), "bad.toml", "not valid TOML")
    unknown = tmp_path / "unknown.toml"
    unknown.write_text("[body]\nradius = 1\n")
    assert_user_error(run("info", str(unknown)), "body.radius")


def test_existing_output_is_not_damaged_by_a_failed_run(tmp_path):
    out = tmp_path / "keep.obj"
    out.write_text("precious")
    assert_user_error(run("mesh", "-o", str(out), "--set", "body.b=0"), "body.b")
    assert out.read_text() == "precious"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.obj"]


def test_written_files_get_ordinary_permissions(tmp_path):
    out = tmp_path / "cone.obj"
    run("mesh", "-o", str(out), "--set", "tessellation.segments=8")
    mask = os.umask(0)
    os.umask(mask)
    assert out.stat().st_mode & 0o777 == 0o666 & ~mask
    out.chmod(0o640)  # an existing file keeps its mode
    run("mesh", "-o", str(out), "--set", "tessellation.segments=9")
    assert out.stat().st_mode & 0o777 == 0o640


def test_the_viewer_lets_openmps_threads_sleep_between_loops_unless_the_user_said_otherwise(monkeypatch):
    # Spinning between parallel loops took the cores from the GUI thread (viewer.app.
    # prepare_process); OpenMP reads the variable once, so it must be set before the scene
    # is even loaded.
    from shadelab.viewer import app

    seen = []
    monkeypatch.setattr(app, "run_viewer", lambda scene, **_: seen.append(os.environ.get("OMP_WAIT_POLICY")) or 0)
    monkeypatch.setenv("OMP_WAIT_POLICY", "")  # recorded, so that what the viewer sets is undone
    monkeypatch.delenv("OMP_WAIT_POLICY")
    assert run("view").returncode == 0
    monkeypatch.setenv("OMP_WAIT_POLICY", "ACTIVE")
    assert run("view").returncode == 0
    assert seen == ["PASSIVE", "ACTIVE"]


@pytest.mark.slow  # a process of its own
def test_python_dash_m_shadelab_is_the_command_with_its_exit_status(tmp_path):
    """``python -m shadelab`` (a checkout not installed) is the console script: an error
    is its one line and status 2, not status 0 after the line."""
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen",
               PYTHONPATH=os.pathsep.join([str(Path(__file__).parents[1] / "src"), os.environ.get("PYTHONPATH", "")]))
    r = subprocess.run([sys.executable, "-m", "shadelab", "render", "--set", "material.shininess=-3",
                        "-o", str(tmp_path / "a.png")], capture_output=True, text=True, env=env, timeout=300)
    assert_user_error(r, "material.shininess", "-3", ">= 0")
    assert not (tmp_path / "a.png").exists()


# ---- what a shadelab process imports before it does anything -------------------------------
SRC = str(Path(__file__).resolve().parents[1] / "src")
HEAVY = ("numba", "matplotlib", "trimesh", "PySide6", "scipy", "shadelab.pipeline", "shadelab.shading.shader")


def _fresh_python(code: str) -> str:
    env = dict(os.environ, PYTHONPATH=SRC + os.pathsep + os.environ.get("PYTHONPATH", ""))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert r.returncode == 0, r.stderr
    return r.stdout.strip()


@pytest.mark.slow  # real processes: left out of `make test-fast`
def test_help_scene_and_an_error_import_no_numba_matplotlib_trimesh_scipy_or_qt(tmp_path):
    """``shadelab --help``, ``scene`` and a bad ``--set`` of ``render`` import none of the
    heavy modules (they cost most of a second of CPU at every start; docs/testing.md): fails
    when cli.py or what it imports at the top (the scene, its schema) pulls one in again."""
    out = _fresh_python(f"""
import contextlib, io, sys
from shadelab.cli import main
for argv in (["--help"], ["scene"], ["render", "--set", "foo=1", "-o", {str(tmp_path / 'x.png')!r}]):
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        try:
            status = main(argv)
        except SystemExit as end:  # --help
            status = end.code
    assert status == (2 if "foo=1" in argv else 0), (argv, status)
print(sorted(m for m in {HEAVY!r} if m in sys.modules))
""")
    assert out == "[]"


@pytest.mark.slow  # real processes
@pytest.mark.parametrize("numba_first", [False, True])
def test_the_cache_locators_are_in_place_before_any_kernel_whoever_imports_numba(numba_first):
    """A kernel is stamped by shadelab's locators (jit/kernel_cache.py) whether numba was
    imported before shadelab or, later, by the first kernel module: fails when the
    locators are installed too late (the kernel then keeps numba's own per-file stamp)."""
    out = _fresh_python(f"""
import sys
if {numba_first!r}:
    import numba
import shadelab
assert ("numba" in sys.modules) == {numba_first!r}
from shadelab.shading import terms  # defines kernels (cache=True)
from numba.core.dispatcher import Dispatcher
kernels = [v for v in vars(terms).values() if isinstance(v, Dispatcher)]
print(len(kernels), sorted({{type(k._cache._impl._locator).__name__ for k in kernels}}))
""")
    count, locators = out.split(" ", 1)
    assert int(count) >= 10 and locators == "['InTreeLocator']", out  # shadelab's, not numba's _InTreeCacheLocator
