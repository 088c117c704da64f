"""The README's claim about the certificate at the base rim, checked against distances
measured independently (trimesh's closest points on the polyhedron): the closed-form bound
is the exact distance; where the sampled fallback applies it over-states, by at most
max(a, b) * (segment angle) / 512, and never under-states."""
import math

import numpy as np
import pytest
import trimesh

from shadelab import TruncatedEllipticCone
from shadelab.geometry.deviation import segment_deviations
from shadelab.geometry.tessellate import build_mesh, uniform_angles


def measured_base_deviation(body, t, samples=8000):
    """Per segment, the largest distance from base rim points to the polyhedron."""
    mesh = build_mesh(body, t, 0.0, None).to_trimesh(merge=True)
    ts = np.linspace(0.0, 2 * math.pi, samples, endpoint=False)
    _, dist, _ = trimesh.proximity.closest_point(mesh, body.base_point(ts))
    segment = np.searchsorted(np.append(t, 2 * math.pi), ts, side="right") - 1
    return np.array([dist[segment == i].max() for i in range(len(t))])


@pytest.mark.parametrize("a, b, n", [(1.0, 0.6, 16), (4.0, 1.0, 4), (1.0, 6.0, 4)])
def test_closed_form_base_bound_is_the_exact_distance(a, b, n):
    body = TruncatedEllipticCone(a, b, 2.0, (0.0, 0.3 / b, 1.0, -1.2))
    t = uniform_angles(n)
    bound, _ = segment_deviations(body, t)
    measured = measured_base_deviation(body, t)
    assert np.all(bound >= measured * (1 - 1e-12))
    np.testing.assert_allclose(bound, measured, rtol=2e-5)  # the sampling's own error is below 1e-5


@pytest.mark.parametrize("n", [3, 5])
def test_sampled_fallback_over_states_within_its_documented_bound(n):
    # b = 6 a, 3 or 5 segments uniform in angle: the arc may project outside its chord.
    a, b = 1.0, 6.0
    body = TruncatedEllipticCone(a, b, 2.0, (0.0, 0.05, 1.0, -1.2))
    t = uniform_angles(n)
    bound, _ = segment_deviations(body, t)
    measured = measured_base_deviation(body, t)
    assert np.all(bound >= measured * (1 - 1e-12))  # still certified
    over = bound - measured
    assert over.max() > 0.005 * measured.max()  # not exact: the README must not say it is
    # (plus the measurement's own shortfall: its samples can miss the peak by ~1e-5)
    assert over.max() <= max(a, b) * (2 * math.pi / n) / 512 + 1e-5 * measured.max()
