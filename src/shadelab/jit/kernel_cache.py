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
(viewer/, notebook/, report/, grade/: their files hold no kernel). Any change there recompiles all kernels once; the
first frame shows its progress as on a first run.

Limits: the stamp is taken once a process, when the first kernel is defined (files that
change while a process runs are seen by the next one). A package imported from a zip file,
or a NUMBA_CACHE_LOCATOR_CLASSES setting, leaves numba's own per-file stamps in force.
"""
from __future__ import annotations

import functools
import hashlib
from pathlib import Path

from numba.core import caching

__all__ = ["install", "sources_stamp", "PACKAGE_ROOT"]

PACKAGE_ROOT = Path(__file__).resolve().parents[1]  # shadelab/


def _numba(name: str):
    """numba.core.caching's class ``name`` (before numba 0.6x it had a leading underscore)."""
    return getattr(caching, name, None) or getattr(caching, "_" + name)


# Packages that define no kernel the pipeline calls (they only call it): editing them
# recompiles nothing.
# usermodel/: its kernels (a student's model file) are never disk-cached.
NO_KERNELS = ("viewer", "notebook", "report", "grade", "usermodel")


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


def install() -> None:
    """Put the package-stamped locators first, in numba's own order (idempotent)."""
    classes = _numba("CacheImpl")._locator_classes
    if classes[:len(LOCATORS)] != list(LOCATORS):
        classes[:0] = LOCATORS
