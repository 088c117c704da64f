"""Whether the on-disk kernel cache can serve a first frame, without compiling anything.

``cached_kernels`` lists shadelab's disk-cached kernels; ``cache_is_warm`` reads their
cache indexes (numba's own reader: it checks the sources' stamp, jit/kernel_cache.py, and
numba's version). The viewer asks it before its first frame, to say "first run only"
while it compiles (pipeline/warmup.py's steps), and nothing when it only loads.
"""
from __future__ import annotations

import importlib
import pkgutil

from numba.core.caching import FunctionCache
from numba.core.registry import CPUDispatcher

__all__ = ["cached_kernels", "cache_is_warm"]

# Modules whose kernels are compiled into their callers' machine code (the terms, the
# models' row kernels, the tone map: specialised per kernel key inside the row kernels'
# entry points, shading/entry_points.py, or inside the passes), so no cache index of
# their own says whether a first frame is ready.
_CALLEE_MODULES = ("warmup", "terms", "models", "tonemap", "shader")
# Modules of the instruments (float buffers, probe, term views): compiled the first time
# one is used, a few seconds, never by a first frame, so not part of "warm".
# And the torus hull's tube field (pipeline/normal_field.py), compiled only for that body:
# counted, the cone's warm cache read as cold (a companion started and "compiling, first
# run only" shown at every start until a torus hull was drawn once).
_INSTRUMENT_MODULES = ("term_kernel", "buffers", "normal_field")
_PACKAGES = ("shadelab.pipeline", "shadelab.shading")


def cached_kernels() -> list[CPUDispatcher]:
    """Every disk-cached numba kernel of shadelab's pipeline and shading packages, except
    those always inlined into their callers (they are never compiled on their own)."""
    found: dict[int, CPUDispatcher] = {}
    for package in map(importlib.import_module, _PACKAGES):
        for info in pkgutil.iter_modules(package.__path__):
            if info.name in _CALLEE_MODULES:
                continue
            module = importlib.import_module(f"{package.__name__}.{info.name}")
            for value in vars(module).values():
                if (isinstance(value, CPUDispatcher) and isinstance(value._cache, FunctionCache)
                        and value.py_func.__module__.startswith(_PACKAGES)
                        and value.py_func.__module__.rsplit(".", 1)[-1] not in _CALLEE_MODULES
                        and value.targetoptions.get("inline", "never") != "always"):
                    found[id(value)] = value
    return list(found.values())


def cache_is_warm() -> bool | None:
    """True when the on-disk cache holds machine code, fresh for the sources, in every module
    with kernels a first frame uses (not the instruments'), so that a first frame loads
    rather than compiles; None when numba cannot say. Cheap: it reads small index files
    and compiles nothing.

    Per module: a module counts as warm when any of its kernels is cached for the current
    sources (jit/kernel_cache.py: a change anywhere outside viewer/ makes every index stale).
    Not per kernel, because some kernels are compiled only when a scene needs them (flat
    and Gouraud lighting at the vertices, say), which the default first frame never does."""
    try:
        fresh: dict[str, bool] = {}
        for kernel in cached_kernels():
            if kernel.py_func.__module__.rsplit(".", 1)[-1] in _INSTRUMENT_MODULES:
                continue
            # numba's own index reader, which also checks the sources' stamp and numba's
            # version: an empty dict means nothing usable is cached.
            cached = bool(kernel._cache._cache_file._load_index())
            fresh[kernel.py_func.__module__] = fresh.get(kernel.py_func.__module__, False) or cached
        return bool(fresh) and all(fresh.values())
    except Exception:  # private numba API: if it moves, say "unknown", never fail the caller
        return None
