import os

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
# Model files' kernels (usermodel/disk_cache.py) are cached inside the clone while the
# suite runs, not in the user's cache folder (~/.cache/numba/shadelab-user-models): a
# clean clone's run then compiles every model file as a fresh machine does, and no run's
# figures or results depend on what an earlier run of any checkout left there. (Tests of
# a cold model cache set their own folder.)
os.environ.setdefault("SHADELAB_MODEL_CACHE_DIR", os.path.join(
    os.path.dirname(os.path.dirname(os.path.abspath(__file__))), ".pytest_cache", "shadelab-user-models"))

import json
import math
import pickle
import shutil
import tempfile
import time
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
    parser.addoption("--update-file-seconds", action="store_true", default=False,
                     help="rewrite tests/file_seconds.json (the order the files go to xdist's workers) "
                          "from this run's durations; run the whole suite")


@pytest.fixture
def update_golden(request):
    return request.config.getoption("--update-golden")


@pytest.fixture(scope="session")
def renderer():
    from shadelab.pipeline import Renderer

    return Renderer()


# ---- slow subprocess work started when the tests start -------------------------------------
# A few tests assert on subprocess work of half a minute or more (every kernel compiled into
# an empty cache, the notebooks executed). Marked ``@pytest.mark.early(job=f)``, such a test
# reads ``f(folder)``'s result (the subprocess runs; no assertions about the product) from the
# ``early`` fixture; tests in several files may name one job (tests/cold_cache.py), which then
# runs once for all of them. The jobs start when the tests start, not at collection, so
# ``pytest --collect-only`` (and a run whose selection has none of them, e.g. -m "not slow")
# starts none and waits for none; only the selected tests' jobs run, one after another in one
# background thread, their subprocesses beside the tests; a job that raises makes its tests
# error.
# Under pytest-xdist each worker's thread goes through the same list of jobs and runs each one
# that no other worker has taken (a lock file in a folder the controller makes for the run,
# pytest_configure_node), so the two workers run different jobs at once; a worker whose
# test needs a job the other ran waits for that lock and reads the result from the folder.
# The tests that read a job's result are sorted after the other files (below), so that by
# then it is usually there.
try:
    import fcntl
except ImportError:  # no lock: each process runs the jobs its tests need itself
    fcntl = None

_EARLY: dict = {}  # job function -> Future of (ok, result or exception), or _ELSEWHERE
_ELSEWHERE = "another worker runs it"
_EARLY_JOBS: list = []  # the selected tests' job functions, in the order the files run
_EARLY_POOL: list = []  # the one background thread's pool, once made
_EARLY_ROOT: list = []  # this run's folder for the jobs' files and results
_EARLY_OWNED: list = []  # the TemporaryDirectory this process made (and removes)


def pytest_configure(config):
    config.addinivalue_line("markers", "early(job=f): f(folder) runs in the background once the tests start; "
                                       "the test reads its result from the `early` fixture")


def _early_root(config) -> Path:
    if not _EARLY_ROOT:
        given = getattr(config, "workerinput", {}).get("shadelab_early_root")
        if given is None:
            _EARLY_OWNED.append(tempfile.TemporaryDirectory(prefix="shadelab-early-"))
            given = _EARLY_OWNED[0].name
        _EARLY_ROOT.append(Path(given))
    return _EARLY_ROOT[0]


@pytest.hookimpl(optionalhook=True)
def pytest_configure_node(node):
    """pytest-xdist's controller, for each worker: the run's one folder for the jobs."""
    node.workerinput["shadelab_early_root"] = str(_early_root(node.config))


def _job_name(job) -> str:
    return f"{job.__module__}.{job.__qualname__}"


def _run_job(job, folder: Path) -> tuple:
    try:
        return True, job(folder)
    except BaseException as error:  # the tests that read it error with it
        return False, error


def _store(path: Path, outcome: tuple) -> None:
    try:
        data = pickle.dumps(outcome)
    except Exception:
        data = pickle.dumps((False, RuntimeError(f"the early job's result could not be kept: {outcome!r:.2000}")))
    part = path.with_suffix(".part")
    part.write_bytes(data)
    os.replace(part, path)


def _claim_and_run(job, root: Path):
    """In the background thread: run ``job`` unless another process has it (then _ELSEWHERE)."""
    name = _job_name(job)
    folder, result = root / name, root / f"{name}.pickle"
    if fcntl is None:
        folder.mkdir(exist_ok=True)
        return _run_job(job, folder)
    with open(root / f"{name}.lock", "ab") as lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return _ELSEWHERE
        if result.exists():
            return _ELSEWHERE  # done already
        folder.mkdir()
        outcome = _run_job(job, folder)
        _store(result, outcome)
        return outcome


