"""The example notebooks (examples/*.ipynb) run under nbmake, and their HTML export
(``jupyter nbconvert --to html``) keeps a PNG for every scene they show; the view's
exported output is its last frame."""
from __future__ import annotations

import ast
import base64
import io
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
NOTEBOOKS = sorted(p.name for p in EXAMPLES.glob("*.ipynb"))
_FIGURE = re.compile(r'<figure class="shadelab-scene".*?</figure>', re.S)
_PNG = re.compile(r'src="data:image/png;base64,([A-Za-z0-9+/=\s]+)"')


def _run_and_export(folder: Path) -> dict:
    """Copies of the notebooks executed in place by nbmake (--overwrite keeps the outputs),
    then exported by ``jupyter nbconvert --to html``."""
    for name in NOTEBOOKS:
        shutil.copy(EXAMPLES / name, folder / name)
    env = dict(os.environ, MPLBACKEND="module://matplotlib_inline.backend_inline")
    run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "--nbmake", "--overwrite",
                          *NOTEBOOKS], cwd=folder, env=env, capture_output=True, text=True, timeout=1800)
    out = {"rc": run.returncode, "log": (run.stdout + run.stderr)[-6000:], "executed": {}, "html": {}}
    # One nbconvert process exports them all (a process of its own cost 1-2 CPU-s to start).
    subprocess.run([sys.executable, "-m", "nbconvert", "--to", "html", *NOTEBOOKS], cwd=folder, env=env, check=True,
                   capture_output=True, timeout=300)
    for name in NOTEBOOKS:
        out["executed"][name] = json.loads((folder / name).read_text())
        out["html"][name] = (folder / name.replace(".ipynb", ".html")).read_text()
    return out


def _decode(b64: str) -> np.ndarray:
    from PIL import Image

    with Image.open(io.BytesIO(base64.b64decode(b64))) as im:
        assert im.format == "PNG"
        return np.asarray(im.convert("RGB"))


def _outputs(nb: dict):
    for cell in nb["cells"]:
        if cell["cell_type"] == "code":
            yield from cell["outputs"]


def _text(value) -> str:
    return "".join(value) if isinstance(value, list) else value


pytestmark = [pytest.mark.slow, pytest.mark.early(job=_run_and_export)]  # about a minute of subprocesses


def test_there_are_the_two_example_notebooks():
    assert NOTEBOOKS == ["compare_models.ipynb", "lab_walkthrough.ipynb"]


def test_the_example_notebooks_run_under_nbmake(early):
    assert early["rc"] == 0, early["log"]
    errors = [o for nb in early["executed"].values() for o in _outputs(nb) if o["output_type"] == "error"]
    assert errors == []


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_the_html_export_holds_a_png_for_every_scene_shown(early, name):
    # The scenes a notebook showed, counted in the executed notebook (their text/plain is
    # the Scene's repr), against the figures with a decodable PNG in the exported page.
    shown = [o for o in _outputs(early["executed"][name])
             if o["output_type"] in ("execute_result", "display_data")
             and _text(o["data"].get("text/plain", "")).startswith("Scene(")]
    assert len(shown) >= (11 if name == "lab_walkthrough.ipynb" else 5)
    figures = _FIGURE.findall(early["html"][name])
    assert len(figures) == len(shown)
    for figure in figures:
        (png,) = _PNG.findall(figure)
        image = _decode(png)
        assert image.shape == (240, 320, 3) and image.std() > 5  # a frame with something drawn in it


def test_the_exported_view_shows_its_last_frame(early):
    from shadelab import Renderer, Scene

    nb = early["executed"]["lab_walkthrough.ipynb"]
    (line,) = [_text(o["text"]) for o in _outputs(nb) if o["output_type"] == "stream"
               and "rotation after the drag" in _text(o["text"])]
    rotation = ast.literal_eval(line.split(":", 1)[1].strip())
    page = early["html"]["lab_walkthrough.ipynb"]
    (snapshot,) = re.findall(r'<div class="shadelab-view-snapshot".*?</div></div>', page, re.S)
    assert '<body class="jp-Notebook"' in page  # which the snapshot's style rule shows it under
    scene = Scene.default().replace(render__width=320, render__height=240, object__rotation=rotation)
    expected = Renderer().render(scene, 320, 240, light_marker=True)
    assert np.array_equal(_decode(_PNG.findall(snapshot)[0]), expected)
    assert rotation != Scene.default()["object.rotation"]  # the frame after the drag, not the first one
