"""The kernels are compiled per choice, only the chosen one, and cached on disk: a second
process with the same cache compiles nothing. Run in subprocesses with caches of their own,
empty before them (tests/cold_cache.py)."""
import json
import os
import subprocess
import sys

import pytest

from cold_cache import CHOICES, first_frames_into_an_empty_cache

pytestmark = pytest.mark.slow  # every kernel compiled into empty caches, in subprocesses


@pytest.mark.early(job=first_frames_into_an_empty_cache)
@pytest.mark.parametrize("choice, wanted, unwanted", CHOICES)
def test_only_the_chosen_kernel_compiles_and_the_cache_holds_it(early, choice, wanted, unwanted):
    """Per choice, a fresh process draws a frame into one kernel cache, empty before
    tests/cold_cache.py's steps (the companion's work and a first frame of the default
    scene, then the choices in turn); then one more draws every choice's frame again."""
    first, second = early["choices"][tuple(choice)]
    assert first["misses"], "a new choice must compile something"
    assert any(".entry_points.lit_entry(" in m for m in first["misses"]), first["misses"]  # counted, so checked below
    # The stages do not depend on the choice: the ones the frames before compiled are loaded.
    assert not {"shadelab.pipeline.vertex_stage._vertex_stage", "shadelab.pipeline.setup.bin_triangles",
                "shadelab.pipeline.shade_pass.shade_chunks", "shadelab.pipeline.shade_pass.shade_chunks_plain",
                "shadelab.pipeline.setup._assemble_unclipped"} & set(first["misses"]), first["misses"]
    # Explicit specialisation: the chosen terms are in the kernel, the others never compiled.
    assert wanted <= set(first["terms"]) and not (unwanted & set(first["terms"])), first["terms"]
    assert second["misses"] == [], f"recompiled with a warm cache: {second['misses']}"


# A cached kernel of shading/models.py that calls one of shading/terms.py: V-cavity G at
# n.h = 0.9, n.v = 0.3, n.l = 0.5, v.h = 0.9 is min(1, 2 (0.9)(0.3) / 0.9, ...) = 0.6.
_CALLER = r"""
import json
from shadelab.shading.models import _g_v_cavity
value = _g_v_cavity(0.0, 0.9, 0.3, 0.5, 0.9, 0.3)  # (params: unread)
print(json.dumps({"value": value, "misses": len(_g_v_cavity.stats.cache_misses)}))
"""
_G_LINE = "    return min(1.0, k * nv, k * nl) if vh > 1e-12 else 1.0\n"