def _read_elsewhere(job, root: Path) -> tuple:
    """Wait for the process running ``job`` (its lock), then read its result; run it here
    if that process ended without one (a crashed worker)."""
    name = _job_name(job)
    result = root / f"{name}.pickle"
    with open(root / f"{name}.lock", "ab") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not result.exists():
            folder = root / name
            shutil.rmtree(folder, ignore_errors=True)
            folder.mkdir()
            _store(result, _run_job(job, folder))
        return pickle.loads(result.read_bytes())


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
        # idles; the files that read an early job's result after the others, so that the
        # jobs (started with the tests) are done by then. (Every worker sorts alike, as xdist
        # requires; sort is stable.)
        seconds = file_seconds()
        waits = {item.path for item in items if item.get_closest_marker("early") is not None}
        # A file the table does not know yet (a new one) goes before the known ones: if it is
        # short that costs nothing, if it is long it would have been the tail.
        items.sort(key=lambda item: (item.path in waits, -seconds.get(item.path.name, math.inf)))


FILE_SECONDS = Path(__file__).with_name("file_seconds.json")


def file_seconds() -> dict:
    """Each test file's seconds in a full run (tests/file_seconds.json, which
    ``pytest --update-file-seconds`` rewrites for the files it ran): only the order counts,
    and a stale or missing figure costs only balance."""
    try:
        return json.loads(FILE_SECONDS.read_text())["seconds"]
    except (OSError, ValueError, KeyError):
        return {}


_RUN_SECONDS: dict = {}  # file name -> seconds of its tests in this run, early waits left out


def pytest_runtest_logreport(report):
    # In the controller under xdist (it receives every worker's reports), else in the run.
    if report.when in ("setup", "call", "teardown"):
        waited = sum(v for k, v in report.user_properties if k == "early_wait_s") if report.when == "setup" else 0.0
        name = Path(report.nodeid.split("::")[0]).name
        _RUN_SECONDS[name] = _RUN_SECONDS.get(name, 0.0) + max(0.0, report.duration - waited)


def pytest_collection_finish(session):
    _EARLY_JOBS.clear()
    for item in session.items:
        marker = item.get_closest_marker("early")
        if marker is not None and marker.kwargs["job"] not in _EARLY_JOBS:
            _EARLY_JOBS.append(marker.kwargs["job"])


def _start_early(config) -> None:
    """Submit the selected tests' jobs to the background thread, once."""
    if _EARLY_POOL:
        return
    _EARLY_POOL.append(ThreadPoolExecutor(max_workers=1, thread_name_prefix="early"))
    root = _early_root(config)
    for job in _EARLY_JOBS:
        _EARLY[job] = _EARLY_POOL[0].submit(_claim_and_run, job, root)


@pytest.hookimpl(tryfirst=True)
def pytest_runtestloop(session):
    # Runs only when tests are to run (not for --collect-only); the jobs then overlap the
    # tests. (pytest-xdist's controller collects nothing: it has no jobs.)
    if not session.config.option.collectonly and _EARLY_JOBS:
        _start_early(session.config)
    return None


def pytest_sessionfinish(session):
    for future in _EARLY.values():
        future.cancel()
        if not future.cancelled():
            future.exception()  # a running job is waited for before its folder goes
    for pool in _EARLY_POOL:
        pool.shutdown(wait=False)
    if session.config.getoption("--update-file-seconds") and not hasattr(session.config, "workerinput"):
        _write_file_seconds(session)


def pytest_unconfigure(config):
    for folder in _EARLY_OWNED:  # under xdist the controller's: after every worker has ended
        folder.cleanup()


def _write_file_seconds(session) -> None:
    if session.testsfailed or not _RUN_SECONDS:
        print("\n--update-file-seconds: not written (tests failed or none ran)")
        return
    # The files this run ran replace their entries; the others are kept (a run of some files
    # refreshes those). A file that no longer exists is dropped.
    here = Path(__file__).parent
    merged = {name: s for name, s in file_seconds().items() if (here / name).exists()}
    merged.update(_RUN_SECONDS)
    table = {"about": "each test file's seconds in one full run (-n 2 --dist loadfile after "
                      "tests/fill_kernel_cache.py), early-job waits left out; written by pytest "
                      "--update-file-seconds; only the order counts (tests/conftest.py)",
             "seconds": {name: round(s, 1) for name, s in sorted(merged.items(), key=lambda kv: -kv[1])}}
    FILE_SECONDS.write_text(json.dumps(table, indent=1) + "\n")
    print(f"\n--update-file-seconds: wrote {FILE_SECONDS}")


@pytest.fixture
def early(request, record_property):
    """The result of the test's ``early`` job (its exception, if it raised)."""
    job = request.node.get_closest_marker("early").kwargs["job"]
    _start_early(request.config)  # a test run without pytest_runtestloop (e.g. in-process by a plugin)
    start = time.perf_counter()
    outcome = _EARLY[job].result(timeout=1800)
    if outcome is _ELSEWHERE:
        outcome = _read_elsewhere(job, _early_root(request.config))
    record_property("early_wait_s", time.perf_counter() - start)
    ok, value = outcome
    if not ok:
        raise value
    return value
