"""The true body: plane classification and exact measures against independent integrals."""
import math

import numpy as np
import pytest
from hypothesis import given
from scipy import integrate, optimize

from shadelab import SceneError, TruncatedEllipticCone

from conftest import valid_bodies


def frustum_volume(a, b, h, z0):
    return math.pi * a * b / 3 * (h - (h - z0) ** 3 / h ** 2)


def test_frustum_volume_and_top_area_closed_form():
    a, b, h, z0 = 1.3, 0.7, 2.5, 0.9
    body = TruncatedEllipticCone(a, b, h, (0, 0, 1, -z0))
    assert body.volume() == pytest.approx(frustum_volume(a, b, h, z0), rel=1e-13)
    assert body.top_cap_area() == pytest.approx(math.pi * a * b * (1 - z0 / h) ** 2, rel=1e-13)


def test_circular_frustum_lateral_area_closed_form():
    # Right circular frustum: pi (r1 + r2) * slant height.
    r, h, z0 = 1.0, 2.0, 0.8
    body = TruncatedEllipticCone(r, r, h, (0, 0, 1, -z0))
    r2 = r * (1 - z0 / h)
    assert body.lateral_area() == pytest.approx(math.pi * (r + r2) * math.hypot(z0, r - r2), rel=1e-12)


def _volume_by_quadrature(a, b, h, plane):
    """Integrate the column height over the base ellipse (scipy, polar-elliptic coords)."""
    A, B, C, D = plane

    def column(r, th):
        x, y = a * r * math.cos(th), b * r * math.sin(th)
        z_cone = h * (1 - r)
        z_plane = -(A * x + B * y + D) / C
        return max(0.0, min(z_cone, z_plane)) * a * b * r

    value, _ = integrate.dblquad(column, 0, 2 * math.pi, 0, 1, epsabs=1e-11, epsrel=1e-11)
    return value


@pytest.mark.parametrize("plane", [(0, 0.3, 1, -1.2), (0.8, -0.4, 1, -1.0), (-1.2, 0.9, 2, -1.9)])
def test_oblique_volume_matches_quadrature(plane):
    body = TruncatedEllipticCone(1.1, 0.6, 2.0, plane)
    assert body.volume() == pytest.approx(_volume_by_quadrature(1.1, 0.6, 2.0, plane), rel=1e-7)


def _lateral_area_by_quadrature(a, b, h, plane):
    """The cone as a graph z = h (1 - rho) over the base; the cut radius found by root finding."""
    A, B, C, D = plane

    def r_cut(th):
        f = lambda r: C * h * (1 - r) + A * a * r * math.cos(th) + B * b * r * math.sin(th) + D
        return optimize.brentq(f, 1e-12, 1.0, xtol=1e-15)

    def element(r, th):
        # z_x = -h x / (a^2 rho), z_y = -h y / (b^2 rho); x = a r cos, y = b r sin, rho = r
        zx = -h * math.cos(th) / a
        zy = -h * math.sin(th) / b
        return math.sqrt(1 + zx * zx + zy * zy) * a * b * r

    value, _ = integrate.dblquad(element, 0, 2 * math.pi, r_cut, 1, epsabs=1e-11, epsrel=1e-11)
    return value


def test_oblique_lateral_area_matches_quadrature():
    plane = (0.8, -0.4, 1, -1.0)
    body = TruncatedEllipticCone(1.1, 0.6, 2.0, plane)
    assert body.lateral_area() == pytest.approx(_lateral_area_by_quadrature(1.1, 0.6, 2.0, plane), rel=1e-8)


@given(valid_bodies())
def test_top_points_lie_on_plane_and_cone(params):
    a, b, h, plane = params
    body = TruncatedEllipticCone(a, b, h, plane)
    t = np.linspace(0, 2 * np.pi, 97)
    p = body.top_point(t)
    A, B, C, D = plane
    scale = math.sqrt(A * A + B * B + C * C) * max(a, b, h)
    assert np.all(np.abs(p @ np.array([A, B, C]) + D) <= 1e-12 * scale)
    rho = np.hypot(p[:, 0] / a, p[:, 1] / b)
    assert np.allclose(rho, 1 - p[:, 2] / h, atol=1e-12)
    assert np.all((p[:, 2] > 0) & (p[:, 2] < h))


@pytest.mark.parametrize("plane, words", [
    ((0, 0, 0, 1), "degenerate"),
    ((0, 0, 0, 0), "degenerate"),
    ((0, 0, 1, -2), "apex"),          # through the apex
    ((1, 0, 0, 0), "apex"),           # a vertical plane through the axis
    ((1, 0, 1, -2), "apex"),          # any plane through (0, 0, 2)
    ((0, 0, 1, 1), "below the base"),
    ((0, 0, 1, -3), "above the apex"),
    ((1, 0, 0, -1.5), "misses the cone"),   # x = 1.5, beside the cone
    ((0, 0, 1, 0), "base plane"),
    ((1, 0, 1, -1), "touches the base rim"),  # through (1, 0, 0)
    ((0.5, 0, 1, -0.3), "crosses the base"),
    ((1, 0, 0, -0.5), "crosses the base"),    # vertical, through the base
])
def test_bad_planes_say_which(plane, words):
    with pytest.raises(SceneError, match=words) as info:
        TruncatedEllipticCone(1.0, 0.6, 2.0, plane)
    assert "body.plane" in str(info.value)


@pytest.mark.parametrize("name, value", [("a", 0), ("a", -1.0), ("b", math.nan), ("height", math.inf),
                                         ("a", True), ("b", "1")])
def test_bad_sizes(name, value):
    kwargs = dict(a=1.0, b=0.6, height=2.0, plane=(0, 0, 1, -1))
    kwargs[name] = value
    with pytest.raises(SceneError, match=f"body.{name}"):
        TruncatedEllipticCone(**kwargs)


def test_plane_with_nan_refused():
    with pytest.raises(SceneError, match="body.plane"):
        TruncatedEllipticCone(1, 1, 1, (0, 0, math.nan, -0.5))
