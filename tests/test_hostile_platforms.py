"""Issue 33, platforms: a Qt platform that cannot start is one line and status 2 (never
SIGABRT), output works with any PYTHONIOENCODING, and Renderers in threads work under
every numba threading layer (or shadelab refuses a layer that cannot be loaded, in one
line). Subprocesses, since each of these is about how a process starts."""
import contextlib
import io
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from inprocess import COMPILE_NOTICE, assert_clean, run_main
from shadelab.cli import main

SRC = str(Path(__file__).resolve().parents[1] / "src")
SMALL = ("--set", "render.width=16", "--set", "render.height=12", "--set", "tessellation.segments=8")
LONG = int(os.environ.get("SHADELAB_FUZZ_EXAMPLES", "40")) > 40  # the long run tries every variable
CODE = "import sys; from shadelab.cli import main; sys.exit(main())"


def shadelab(*args, env, timeout=180):
    env = dict(env, PYTHONPATH=SRC)
    return subprocess.run([sys.executable, "-c", CODE, *args], env=env, capture_output=True, text=True,
                          timeout=timeout, errors="backslashreplace")


def no_display_env(**extra):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "QT_QPA_PLATFORM")}
    return dict(env, **extra)


# Qt platforms ----------------------------------------------------------------------------------------
_PLATFORMS = ["eglfs", "bogus"] + (["minimalegl", "wayland", "xcb", "linuxfb:fb=/dev/no-such-fb"] if LONG else [])


@pytest.mark.parametrize("platform", _PLATFORMS)
def test_a_qt_platform_that_cannot_start_is_one_line_and_status_2(platform):
    """eglfs with no DRM device aborted the process (SIGABRT, 'Could not find DRM device!');
    the platform is now started once in a child process first."""
    r = shadelab("view", env=no_display_env(QT_QPA_PLATFORM=platform))
    if platform.startswith("linuxfb") and r.returncode == 0:
        pytest.skip("linuxfb starts here without a frame buffer")
    lines = r.stderr.splitlines()
    assert r.returncode == 2 and len(lines) == 1, (r.returncode, r.stderr)
    assert lines[0].startswith("shadelab: error: ") and "shadelab render" in lines[0], lines[0]
    assert len(lines[0]) <= 210


# Encodings -------------------------------------------------------------------------------------------
@pytest.mark.parametrize("encoding", ["ascii", "latin-1", "cp1252"])
def test_output_and_errors_are_written_in_any_encoding(encoding, tmp_path):
    """compare prints '·', 'ΔE00' and 'ꟻLIP'; an error line quotes what the user typed ('é',
    '→'): in an encoding without them they come out as backslash escapes, never a failure."""
    out_bytes, err_bytes = io.BytesIO(), io.BytesIO()
    out = io.TextIOWrapper(out_bytes, encoding=encoding, errors="strict")
    err = io.TextIOWrapper(err_bytes, encoding=encoding, errors="strict")
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(["compare", "-o", str(tmp_path / "c.png"), "--b", "body.a=1.5", *SMALL])
        bad = main(["scene", "--set", 'material.model="é→ꟻ"'])
    out.flush()
    err.flush()
    printed = out_bytes.getvalue().decode(encoding)
    said = err_bytes.getvalue().decode(encoding).replace(COMPILE_NOTICE, "")
    assert status == 0 and "PSNR" in printed and "E00" in printed
    if encoding == "ascii":
        assert "\\xb7" in printed and "\\ua7fb" in printed  # '·' and 'ꟻ'
    assert bad == 2 and said.startswith("shadelab: error: material.model = ") and said.count("\n") == 1, said
    assert "\\u2192" in said or "→" in said


def test_pythonioencoding_ascii_in_a_real_process(tmp_path):
    env = dict(os.environ, PYTHONIOENCODING="ascii")
    r = shadelab("compare", "-o", str(tmp_path / "c.png"), "--b", "body.a=1.5", *SMALL, env=env)
    assert r.returncode == 0 and "\\xb7" in r.stdout, (r.returncode, r.stderr)
    assert r.stderr.replace(COMPILE_NOTICE, "") == ""


# numba threading layers ------------------------------------------------------------------------------
_TWO_THREADS = textwrap.dedent("""
    import sys, threading
    import numpy as np
    from shadelab import Renderer, Scene, SceneError
    scenes = [Scene.default().updated({"render.width": 64, "render.height": 48, "tessellation.segments": n})
              for n in (8, 24)]
    try:
        alone = [Renderer().render(s) for s in scenes]
    except SceneError as e:
        print("refused:", e)
        sys.exit(2)
    results = {}
    def work(i):
        r = Renderer()  # a Renderer each, two threads at once
        results[i] = all(np.array_equal(r.render(scenes[i]), alone[i]) for _ in range(15))
    threads = [threading.Thread(target=work, args=(i,)) for i in (0, 1)]
    for t in threads: t.start()
    for t in threads: t.join()
    import numba
    print(numba.threading_layer(), results)
    sys.exit(0 if results == {0: True, 1: True} else 1)
""")
_LAYERS = ["workqueue"] + (["default", "omp", "threadsafe", "forksafe", "tbb", "safe"] if LONG else [])


@pytest.mark.parametrize("layer", _LAYERS)
def test_renderers_in_two_threads_work_under_every_threading_layer(layer, tmp_path):
    """workqueue aborted the process with two threads drawing; shadelab now lets their
    frames take turns there. A layer that cannot be loaded here (tbb without the tbb
    package) is refused in one line, by the library and by the command line."""
    from shadelab.threading_layer import _loads

    env = dict(os.environ, NUMBA_THREADING_LAYER=layer, PYTHONPATH=SRC)
    r = subprocess.run([sys.executable, "-c", _TWO_THREADS], env=env, capture_output=True, text=True, timeout=300)
    loadable = layer not in ("tbb", "safe") or _loads("tbb")
    if loadable:
        assert r.returncode == 0, (r.returncode, r.stdout, r.stderr)
        assert r.stdout.split()[0] in ("workqueue", "omp", "tbb")
    else:
        assert r.returncode == 2 and "cannot be loaded" in r.stdout, (r.stdout, r.stderr)
        c = shadelab("info", env=dict(os.environ, NUMBA_THREADING_LAYER=layer))
        assert c.returncode == 0  # no frame, no parallel kernel: info needs no layer
        c = shadelab("render", "-o", str(tmp_path / "x.png"), *SMALL, env=dict(os.environ, NUMBA_THREADING_LAYER=layer))
        assert c.returncode == 2 and c.stderr.count("\n") == 1 and "NUMBA_THREADING_LAYER" in c.stderr
        assert os.listdir(tmp_path) == []


def test_an_unloadable_layer_is_refused_by_the_library(monkeypatch):
    import numba

    from shadelab import threading_layer

    monkeypatch.setattr(numba, "threading_layer", lambda: (_ for _ in ()).throw(ValueError("not yet")))
    monkeypatch.setattr(numba.config, "THREADING_LAYER", "tbb")
    monkeypatch.setattr(threading_layer, "_loads", lambda name: name != "tbb")
    threading_layer.layer.cache_clear()
    try:
        with pytest.raises(threading_layer.SceneError, match="NUMBA_THREADING_LAYER.*cannot be loaded"):
            threading_layer.layer()
        monkeypatch.setattr(numba.config, "THREADING_LAYER", "forksafe")
        threading_layer.layer.cache_clear()
        assert threading_layer.layer() == "omp"  # the first of forksafe's choices that (here, patched) loads
    finally:
        threading_layer.layer.cache_clear()
