import os

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

import math

import pytest
from hypothesis import HealthCheck, settings, strategies as st

settings.register_profile("shadelab", deadline=None, max_examples=40,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("shadelab")


@st.composite
def valid_bodies(draw, steep: bool = True):
    """(a, b, height, plane): every valid plane, up to scale, is one through an axis
    point (0, 0, z0) with |(A a, B b)| < z0 (C = 1); ``frac`` near 1 is a steep cut
    that nearly touches the base rim. The coefficients are scaled by a random factor
    of either sign, which must not change the body."""
    a = draw(st.floats(0.2, 5.0))
    b = draw(st.floats(0.2, 5.0))
    h = draw(st.floats(0.3, 6.0))
    z0 = draw(st.floats(0.05, 0.95)) * h
    frac = draw(st.floats(0.0, 0.97 if steep else 0.6))
    phi = draw(st.floats(0.0, 2 * math.pi))
    r = frac * z0
    scale = draw(st.sampled_from([1.0, -1.0, 3.5, -0.25]))
    plane = tuple(scale * c for c in (r * math.cos(phi) / a, r * math.sin(phi) / b, 1.0, -z0))
    return a, b, h, plane


@pytest.fixture
def default_body():
    from shadelab import TruncatedEllipticCone

    return TruncatedEllipticCone(1.0, 0.6, 2.0, (0.0, 0.3, 1.0, -1.2))


def pytest_addoption(parser):
    parser.addoption("--update-golden", action="store_true", default=False,
                     help="rewrite tests/golden/*.png from the current renderer (look at them first!)")


@pytest.fixture
def update_golden(request):
    return request.config.getoption("--update-golden")


@pytest.fixture(scope="session")
def renderer():
    from shadelab.pipeline import Renderer

    return Renderer()
