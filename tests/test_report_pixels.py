"""report/pixels.py's cap pixel on the torus hull (not a quadric body): found on a cut the
camera sees, on a polygon whose corners lie on the cutting plane; none where the plane
misses the body (a disc parallel to it is not its cap)."""
from __future__ import annotations

import numpy as np
import pytest

from shadelab import Scene
from shadelab.pipeline.renderer import Renderer
from shadelab.report.pixels import default_pixels


def _torus_scene(planes):
    return Scene.default().updated({"body.kind": "torus_hull", "body.a": 1.0, "body.b": 0.35, "body.planes": planes,
                                    "render.width": 160, "render.height": 120})


@pytest.fixture(scope="module")
def renderer():
    return Renderer()


def _polygon_corners(mesh, k):
    return mesh.positions[mesh.polygon_indices[mesh.polygon_offsets[k]:mesh.polygon_offsets[k + 1]]]


@pytest.mark.parametrize("plane", [[0.0, 0.0, 1.0, -0.1], [0.0, -1.0, 0.0, -0.5], [0.0, -0.6, 0.8, -0.2]])
def test_a_cut_torus_hull_gets_a_cap_pixel_on_its_cut_face(renderer, plane):
    buffers = renderer.render_buffers(_torus_scene([plane]))
    chosen = dict(default_pixels(buffers, renderer.mesh))
    assert "cap" in chosen
    x, y = chosen["cap"]
    assert buffers["mask"][y, x]
    corners = _polygon_corners(renderer.mesh, int(buffers["polygon"][y, x]))
    n = np.array(plane[:3]) / np.linalg.norm(plane[:3])
    assert len(corners) >= 3
    assert np.abs(corners @ n + plane[3] / np.linalg.norm(plane[:3])).max() <= 1e-12


def test_a_plane_that_misses_the_torus_hull_gives_no_cap(renderer):
    # z <= 5 keeps the whole hull: the top disc has the plane's normal but is not on it.
    buffers = renderer.render_buffers(_torus_scene([[0.0, 0.0, 1.0, -5.0]]))
    assert "cap" not in dict(default_pixels(buffers, renderer.mesh))
    # Uncut: no cap either.
    buffers = renderer.render_buffers(_torus_scene([]))
    assert "cap" not in dict(default_pixels(buffers, renderer.mesh))
