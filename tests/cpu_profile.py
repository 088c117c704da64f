"""Where the suite's CPU goes: a pytest plugin (opt-in, ``-p cpu_profile``) that writes, per
process (each xdist worker), every test's wall time and CPU time (its own process, plus
the children reaped meanwhile: an early job's subprocesses count where they are reaped)
to ``$CPUPROF_DIR/<worker>.jsonl``, and every numba compile (kernel, signature, seconds,
the test) to ``<worker>.compiles.jsonl``. The machine is shared, so CPU seconds are the
figure to compare, not wall time. docs/testing.md says how to run it:

    mkdir -p /tmp/prof && CPUPROF_DIR=/tmp/prof PYTHONPATH=tests \
        .venv/bin/python -m pytest -p cpu_profile -q -n 2 --dist loadfile
    .venv/bin/python tests/cpu_profile_report.py /tmp/prof 40
"""
import json, os, resource, time
import pytest

_rows = []
_t_start = time.perf_counter()

def _cpu():
    s = resource.getrusage(resource.RUSAGE_SELF); c = resource.getrusage(resource.RUSAGE_CHILDREN)
    return s.ru_utime + s.ru_stime, c.ru_utime + c.ru_stime

def pytest_collection_finish(session):
    s, c = _cpu()
    _rows.append({"id": "<collect>", "wall": time.perf_counter() - _t_start, "self": s, "child": c, "t": time.time()})

@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    s0, c0 = _cpu(); w0 = time.perf_counter(); t0 = time.time()
    yield
    s1, c1 = _cpu()
    _rows.append({"id": item.nodeid, "wall": time.perf_counter() - w0, "self": s1 - s0, "child": c1 - c0, "t": t0})

def _write_rows(session):
    d = os.environ.get("CPUPROF_DIR")
    if not d:
        return
    s, c = _cpu()
    _rows.append({"id": "<end>", "wall": time.perf_counter() - _t_start, "self": s, "child": c, "t": time.time()})
    name = os.environ.get("PYTEST_XDIST_WORKER", "main")
    with open(os.path.join(d, name + ".jsonl"), "w") as f:
        for r in _rows:
            f.write(json.dumps(r) + "\n")

# numba compiles in this process: (qualname, signature) -> seconds, and per test
_compiles = []
_current = ["<collect>"]
try:
    from numba.core import event as _ev
    import time as _t

    class _L(_ev.Listener):
        def __init__(self): self.start = {}
        def on_start(self, ev):
            self.start[id(ev.data.get("dispatcher"))] = _t.perf_counter()
        def on_end(self, ev):
            d = ev.data.get("dispatcher")
            t0 = self.start.pop(id(d), None)
            if t0 is not None:
                _compiles.append({"k": getattr(getattr(d, "py_func", None), "__qualname__", str(d)),
                                  "m": getattr(getattr(d, "py_func", None), "__module__", ""),
                                  "sig": str(ev.data.get("args")), "s": _t.perf_counter() - t0, "test": _current[0]})
    _ev.register("numba:compile", _L())
except Exception as e:
    print("cpuprof: no numba listener", e)


@pytest.hookimpl(hookwrapper=True, tryfirst=True)
def pytest_runtest_setup(item):
    _current[0] = item.nodeid
    yield


@pytest.hookimpl(trylast=True)
def pytest_sessionfinish(session):
    _write_rows(session)
    d = os.environ.get("CPUPROF_DIR")
    if d:
        name = os.environ.get("PYTEST_XDIST_WORKER", "main")
        with open(os.path.join(d, name + ".compiles.jsonl"), "w") as f:
            for r in _compiles:
                f.write(json.dumps(r) + "\n")
