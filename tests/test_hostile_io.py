"""Issue 9, the causes that need real processes and files: signals during a write, standard
output that is full, closed or a broken pipe, a display that cannot be opened, and output
that is all or nothing."""
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from inprocess import assert_clean, run_main
from shadelab import files

SMALL = ("--set", "render.width=24", "--set", "render.height=18", "--set", "tessellation.segments=12")
SRC = str(Path(__file__).resolve().parents[1] / "src")


def shadelab(*args, env=None, **kwargs):
    """The command line in a fresh interpreter (this worktree's sources)."""
    env = dict(os.environ if env is None else env, PYTHONPATH=SRC)
    code = "import sys; from shadelab.cli import main; sys.exit(main())"
    return subprocess.run([sys.executable, "-c", code, *args], env=env, timeout=120, **kwargs)


def one_error_line(r) -> str:
    assert r.returncode == 2, (r.returncode, r.stderr)
    lines = r.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("shadelab: error: "), r.stderr
    return lines[0]


# 11. Standard output ---------------------------------------------------------------------------
@pytest.mark.slow  # real processes
def test_a_full_stdout_is_one_line_and_status_2():
    with open("/dev/full", "w") as full:
        r = shadelab("scene", stdout=full, stderr=subprocess.PIPE, text=True)
    assert "No space left on device" in one_error_line(r)


@pytest.mark.slow  # real processes
def test_a_closed_stdout_is_one_line_and_status_2():
    r = subprocess.run(["sh", "-c", f'exec "$0" -c "$1" info >&-', sys.executable,
                        "import sys; from shadelab.cli import main; sys.exit(main())"],
                       env=dict(os.environ, PYTHONPATH=SRC), capture_output=True, text=True, timeout=120)
    assert "standard output" in one_error_line(r)


@pytest.mark.slow  # real processes
@pytest.mark.parametrize("command", [["info"], ["scene"], ["info", "--json"], ["--help"], ["plot", "lobe", "--json"]])
def test_a_broken_pipe_exits_quietly(command):
    read, write = os.pipe()
    os.close(read)  # the reader is gone before anything is written, as with `| head -0`
    try:
        r = shadelab(*command, stdout=write, stderr=subprocess.PIPE, text=True)
    finally:
        os.close(write)
    assert r.stderr == "" and r.returncode == 141


# 12. A display that cannot be opened ------------------------------------------------------------
@pytest.mark.slow  # real processes
def test_a_display_with_no_server_is_one_line_naming_it():
    free = next(n for n in range(170, 400) if not os.path.exists(f"/tmp/.X11-unix/X{n}"))
    env = {k: v for k, v in os.environ.items() if k not in ("QT_QPA_PLATFORM", "WAYLAND_DISPLAY")}
    r = shadelab("view", env=dict(env, DISPLAY=f":{free}"), capture_output=True, text=True)
    line = one_error_line(r)
    assert f'":{free}"' in line and "shadelab render" in line
    r = shadelab("view", env={k: v for k, v in env.items() if k != "DISPLAY"}, capture_output=True, text=True)
    assert "DISPLAY is not set" in one_error_line(r)


# Signals during a write (debatable: decided, the temporary file is removed) --------------------------
_SLOW_WRITER = textwrap.dedent("""
    import os, sys, time
    from shadelab import files
    real_fsync = os.fsync
    def slow_fsync(fd):  # the write is under way: the temporary file exists now
        real_fsync(fd)
        print("writing", flush=True)
        time.sleep(60)
    os.fsync = slow_fsync
    files.write_atomic(sys.argv[1], b"new contents")
""")


@pytest.mark.slow  # real processes
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP])
def test_a_signal_during_a_write_removes_the_temporary_file(tmp_path, signum):
    target = tmp_path / "out.png"
    target.write_bytes(b"old contents")
    p = subprocess.Popen([sys.executable, "-c", _SLOW_WRITER, str(target)], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, env=dict(os.environ, PYTHONPATH=SRC))
    try:
        assert p.stdout.readline() == "writing\n"
        assert len(os.listdir(tmp_path)) == 2  # the target and the temporary file
        p.send_signal(signum)
        p.wait(timeout=30)
    finally:
        p.kill()
    assert p.returncode == -signum  # ended by the signal, as it would have been
    assert os.listdir(tmp_path) == ["out.png"] and target.read_bytes() == b"old contents"
    assert p.stderr.read() == ""


# All or nothing ----------------------------------------------------------------------------------
@pytest.mark.parametrize("record", ["no/such/f.json", "folder"])  # found before / while writing
def test_a_bad_frame_json_path_leaves_the_old_image(tmp_path, record):
    image = tmp_path / "x.png"
    image.write_bytes(b"old image")
    (tmp_path / "folder").mkdir()
    r = run_main("render", "-o", str(image), "--frame-json", str(tmp_path / record), *SMALL)
    assert_clean(r)
    assert r.status == 2 and image.read_bytes() == b"old image"
    assert sorted(os.listdir(tmp_path)) == ["folder", "x.png"] and os.listdir(tmp_path / "folder") == []


@pytest.mark.parametrize("second", ["x.png", "./x.png", "link.png"])
def test_the_same_path_twice_is_refused(tmp_path, second, monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path("x.png").write_bytes(b"old image")
    os.symlink("x.png", "link.png")
    r = run_main("render", "-o", "x.png", "--frame-json", second, *SMALL)
    assert_clean(r)
    assert r.status == 2 and "same file" in r.err
    assert Path("x.png").read_bytes() == b"old image"


def test_a_failed_rename_undoes_the_ones_before(tmp_path, monkeypatch):
    a, b = tmp_path / "a.png", tmp_path / "b.json"
    a.write_bytes(b"old a")
    real_replace, calls = os.replace, []

    def replace(src, dst):
        calls.append(dst)
        if len(calls) == 2:  # the second target's rename fails
            raise OSError(5, "Input/output error")
        return real_replace(src, dst)

    monkeypatch.setattr(os, "replace", replace)
    with pytest.raises(files.SceneError, match="cannot write"):
        files.write_files([(a, b"new a"), (b, b"new b")])
    monkeypatch.setattr(os, "replace", real_replace)
    assert a.read_bytes() == b"old a" and not b.exists()
    assert os.listdir(tmp_path) == ["a.png"]  # no temporary or backup file left


def test_both_outputs_are_written_together(tmp_path):
    image, record = tmp_path / "x.png", tmp_path / "x.json"
    r = run_main("render", "-o", str(image), "--frame-json", str(record), *SMALL)
    assert r.status == 0 and image.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and record.read_text()[0] == "{"
    assert sorted(os.listdir(tmp_path)) == ["x.json", "x.png"]


def test_a_folder_as_output_is_refused(tmp_path):
    (tmp_path / "d.png").mkdir()
    r = run_main("render", "-o", str(tmp_path / "d.png"), *SMALL)
    assert_clean(r)
    assert r.status == 2 and "is a folder" in r.err
