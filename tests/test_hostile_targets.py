"""Issue 33, the file side: names that are code to matplotlib ($, \\, {}) are drawn as
written; special files, the scene file itself, another output and the empty path are
refused as targets; and a signal at any moment of a write, the replacing of two files
included, leaves both new or both old and no temporary or backup file."""
import os
import signal
import socket
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from hypothesis import given, settings, strategies as st

from inprocess import assert_clean, run_main

SRC = str(Path(__file__).resolve().parents[1] / "src")
SMALL = ("--set", "render.width=24", "--set", "render.height=18", "--set", "tessellation.segments=8")
EXAMPLES = int(os.environ.get("SHADELAB_FUZZ_EXAMPLES", "40"))


# 3. Text never interpreted by matplotlib -------------------------------------------------------
def _texts(fig):
    """Every Text of the figure as matplotlib will draw it: (shown string, parsed as math?)."""
    from matplotlib.text import Text

    return [t._preprocess_math(t.get_text()) for t in fig.findobj(Text) if t.get_text()]


_code = st.text(alphabet="$\\{}^_ab%#", min_size=1, max_size=10)


@pytest.mark.slow  # real processes or many frames: left out of `make test-fast`
@settings(max_examples=max(8, EXAMPLES // 2), deadline=None)
@given(_code, _code)
def test_titles_with_dollars_backslashes_and_braces_are_drawn_as_written(tmp_path_factory, name, note):
    """The comparison's titles (a scene file's name, --set and --b text as typed): drawn as
    the text itself, never parsed as math, in every format."""
    import numpy as np

    from shadelab.analysis.compare import compare_images
    from shadelab.analysis.plots import comparison_figure, figure_bytes

    a = np.zeros((6, 8, 3), np.uint8)
    b = a.copy()
    b[2:4, 3:6] = 90
    titles = (f"A: cone{name}.toml", f"B: A with body.a=1.5  # {note}")
    fig = comparison_figure(a, b, compare_images(a, b, with_flip=False), "levels", titles)
    for title in titles:
        assert (title, False) in _texts(fig)
    folder = tmp_path_factory.mktemp("names")
    assert figure_bytes(fig, str(folder / "x.png"))[:4] == b"\x89PNG"


def test_compare_with_the_issues_names_writes_its_figure(tmp_path):
    """The issue's failing command lines: scene files named cone$$.toml, x$^$.toml,
    a_$\\x$.toml, a --b holding dollars; status 0 and only the figure written."""
    for i, name in enumerate(["cone$$.toml", "x$^$.toml", "a_$\\x$.toml"]):
        scene = tmp_path / name
        scene.write_text("[render]\nwidth = 16\nheight = 12\n[tessellation]\nsegments = 8\n")
        out = tmp_path / f"c{i}{name}.svg"
        r = run_main("compare", str(scene), "--b", "body.a=1.5  # $\\frac{1}{0}$ {}", "-o", str(out))
        assert_clean(r)
        assert r.status == 0 and out.stat().st_size > 0
    assert len(os.listdir(tmp_path)) == 6


@pytest.mark.slow  # 4-17 s in a warm-cache `make test-fast` (loaded VM): left out of it
@pytest.mark.parametrize("name", ["cone$$.toml", "x$^$.toml", "a_$\\x$.toml", "{}$\\frac{1}{0}$.toml"])
def test_the_issues_names_are_titles_as_written(tmp_path, name):
    import numpy as np

    from shadelab.analysis.compare import compare_images
    from shadelab.analysis.plots import albedo_figure, comparison_figure, figure_bytes, lobe_figure

    a = np.zeros((12, 16, 3), np.uint8)
    b = a.copy()
    b[3:6, 4:9] = 200
    titles = (f"A: {name}", f"B: A with body.a=1.5 # {name}")
    fig = comparison_figure(a, b, compare_images(a, b, with_flip=False), "levels", titles)
    shown = _texts(fig)
    for title in titles:
        assert (title, False) in shown, shown  # drawn as typed, not parsed as math
    for suffix in (".png", ".svg", ".pdf"):
        assert figure_bytes(fig, str(tmp_path / f"x{suffix}"))
    from shadelab.shading.material import Material

    material = Material.of({"shininess": 32.0, "roughness": 0.3, "f0": 0.04, "distribution": "beckmann",
                            "geometry": "v_cavity", "fresnel": "schlick"})
    theta = np.linspace(-80.0, 80.0, 9)
    fig = albedo_figure(np.linspace(0.0, 80.0, 9), {"phong": list(np.ones(9))}, material, "m", f"{name}: ")
    assert any(text.startswith(f"{name}: ") and not math for text, math in _texts(fig)), _texts(fig)
    figure_bytes(fig, str(tmp_path / "y.png"))
    # The lobe's title holds shadelab's own mathtext (theta_L): the name's dollars are escaped
    # there, so that mathtext shows them as dollars and parses nothing of the name.
    fig = lobe_figure(45.0, theta, {"phong": list(np.ones(9))}, material, title=f"{name}: ")
    assert any(text.startswith(name.replace("$", "\\$") + ": ") for text, _ in _texts(fig)), _texts(fig)
    figure_bytes(fig, str(tmp_path / "y.png"))


# 4. Special files, the scene file itself, another output and the empty path as targets -------------
def _make(kind: str, folder: Path, scene: Path, suffix: str) -> str:
    """A target of the kind, named with the command's own suffix (so that the extension
    check passes and the target's nature is what is refused)."""
    path = folder / f"out{suffix}"
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "device":
        os.symlink("/dev/null", path)  # a character device, named like an output
    elif kind == "folder":
        path.mkdir()
    elif kind == "socket":
        s = socket.socket(socket.AF_UNIX)
        s.bind(str(path))
        s.close()
    elif kind == "empty":
        return ""
    elif kind == "scene":
        return str(scene)
    elif kind == "scene-link":
        os.symlink(scene.name, path)
    elif kind == "scene-dotted":
        return str(folder / "." / ".." / folder.name / scene.name)
    return str(path)


_COMMANDS = {  # name -> (its output's suffix, the arguments for target t and scene s)
    "render -o": (".png", lambda t, s: ["render", s, "-o", t, *SMALL]),
    "render --frame-json": (".json", lambda t, s: ["render", s, "-o", str(Path(s).with_name("fine.png")),
                                                   "--frame-json", t, *SMALL]),
    "mesh -o": (".obj", lambda t, s: ["mesh", s, "-o", t, "--set", "tessellation.segments=8"]),
    "plot lobe -o": (".svg", lambda t, s: ["plot", "lobe", s, "-o", t]),
    "compare -o": (".png", lambda t, s: ["compare", s, "-o", t, *SMALL]),
    "view --screenshot": (".png", lambda t, s: ["view", s, "--screenshot", t]),
}
_KINDS = ["fifo", "device", "folder", "socket", "empty", "scene", "scene-link", "scene-dotted"]
_WORDS = {"fifo": "FIFO", "device": "character device", "folder": "folder", "socket": "socket", "empty": "empty",
          "scene": "same file as the scene file", "scene-link": "same file as the scene file",
          "scene-dotted": "same file as the scene file"}


@settings(max_examples=max(16, EXAMPLES), deadline=None)
@given(st.sampled_from(sorted(_COMMANDS)), st.sampled_from(_KINDS))
def test_special_files_and_inputs_as_targets_are_refused_and_left_alone(tmp_path_factory, command, kind):
    import stat

    folder = tmp_path_factory.mktemp("targets")
    suffix, args = _COMMANDS[command]
    scene = folder / f"scene{suffix}"  # a scene file may end in anything, the output's suffix included
    scene.write_text("[tessellation]\nsegments = 8\n")
    target = _make(kind, folder, scene, suffix)
    before = sorted(os.listdir(folder))
    r = run_main(*args(target, str(scene)))
    assert_clean(r)
    assert r.status == 2, (command, kind, r.err, r.out)
    assert _WORDS[kind] in r.err, r.err
    assert scene.read_text() == "[tessellation]\nsegments = 8\n"  # the scene is never overwritten
    assert sorted(os.listdir(folder)) == before  # nothing made, nothing replaced
    if kind == "fifo":
        assert stat.S_ISFIFO(os.lstat(target).st_mode)


def test_an_empty_scene_path_is_refused_not_the_default_scene(tmp_path):
    r = run_main("render", "", "-o", str(tmp_path / "x.png"), *SMALL)
    assert_clean(r)
    assert r.status == 2 and "path is empty" in r.err and os.listdir(tmp_path) == []
    for args in (["info", ""], ["mesh", "", "-o", str(tmp_path / "x.obj")], ["scene", ""]):
        r = run_main(*args)
        assert r.status == 2 and "empty" in r.err


def test_the_scene_named_like_an_image_is_not_overwritten(tmp_path):
    """The issue's example: render SCENE -o SCENE, the scene file ending in .png."""
    scene = tmp_path / "cone.png"
    scene.write_text("[render]\nwidth = 8\nheight = 8\n")
    r = run_main("render", str(scene), "-o", str(scene))
    assert_clean(r)
    assert r.status == 2 and "same file as the scene file" in r.err
    assert scene.read_text() == "[render]\nwidth = 8\nheight = 8\n"


# Signals during a write ---------------------------------------------------------------------------
def _python(code: str, *args, **kwargs):
    return subprocess.Popen([sys.executable, "-c", textwrap.dedent(code), *args], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ, PYTHONPATH=SRC), **kwargs)


def _go_on(p, timeout: float = 30):
    """The paused child's go-ahead (a line on its stdin), sent after the signal; then its
    end. The pause lasts until the signal has come however late this process sends it
    (a fixed sleep in the child ran out under a heavy load, and the signal then came after
    the window it was meant for). Returns the child's stderr."""
    _, err = p.communicate("go\n", timeout=timeout)  # a child the signal ended: nothing to read it
    return err


# The replace of the second file waits, after the first file's rename (or after the second),
# until the signal has come (the parent's line on stdin, sent after the signal).
_PAUSED_COMMIT = """
    import os, sys
    from shadelab import files
    real_replace, count = os.replace, [0]
    pause_after = int(sys.argv[3])
    def replace(src, dst):
        real_replace(src, dst)
        count[0] += 1
        if count[0] == pause_after:
            print("replaced", flush=True)
            sys.stdin.readline()
    os.replace = replace
    try:
        files.write_files([(sys.argv[1], b"new image"), (sys.argv[2], b"new record")])
    except KeyboardInterrupt:  # SIGINT, let through once the pair is in place
        sys.exit(130)
"""


@pytest.mark.slow  # real processes or many frames: left out of `make test-fast`
def test_a_signal_while_two_files_are_replaced_leaves_both_new_or_both_old(tmp_path):
    """Signalled right after the first of the two renames, many times over (SIGTERM,
    SIGHUP, SIGINT, after the first and after the second): both files new (the signal waits
    for the pair) or both old, never one of each, and never a .tmp or .old file."""
    outcomes = []
    for i in range(12):
        folder = tmp_path / str(i)
        folder.mkdir()
        image, record = folder / "x.png", folder / "x.json"
        image.write_bytes(b"old image")
        record.write_bytes(b"old record")
        signum = (signal.SIGTERM, signal.SIGHUP, signal.SIGINT)[i % 3]
        p = _python(_PAUSED_COMMIT, str(image), str(record), str(1 + i % 2))
        try:
            assert p.stdout.readline() == "replaced\n"
            p.send_signal(signum)
            err = _go_on(p)
        finally:
            p.kill()
        pair = (image.read_bytes(), record.read_bytes())
        assert pair in ((b"new image", b"new record"), (b"old image", b"old record")), (i, signum, pair)
        assert sorted(os.listdir(folder)) == ["x.json", "x.png"], os.listdir(folder)
        assert "Traceback" not in err
        outcomes.append(pair[0])
    assert b"new image" in outcomes  # the signal waited for the pair (it landed after a rename)


_DOUBLE_SIGNAL = """
    import os, sys, time
    from shadelab import files
    real_fsync, real_unlink = os.fsync, os.unlink
    def fsync(fd):  # the temporary file is written: the first signal comes now
        real_fsync(fd)
        print("writing", flush=True)
        time.sleep(30)
    def unlink(path):  # the cleanup is under way: the second signal comes now (then a line on stdin)
        print("unlinking", flush=True)
        sys.stdin.readline()
        real_unlink(path)
    os.fsync, os.unlink = fsync, unlink
    files.write_atomic(sys.argv[1], b"new contents")
"""


@pytest.mark.slow  # real processes or many frames: left out of `make test-fast`
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_a_doubled_signal_leaves_no_temporary_file_and_no_traceback(tmp_path, signum):
    target = tmp_path / "out.png"
    target.write_bytes(b"old contents")
    p = _python(_DOUBLE_SIGNAL, str(target))
    try:
        assert p.stdout.readline() == "writing\n"
        p.send_signal(signum)
        assert p.stdout.readline() == "unlinking\n"
        p.send_signal(signum)  # while the first one's cleanup runs
        err = _go_on(p)
    finally:
        p.kill()
    assert os.listdir(tmp_path) == ["out.png"] and target.read_bytes() == b"old contents"
    if signum == signal.SIGTERM:
        assert p.returncode == -signum and err == ""
    else:  # Python's SIGINT: KeyboardInterrupt, which this bare script does not catch (Python then
        # ends itself with SIGINT): raised once, after the cleanup, not again inside it
        assert p.returncode == -signum and err.count("KeyboardInterrupt") == 1 and "During handling" not in err


_CLI_SLOW_WRITE = """
    import os, sys, time
    real_fsync, real_unlink = os.fsync, os.unlink
    def fsync(fd):
        real_fsync(fd)
        print("writing", flush=True)
        time.sleep(30)
    def unlink(path):
        print("unlinking", flush=True)
        sys.stdin.readline()  # the second Ctrl-C comes first
        real_unlink(path)
    os.fsync, os.unlink = fsync, unlink
    from shadelab.cli import main
    sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.slow  # real processes or many frames: left out of `make test-fast`
def test_a_doubled_ctrl_c_in_the_command_line_is_status_130_without_a_traceback(tmp_path):
    image = tmp_path / "x.png"
    p = _python(_CLI_SLOW_WRITE, "render", "-o", str(image), *SMALL)
    try:
        line = p.stdout.readline()
        assert line == "writing\n", (line, p.stderr.read() if p.poll() is not None else "")
        p.send_signal(signal.SIGINT)
        assert p.stdout.readline() == "unlinking\n"
        p.send_signal(signal.SIGINT)
        err = _go_on(p, timeout=60)
    finally:
        p.kill()
    err = err.replace("shadelab: compiling the rendering kernels (first run only; cached on disk "
                                  "afterwards)...\n", "")
    assert p.returncode == 130 and err == "", err
    assert os.listdir(tmp_path) == []
