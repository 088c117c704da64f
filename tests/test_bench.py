"""`make bench`'s viewer drag (benchmarks/bench_llvmpipe.py) runs on settings of its own."""
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

import bench_llvmpipe  # noqa: E402


@pytest.mark.slow  # a viewer drag
def test_the_benchmark_drag_leaves_the_users_viewer_settings_alone(tmp_path, monkeypatch):
    """The window the drag opens would restore the user's saved layout (what it measures
    would depend on it) and overwrite it on closing: its settings live elsewhere."""
    config = tmp_path / "config"
    saved = config / "shadelab" / "shadelab.ini"
    saved.parent.mkdir(parents=True)
    saved.write_text("[General]\nexport_dir=/somewhere/the/user/chose\n")
    before = {p: p.read_bytes() for p in config.rglob("*") if p.is_file()}
    monkeypatch.setenv("XDG_CONFIG_HOME", str(config))
    drag = bench_llvmpipe.viewer_drag_fps(160, 120, 8, seconds=0.3, rounds=1)
    assert drag["rounds"] and drag["frame_sizes"]  # the drag ran and showed frames
    assert {p: p.read_bytes() for p in config.rglob("*") if p.is_file()} == before
