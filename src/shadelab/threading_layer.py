"""Which numba threading layer the parallel kernels will run on, found before the first
one runs, so that every layer works with Renderers in several threads.

numba's ``workqueue`` layer (what numba falls back to without OpenMP or TBB, and what
NUMBA_THREADING_LAYER=workqueue or forksafe with GNU OpenMP selects) is not thread-safe:
two threads launching parallel kernels at once abort the process ("Terminating: Nested
parallel kernel launch detected"). Under it, all Renderers share one lock, so that their
frames take turns (each frame still uses every core); under tbb and omp each Renderer has
its own. A layer that cannot be loaded here (tbb without the tbb package) is refused with
one line before anything is drawn, rather than failing at the first frame.
"""
from __future__ import annotations

import functools
import importlib
import os
import threading

from .errors import SceneError, quote

__all__ = ["layer", "renderer_lock"]

# numba's order of preference for each NUMBA_THREADING_LAYER value (numba/np/ufunc/parallel.py).
_CHOICES = {"default": ("tbb", "omp", "workqueue"), "safe": ("tbb",), "threadsafe": ("tbb", "omp"),
            "forksafe": ("tbb", "omp-forksafe", "workqueue"), "tbb": ("tbb",), "omp": ("omp",),
            "workqueue": ("workqueue",)}
_SHARED = threading.RLock()  # every Renderer's lock under workqueue


def _loads(name: str) -> bool:
    module = {"tbb": "tbbpool", "omp": "omppool", "omp-forksafe": "omppool", "workqueue": "workqueue"}[name]
    try:
        pool = importlib.import_module(f"numba.np.ufunc.{module}")
    except (ImportError, OSError):
        return False
    # GNU OpenMP is not fork-safe: numba's forksafe choice passes it over.
    return name != "omp-forksafe" or getattr(pool, "openmp_vendor", "") != "GNU"


@functools.cache
def layer() -> str:
    """The layer numba uses (or will, at its first parallel kernel): tbb, omp or workqueue;
    SceneError where the one asked for cannot be loaded."""
    import numba

    try:
        return numba.threading_layer()  # a parallel kernel has run: numba knows
    except ValueError:
        pass
    requested = str(numba.config.THREADING_LAYER).lower()
    for name in _CHOICES.get(requested, ()):
        if _loads(name):
            return name.split("-")[0]
    available = [n for n in ("tbb", "omp", "workqueue") if _loads(n)]
    raise SceneError(f"NUMBA_THREADING_LAYER={quote(os.environ.get('NUMBA_THREADING_LAYER', requested))}: "
                     f"that threading layer cannot be loaded here; available are {', '.join(available)} "
                     "(or leave the variable unset)")


def renderer_lock() -> threading.RLock:
    """The lock a new Renderer holds while it draws: its own, or under workqueue the one
    all Renderers share."""
    return _SHARED if layer() == "workqueue" else threading.RLock()
