"""The numba machinery, apart from the pipeline and the models it serves (docs/jit.md):

- kernel_cache.py  the disk cache stamped with every kernel source (no stale inlined code)
- twins.py         float32 twins of the lighting kernels, rewritten from their own source
- entry_points.py  keyed row kernels as C entry points (cfuncs made from source), call_rows
- specialise.py    call_fast / call_keyed: compiled specialisations called without dispatch
- wrappers.py     no C-callback wrapper for the kernels (a tenth of each compile)
- warm.py          whether the cache can serve a first frame (the warm-up itself draws
                   frames: pipeline/warmup.py)

Nothing is imported here: shadelab/__init__.py installs kernel_cache before any kernel
is defined, and importing the others would define some.
"""
