"""The on-disk kernel cache is keyed by all of shadelab's kernel sources, not by each
kernel's own file.

numba stamps a cached kernel with a hash of the one file that defines it. A kernel that
calls kernels of other files keeps their machine code inlined, so when only those files
change numba serves the old code: after Blinn-Phong's power was rewritten in
shading/terms.py, ``shade_per_pixel`` (pipeline/shade_pass.py) went on running the old
one, in images and in timings, until its cache was deleted by hand. A user on a git
checkout would see the same after a pull.

``install`` (run by shadelab/__init__.py, before any kernel is defined) puts a locator
in front of numba's own for shadelab's files: the same cache directories, but each kernel
stamped with its own file and a hash of every module outside the packages in NO_KERNELS
(viewer/, notebook/, report/, grade/: their files hold no kernel; usermodel/: its kernels, a model file's, are cached under a key of their own, usermodel/disk_cache.py: the file's sha256, this stamp and usermodel's sources). Any change there recompiles all kernels once; the
first frame shows its progress as on a first run.

Processes that share a cache (the viewer and a command beside it, pytest's workers and the
subprocesses of its tests) take turns at each kernel's index (``lock_the_index``): numba
numbers a new specialisation's data file by the index it read, so two processes saving
different specialisations of one kernel at once could give both the same number, and the
index would then point one signature at the other's machine code.

Limits: the stamp is taken once a process, when the first kernel is defined (files that
change while a process runs are seen by the next one). A package imported from a zip file,
or a NUMBA_CACHE_LOCATOR_CLASSES setting, leaves numba's own per-file stamps in force.
"""
from __future__ import annotations

import contextlib
import functools
import hashlib
from pathlib import Path

try:
    import fcntl
except ImportError:  # Windows: numba's own unlocked index
    fcntl = None

from numba.core import caching

__all__ = ["install", "sources_stamp", "PACKAGE_ROOT", "index_lock"]

PACKAGE_ROOT = Path(__file__).resolve().parents[1]  # shadelab/


def _numba(name: str):
    """numba.core.caching's class ``name`` (before numba 0.6x it had a leading underscore)."""
    return getattr(caching, name, None) or getattr(caching, "_" + name)


# Packages that define no kernel the pipeline calls (they only call it): editing them
# recompiles nothing.
# usermodel/: its kernels (a student's model file) are cached under their own key, which
# holds this stamp and usermodel's sources (usermodel/disk_cache.py).
# geometry/: plain NumPy; no kernel calls into it or reads its constants, and the bodies'
# code is edited often (each edit used to recompile every kernel, ~30 CPU-s).
NO_KERNELS = ("viewer", "notebook", "report", "grade", "usermodel", "geometry")


def _kernel_sources(root: Path) -> list[Path]:
    return sorted(p for p in root.rglob("*.py") if p.relative_to(root).parts[0] not in NO_KERNELS)


@functools.lru_cache(maxsize=None)
def sources_stamp(root: Path = PACKAGE_ROOT) -> str:
    """SHA-256 over the relative path and bytes of every .py under ``root`` but the NO_KERNELS packages."""
    digest = hashlib.sha256()
    for path in _kernel_sources(root):
        digest.update(path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


class _PackageStamped:
    """Mixin for numba's file-backed locators: shadelab's files only, stamped as above."""

    def get_source_stamp(self):
        return super().get_source_stamp(), sources_stamp()

    @classmethod
    def from_function(cls, py_func, py_file):
        try:
            Path(py_file).resolve().relative_to(PACKAGE_ROOT)
        except ValueError:  # not ours: numba's own locators take it
            return None
        return super().from_function(py_func, py_file)


class UserProvidedLocator(_PackageStamped, _numba("UserProvidedCacheLocator")):
    """NUMBA_CACHE_DIR, as numba's."""


class InTreeLocator(_PackageStamped, _numba("InTreeCacheLocator")):
    """__pycache__ beside the source, as numba's."""


class UserWideLocator(_PackageStamped, _numba("UserWideCacheLocator")):
    """The user's cache directory where __pycache__ is not writable, as numba's."""


LOCATORS = (UserProvidedLocator, InTreeLocator, UserWideLocator)


@contextlib.contextmanager
def index_lock(cache_file, exclusive: bool):
    """An advisory lock (flock) on ``<index>.lock`` beside a numba cache index while the
    block runs: exclusive to save, shared to load. Where the file cannot be made (a
    read-only cache folder) or there is no fcntl, no lock: numba's own behaviour."""
    try:
        handle = open(cache_file._index_path + ".lock", "ab") if fcntl is not None else None
    except OSError:
        handle = None
    if handle is None:
        yield
        return
    with handle:  # closing it releases the lock
        fcntl.flock(handle, fcntl.LOCK_EX if exclusive else fcntl.LOCK_SH)
        yield


def _locked(method, exclusive: bool):
    @functools.wraps(method)
    def locked(self, *args, **kwargs):
        with index_lock(self, exclusive):
            return method(self, *args, **kwargs)
    locked.shadelab_locked = True
    return locked


def lock_the_index() -> None:
    """numba's index reads and writes (IndexDataCacheFile) under ``index_lock`` (idempotent)."""
    cls = _numba("IndexDataCacheFile")
    if not getattr(cls.save, "shadelab_locked", False):
        cls.save, cls.flush = _locked(cls.save, True), _locked(cls.flush, True)
        cls.load = _locked(cls.load, False)


def install() -> None:
    """Put the package-stamped locators first, in numba's own order, and lock the index
    (idempotent)."""
    classes = _numba("CacheImpl")._locator_classes
    if classes[:len(LOCATORS)] != list(LOCATORS):
        classes[:0] = LOCATORS
    lock_the_index()