def _edit_a_callee_then_the_viewer(folder):
    """_CALLER's results: run twice on a copy of the package, then after an edit of
    terms.py's G, then after an edit of the viewer. Started with the session (conftest.py)."""
    import shutil
    from shadelab.jit.kernel_cache import PACKAGE_ROOT

    src = folder / "src"
    shutil.copytree(PACKAGE_ROOT, src / "shadelab", ignore=shutil.ignore_patterns("__pycache__"))
    env = dict(os.environ, PYTHONPATH=str(src), NUMBA_CACHE_DIR=str(folder / "cache"))

    def run():
        r = subprocess.run([sys.executable, "-c", _CALLER], env=env, capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr
        return json.loads(r.stdout.strip().splitlines()[-1])

    results = [run(), run()]
    terms = src / "shadelab" / "shading" / "terms.py"
    text = terms.read_text()
    assert text.count(_G_LINE) == 1, "the G line this test edits has changed"
    terms.write_text(text.replace(_G_LINE, "    return 0.25\n"))
    results.append(run())
    viewer = src / "shadelab" / "viewer" / "window.py"
    viewer.write_text(viewer.read_text() + "\n# an edit of the viewer\n")
    return results + [run()]


@pytest.mark.early(job=_edit_a_callee_then_the_viewer)
def test_a_kernel_is_recompiled_when_a_kernel_it_calls_changes(early):
    # numba alone stamps a kernel with its own file: after terms.py changed, models.py's
    # kernel would keep the old G inlined. shadelab.kernel_cache stamps it with every
    # module outside viewer/.
    first, again, edited, viewer_edited = early
    assert first == {"value": pytest.approx(0.6), "misses": 1}
    assert again["misses"] == 0  # cached
    assert edited == {"value": 0.25, "misses": 1}  # recompiled with the new G, not served stale
    assert viewer_edited == {"value": 0.25, "misses": 0}  # the viewer holds no kernel the pipeline calls


def test_the_packages_left_out_of_the_stamp_define_no_cached_kernel_and_kernels_import_none_of_them():
    """NO_KERNELS is only safe while no disk-cached kernel lives in those packages and no
    kernel module imports from them (a constant read there is frozen into the kernel)."""
    import re

    from shadelab.jit import kernel_cache

    root = kernel_cache.PACKAGE_ROOT
    left_out = [p for p in root.rglob("*.py") if p.relative_to(root).parts[0] in kernel_cache.NO_KERNELS]
    assert any(p.relative_to(root).parts[0] == "geometry" for p in left_out)
    for path in left_out:
        if path.relative_to(root).parts[0] == "usermodel":
            continue  # a model file's kernels: cached under their own key, which covers usermodel/ (disk_cache.py)
        assert not re.search(r"cache\s*=\s*True", path.read_text()), path
    kernel_modules = [p for p in root.rglob("*.py") if p.relative_to(root).parts[0] not in kernel_cache.NO_KERNELS
                      and re.search(r"@(numba\.)?(njit|jit|vectorize|cfunc)\b", p.read_text())]
    assert len(kernel_modules) >= 8
    # usermodel/ is imported (inside functions) by the passes that build a model file's own
    # kernels, cached under their own key (usermodel/disk_cache.py); the other packages must not be read at all.
    others = [name for name in kernel_cache.NO_KERNELS if name != "usermodel"]
    pattern = re.compile(r"^\s*from\s+(shadelab)?\.*(%s)\b" % "|".join(others), re.M)
    for path in kernel_modules:
        assert not pattern.search(path.read_text()), path


def test_every_cached_kernel_is_stamped_with_its_file_and_the_package():
    import hashlib
    from pathlib import Path

    from shadelab.jit import kernel_cache
    from shadelab.pipeline.warmup import cached_kernels

    # The package's stamp as kernel_cache.py documents it, computed again here.
    root = kernel_cache.PACKAGE_ROOT
    digest = hashlib.sha256()
    for path in sorted(p for p in root.rglob("*.py") if p.relative_to(root).parts[0] not in ("viewer", "notebook", "report", "grade", "usermodel", "geometry")):
        digest.update(path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes() + b"\0")
    kernels = cached_kernels()
    assert len(kernels) >= 10
    for kernel in kernels:
        locator = kernel._cache._impl.locator
        assert isinstance(locator, kernel_cache.LOCATORS), kernel
        own = hashlib.sha256(Path(kernel.py_func.__code__.co_filename).read_bytes()).digest()
        assert locator.get_source_stamp() == (own, digest.hexdigest()), kernel


@pytest.mark.skipif(sys.platform == "win32", reason="fcntl: no index lock on Windows")
def test_the_cache_index_is_saved_and_loaded_under_a_lock(tmp_path):
    """numba numbers a new specialisation's data file from the index it has just read: two
    processes saving different specialisations of one kernel at once (pytest's two
    workers, the viewer and a command) could take the same number, and the index would
    point one signature at the other's machine code. kernel_cache holds an exclusive lock
    on the index across a whole save and a shared one across a load: here another holder
    (another open file) probes the lock from inside each step of numba's save and load."""
    import fcntl

    import shadelab  # noqa: F401  (installs the lock)
    from numba.core.caching import IndexDataCacheFile

    cache = IndexDataCacheFile(str(tmp_path), "kernel-1.py311", source_stamp="stamp")
    seen = {"save": set(), "load": set()}
    phase = []

    def probing(method):
        def run(*args):
            with open(cache._index_path + ".lock", "ab") as other:
                for kind, flag in (("exclusive", fcntl.LOCK_EX), ("shared", fcntl.LOCK_SH)):
                    try:
                        fcntl.flock(other, flag | fcntl.LOCK_NB)
                        fcntl.flock(other, fcntl.LOCK_UN)
                        seen[phase[-1]].add((method.__name__, kind, "free"))
                    except BlockingIOError:
                        seen[phase[-1]].add((method.__name__, kind, "held"))
            return method(*args)
        return run

    for step in ("_load_index", "_save_index", "_save_data", "_load_data"):
        setattr(cache, step, probing(getattr(cache, step)))
    phase.append("save")
    cache.save("signature A", ("code A",))
    cache.save("signature B", ("code B",))
    phase.append("load")
    assert cache.load("signature A") == ("code A",) and cache.load("signature B") == ("code B",)
    # Saving (reading the index, writing it, writing the data): no other holder at all.
    assert seen["save"] == {(step, kind, "held") for step in ("_load_index", "_save_index", "_save_data")
                            for kind in ("exclusive", "shared")}, seen
    # Loading (the index, then the data): other readers, no writer.
    assert seen["load"] == {(step, kind, state) for step in ("_load_index", "_load_data")
                            for kind, state in (("exclusive", "held"), ("shared", "free"))}, seen
