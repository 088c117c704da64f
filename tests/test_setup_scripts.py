"""The set-up and documentation scripts: `make run`'s Qt check (scripts/check_qt_libs.py)
and the writer of `make bench`'s table (benchmarks/bench_page.py)."""
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))
sys.path.insert(0, str(ROOT / "benchmarks"))

import bench_page  # noqa: E402
import check_qt_libs  # noqa: E402

LDD = """\tlinux-vdso.so.1 (0x00007ffd5b9f2000)
\tlibQt6XcbQpa.so.6 => /x/PySide6/Qt/lib/libQt6XcbQpa.so.6 (0x00007f0c)
\tlibxcb-icccm.so.4 => not found
\tlibxkbcommon-x11.so.0 => /lib/x86_64-linux-gnu/libxkbcommon-x11.so.0 (0x00007f0b)
\tlibxcb-cursor.so.0 => not found
\tlibxcb-icccm.so.4 => not found
\tlibfrobnicate.so.3 => not found
"""


def test_the_missing_libraries_are_read_from_ldd_once_each_in_order():
    assert check_qt_libs.missing_from_ldd(LDD) == ["libxcb-icccm.so.4", "libxcb-cursor.so.0", "libfrobnicate.so.3"]
    assert check_qt_libs.missing_from_ldd(LDD.replace("not found", "/lib/found.so (0x1)")) == []


def test_the_message_names_each_package_and_one_apt_get_line():
    text = check_qt_libs.message(["libxcb-icccm.so.4", "libxcb-cursor.so.0", "libfrobnicate.so.3",
                                  "libglib-2.0.so.0", "libgthread-2.0.so.0"])
    assert "libxcb-icccm.so.4  (Debian/Ubuntu package libxcb-icccm4)" in text
    assert "apt-file search libfrobnicate.so.3" in text
    apt = [line for line in text.splitlines() if "apt-get install" in line]
    assert len(apt) == 1
    # each package once (two sonames of glib share one), the unknown one left out
    assert apt[0].split("apt-get install ")[1].split() == ["libxcb-icccm4", "libxcb-cursor0", "libglib2.0-0"]


def test_the_six_libraries_issue_32_found_missing_map_to_the_readme_packages():
    readme_line = "libxcb-cursor0 libxcb-icccm4 libxcb-image0 libxcb-keysyms1 libxcb-render-util0 libxkbcommon-x11-0"
    assert [check_qt_libs.PACKAGES[name] for name in check_qt_libs.SEEN_MISSING] == readme_line.split()
    assert f"apt-get install {readme_line}" in (ROOT / "README.md").read_text()


def _run_check(tmp_path, tools: dict, **env):
    """The script in a process whose PATH holds only the given fake tools, each printing
    its text (with shell builtins only: nothing else is on that PATH)."""
    for name, output in tools.items():
        (tmp_path / f"{name}.out").write_text(output)
        tool = tmp_path / name
        tool.write_text(f"#!/bin/sh\nwhile IFS= read -r line; do printf '%s\\n' \"$line\"; done < '{tmp_path / name}.out'\n")
        tool.chmod(0o755)
    environ = {k: v for k, v in os.environ.items() if k != "QT_QPA_PLATFORM"} | {"PATH": str(tmp_path)} | env
    return subprocess.run([sys.executable, str(ROOT / "scripts" / "check_qt_libs.py")], capture_output=True,
                          text=True, env=environ, timeout=60)


@pytest.mark.skipif(check_qt_libs.xcb_plugin() is None, reason="PySide6 has no xcb plugin here")
def test_make_run_stops_with_the_packages_when_ldd_finds_libraries_missing(tmp_path):
    r = _run_check(tmp_path, {"ldd": LDD})
    assert r.returncode == 1
    assert "apt-get install libxcb-icccm4 libxcb-cursor0" in r.stderr
    ok = _run_check(tmp_path, {"ldd": "\tlibxcb.so.1 => /lib/libxcb.so.1 (0x1)\n"})
    assert (ok.returncode, ok.stderr) == (0, "")


@pytest.mark.skipif(check_qt_libs.xcb_plugin() is None, reason="PySide6 has no xcb plugin here")
def test_without_ldd_ldconfig_is_asked_for_the_six(tmp_path):
    # ldconfig -p lists every library but libxcb-keysyms.so.1
    listed = "".join(f"\t{name} (libc6,x86-64) => /lib/{name}\n" for name in check_qt_libs.SEEN_MISSING
                     if name != "libxcb-keysyms.so.1")
    r = _run_check(tmp_path, {"ldconfig": listed})
    assert r.returncode == 1
    assert r.stderr.splitlines()[1].strip() == "libxcb-keysyms.so.1  (Debian/Ubuntu package libxcb-keysyms1)"


