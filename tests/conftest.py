import os

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

import math
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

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


# ---- slow subprocess work started when the tests start -------------------------------------
# A few tests spend half a minute or more in subprocesses that compile every kernel into an
# empty cache, one core busy and the other idle. Marked ``@pytest.mark.early(job=f)``, such a
# test's ``f(folder)`` (the subprocess runs, no assertions about the product) runs in one
# background thread, and the test asserts on its result (the ``early`` fixture waits for it).
# The jobs start when the first test starts, not at collection, so ``pytest --collect-only``
# (and a run whose selection has no such test, e.g. ``-m "not slow"``) starts none and waits
# for none. Jobs run one after another, in collection order; items sharing a job function
# share one run; a job that raises makes its tests error. Only selected tests' jobs run.
# Under pytest-xdist a worker runs only some of the tests it collected, so there each job
# starts when its first test needs it instead.
_EARLY: dict = {}  # job function -> Future of its result
_EARLY_FOLDERS: list = []
_EARLY_JOBS: list = []  # the selected tests' job functions, in collection order
_EARLY_POOL: list = []  # the one background thread's pool, once made


def pytest_configure(config):
    config.addinivalue_line("markers", "early(job=f): f(folder) runs in the background once the tests start; "
                                       "the test reads its result from the `early` fixture")


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config, items):
    # Every test that opens Qt widgets (pytest-qt's qtbot) takes a second or more to set a
    # window up and tear it down, and every test of an ``early`` job waits for subprocesses:
    # all of them are slow, so a new one is too without being marked by hand. tryfirst:
    # before -m deselects by marker.
    for item in items:
        if "qtbot" in getattr(item, "fixturenames", ()) or item.get_closest_marker("early") is not None:
            item.add_marker(pytest.mark.slow)
    if hasattr(config, "workerinput"):
        # Under pytest-xdist (``make test``: -n 2 --dist loadfile) the files go to the workers
        # in this order, each worker taking the next file when it is done with one. Longest
        # first, so that no long file is left to run alone at the end while the other worker
        # idles; and a file's early job starts when its first test asks for it, so the files
        # that wait for subprocesses go first of all, and those run beside the other
        # worker's tests. (Every worker sorts alike, as xdist requires; sort is stable.)
        waits = {item.path for item in items if item.get_closest_marker("early") is not None}
        items.sort(key=lambda item: (item.path not in waits, -_FILE_SECONDS.get(item.path.name, 0.0)))


# The longest files: the sum of their tests' --durations (set-up waits for early jobs
# included) in a full `-n 2 --dist loadfile` run after tests/fill_kernel_cache.py, on the
# 2-core VM loaded by other work (2026-12-24, so about 5 times an idle machine's: only the
# order counts). Used for the order above, nothing else: a file not listed comes after
# these, and a stale figure costs only balance.
_FILE_SECONDS = {
    "test_viewer_user_model.py": 317,
    "test_kernel_cache.py": 313,
    "test_single.py": 299,
    "test_user_model.py": 265,
    "test_prefill.py": 264,
    "test_buffers.py": 253,
    "test_cli_render.py": 220,
    "test_report.py": 202,
    "test_hostile_targets.py": 181,
    "test_grade_corpus.py": 170,
    "test_grade_model.py": 143,
    "test_viewer_session.py": 141,
    "test_bodies.py": 141,
    "test_hostile_io.py": 129,
    "test_hostile_scenes.py": 113,
    "test_shading_kernels.py": 112,
    "test_viewer.py": 109,
    "test_hostile.py": 86,
    "test_notebook_examples.py": 81,
    "test_albedo.py": 76,
    "test_fuzz.py": 74,
    "test_render.py": 73,
    "test_lobe.py": 68,
    "test_tessellation.py": 66,
}


def pytest_collection_finish(session):
    _EARLY_JOBS.clear()
    for item in session.items:
        marker = item.get_closest_marker("early")
        if marker is not None and marker.kwargs["job"] not in _EARLY_JOBS:
            _EARLY_JOBS.append(marker.kwargs["job"])


def _start_early(job) -> None:
    """Submit ``job`` to the background thread unless it has been already."""
    if job in _EARLY:
        return
    if not _EARLY_POOL:
        _EARLY_POOL.append(ThreadPoolExecutor(max_workers=1, thread_name_prefix="early"))
    folder = tempfile.TemporaryDirectory(prefix=f"shadelab-{job.__name__}-")
    _EARLY_FOLDERS.append(folder)
    _EARLY[job] = _EARLY_POOL[0].submit(job, Path(folder.name))


@pytest.hookimpl(tryfirst=True)
def pytest_runtestloop(session):
    # Runs only when tests are to run (not for --collect-only); the jobs then overlap the
    # other tests, as they did when they started at collection.
    if session.config.option.collectonly or hasattr(session.config, "workerinput"):
        return None
    for job in _EARLY_JOBS:
        _start_early(job)
    return None


def pytest_sessionfinish(session):
    for future in _EARLY.values():
        future.cancel()
        if not future.cancelled():
            future.exception()  # a running job is waited for before its folder goes
    for pool in _EARLY_POOL:
        pool.shutdown(wait=False)
    for folder in _EARLY_FOLDERS:
        folder.cleanup()


@pytest.fixture
def early(request):
    """The result of the test's ``early`` job (its exception, if it raised)."""
    job = request.node.get_closest_marker("early").kwargs["job"]
    _start_early(job)
    return _EARLY[job].result(timeout=1800)
