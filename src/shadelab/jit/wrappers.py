"""No C-callback wrapper for the kernels: numba makes one for every function it compiles,
and nothing of shadelab's ever calls it.

For every specialisation a dispatcher compiles, numba lowers, optimises and turns into
machine code two wrappers besides the function itself: the CPython wrapper (for calls from
Python) and a C-callback wrapper, which is used only where the dispatcher becomes a
first-class function value (``types.FunctionType``: a function passed where a typed
function signature is expected, or stored in a container). shadelab's kernels call each
other by name (numba types that as a static ``types.Dispatcher`` call, which links the
callee in) and are never first-class values, and numba's own overload implementations are
closures no code can take. Measured: the wrappers were about a tenth of a kernel's
compile (docs/jit.md, "Compiling less inside the first frame's kernels"); the machine
code of the kernels themselves is unchanged.

``install`` (shadelab/__init__.py, beside kernel_cache.install) sets numba's
``no_cfunc_wrapper`` flag for every dispatcher whose Python function belongs to shadelab
or to numba. Everything else keeps it: a student's model file (usermodel/) and any code
outside the package compile as numba compiles them. A cfunc (``numba.cfunc``, the entry
points of entry_points.py) has its own compiler class, which needs that wrapper and
keeps it. Where numba's private compiler class is not where it was, nothing changes but
the compile time.
"""
from __future__ import annotations

__all__ = ["install", "OWN_MODULES"]

# Modules whose dispatchers get no C-callback wrapper (a module name or a package prefix).
OWN_MODULES = ("shadelab", "numba")


def _own(py_func) -> bool:
    module = getattr(py_func, "__module__", None) or ""
    return any(module == m or module.startswith(m + ".") for m in OWN_MODULES)


def install() -> None:
    """Give shadelab's and numba's dispatchers no C-callback wrapper (idempotent)."""
    try:
        from numba.core.dispatcher import _FunctionCompiler
    except ImportError:  # numba moved it: wrappers as before
        return
    customize = _FunctionCompiler._customize_flags
    if getattr(customize, "shadelab_no_cfunc_wrapper", False):
        return

    def _customize_flags(self, flags):
        flags = customize(self, flags)
        if _own(getattr(self, "py_func", None)):
            flags.no_cfunc_wrapper = True
        return flags

    _customize_flags.shadelab_no_cfunc_wrapper = True
    _FunctionCompiler._customize_flags = _customize_flags