def test_another_qt_platform_needs_no_xcb_libraries(tmp_path):
    r = _run_check(tmp_path, {"ldd": LDD}, QT_QPA_PLATFORM="offscreen")
    assert (r.returncode, r.stderr) == (0, "")


def _row(model, ours, gl, target):
    return {"width": 800, "height": 600, "segments": 64, "model": model, "triangles": 252, "coverage": 0.5071,
            "frames": 15, "rounds": 3, "shadelab_ms": min(ours), "llvmpipe_ms": min(gl),
            "shadelab_round_ms": ours, "llvmpipe_round_ms": gl, "ratio": min(ours) / min(gl),
            "round_ratios": [a / b for a, b in zip(ours, gl)], "iou": 1.0, "mean_diff": 0.0004, "target": target}


RESULT = {"machine": {"cpu": "Test CPU", "cores": 2, "python": "3.11.7", "numba": "0.68.1", "numba_threads": 2,
                      "threading_layer": "omp", "gl_renderer": "llvmpipe (test)"},
          "when": "2026-12-24 12:00 UTC", "commit": "abc1234", "load_average": [1.25, 1.0, 0.5],
          "rows": [_row("cook_torrance", [2.0, 1.5, 3.0], [4.0, 5.0, 4.5], 0.5),
                   _row("phong", [3.0, 2.5, 2.6], [4.0, 4.2, 4.4], 0.5),
                   _row("lambert", [1.0, 1.1, 1.2], [4.0, 4.0, 4.0], None)]}


def test_the_table_shows_each_rows_figures_with_their_spread_and_the_machine():
    block = bench_page.render_block(RESULT)
    lines = block.splitlines()
    assert lines[0] == "Run: 2026-12-24 12:00 UTC, commit abc1234, load average 1.25 at its start; 3 rounds of 15-frame blocks."
    assert "Test CPU, 2 cores" in lines[1] and "llvmpipe (test)" in lines[1]
    ct = next(line for line in lines if "| cook_torrance |" in line)
    # best block 1.5 of 1.5-3.0; llvmpipe 4.0 of 4.0-5.0; ratio 1.5/4 = 0.375, per round 0.5, 0.3, 0.667
    assert "| 1.50 (1.50–3.00) | 4.00 (4.00–5.00) | 0.38 (0.30–0.67) | yes |" in ct
    phong = next(line for line in lines if "| phong |" in line)
    assert "| 0.62 (0.59–0.75) | **no** |" in phong  # 2.5 / 4.0
    lambert = next(line for line in lines if "| lambert |" in line)
    assert "| 0.25 (0.25–0.30) |  |" in lambert  # no target: nothing claimed
    assert "Ratio target met in 1 of 2 rows." in lines
    assert "viewer" not in block  # a part the run did not measure is left out


def test_the_page_keeps_everything_outside_its_markers(tmp_path):
    page = tmp_path / "performance.md"
    before, after = "# Performance\n\nprose before\n", "\nprose after, kept byte for byte \u00b5\n"
    page.write_text(before + bench_page.BEGIN + "\nold table\n" + bench_page.END + after, encoding="utf-8")
    bench_page.update_page(RESULT, page)
    once = page.read_text(encoding="utf-8")
    assert once == before + bench_page.BEGIN + "\n" + bench_page.render_block(RESULT) + bench_page.END + after
    bench_page.update_page(RESULT, page)
    assert page.read_text(encoding="utf-8") == once


def test_a_page_without_its_markers_is_refused_and_left_alone(tmp_path):
    page = tmp_path / "performance.md"
    page.write_text("no markers here\n" + bench_page.END)
    with pytest.raises(SystemExit, match="markers"):
        bench_page.update_page(RESULT, page)
    assert page.read_text() == "no markers here\n" + bench_page.END


def test_the_performance_page_has_the_markers_make_bench_writes_between():
    text = (ROOT / "docs" / "performance.md").read_text(encoding="utf-8")
    assert text.count(bench_page.BEGIN) == 1 and text.count(bench_page.END) == 1
    assert text.index(bench_page.BEGIN) < text.index(bench_page.END)
