"""Fewer wrappers around the kernels: numba makes two for every function it compiles, and
most of shadelab's kernels never need either.

For every specialisation a dispatcher compiles, numba lowers, optimises and turns into
machine code, besides the function itself,

- a C-callback wrapper, used only where the dispatcher becomes a first-class function
  value (``types.FunctionType``: a function passed where a typed function signature is
  expected, or stored in a container). shadelab's kernels call each other by name (numba
  types that as a static ``types.Dispatcher`` call and links the callee in) and are never
  first-class values, and numba's own overload implementations are closures no code can
  take. ``install`` sets numba's ``no_cfunc_wrapper`` flag for them.
- the CPython wrapper, which unboxes the arguments of a call from Python (for a bundle,
  a NamedTuple of arrays, that is each field's array struct: the wrappers of the
  gather's and the set-up's helpers are large). A helper that only other kernels call
  (``gather_span``, ``_solve_key``, ``_raster_triangle``, a twin's terms, ...) never uses
  it. ``install`` compiles a kernel that is first reached as another kernel's callee
  (numba asks for it while typing the caller: ``Dispatcher.get_call_template``) without
  it; should Python call that specialisation later (a test, say), it is compiled again,
  with its wrapper, once, in that process, and the disk cache keeps the wrapped one.
  The row and term kernels (``keep_python_wrapper``: called from Python with the C entry
  points' types) keep it. A specialisation without its wrapper is never entered from Python: it is not put in
  the dispatcher's own C-level table, so a call from Python reaches ``compile``, which
  makes the wrapped one first.

Measured: the wrappers were about a seventh of the compile of the default scene's first
frame in one process (docs/jit.md, "Compiling less inside the first frame's kernels");
the kernels' own machine code is unchanged.

Only dispatchers whose Python function belongs to shadelab or to numba are concerned
(``OWN_MODULES``): a student's model file (usermodel/) and any code outside the package
compile as numba compiles them. A cfunc (``numba.cfunc``, the entry points of
entry_points.py) has its own compiler class, which keeps its C-callback wrapper (it is
the cfunc). Where numba's private classes are not as they were, nothing is changed, and
only the compile time is lost.
"""
from __future__ import annotations

import threading
import weakref

__all__ = ["install", "OWN_MODULES", "has_python_wrapper", "keep_python_wrapper", "keeps_python_wrapper"]

# Modules whose dispatchers get fewer wrappers (a module name or a package prefix).
OWN_MODULES = ("shadelab", "numba")
_CALLEES = threading.local()  # .stack: the dispatchers numba is typing a call of, innermost last
# Python functions of kernels that keep their CPython wrapper even as callees: the row and
# term kernels, which the C entry points call and the scalar path, the tests and the float
# buffers' checks call from Python with the same types (one compile serves both).
_KEEP = weakref.WeakSet()


def keep_python_wrapper(dispatcher) -> None:
    """Compile ``dispatcher`` with its CPython wrapper even where a caller asks for it first."""
    _KEEP.add(dispatcher.py_func)


def keeps_python_wrapper(dispatcher) -> bool:
    return dispatcher.py_func in _KEEP


def _own(py_func) -> bool:
    module = getattr(py_func, "__module__", None) or ""
    return any(module == m or module.startswith(m + ".") for m in OWN_MODULES)


def _stack() -> list:
    stack = getattr(_CALLEES, "stack", None)
    if stack is None:
        stack = _CALLEES.stack = []
    return stack


def _as_callee(dispatcher) -> bool:
    """Whether ``dispatcher`` is being compiled for a caller's typing, not for Python."""
    stack = _stack()
    return bool(stack) and stack[-1] is dispatcher


def has_python_wrapper(cres) -> bool:
    """Whether a compile result holds the CPython wrapper (a call from Python needs it)."""
    if cres.objectmode or cres.library is None:
        return True
    return cres.library.get_pointer_to_function(cres.fndesc.llvm_cpython_wrapper_name) != 0


def _ours_unwrapped(dispatcher, cres) -> bool:
    """A specialisation this module compiled without its CPython wrapper (numba's overload
    implementations, which never have one, are numba's business)."""
    return (_own(dispatcher.py_func) and not dispatcher.targetoptions.get("no_cpython_wrapper")
            and not has_python_wrapper(cres))


def install() -> None:
    """Compile shadelab's and numba's kernels without the wrappers they do not use (idempotent)."""
    try:
        from numba.core.caching import NullCache
        from numba.core.compiler_lock import global_compiler_lock
        from numba.core.dispatcher import Dispatcher, _FunctionCompiler
        from numba.core import sigutils
    except ImportError:  # numba moved them: wrappers as before
        return
    if getattr(_FunctionCompiler._customize_flags, "shadelab_wrappers", False):
        return
    if not all(hasattr(Dispatcher, name) for name in ("get_call_template", "add_overload", "compile", "_insert")):
        return
    customize, add_overload, compile_ = (_FunctionCompiler._customize_flags, Dispatcher.add_overload,
                                         Dispatcher.compile)
    get_call_template = Dispatcher.get_call_template

    def _customize_flags(self, flags):
        flags = customize(self, flags)
        if _own(getattr(self, "py_func", None)):
            flags.no_cfunc_wrapper = True
            stack = _stack()
            if stack and getattr(stack[-1], "_compiler", None) is self and self.py_func not in _KEEP:
                flags.no_cpython_wrapper = True
        return flags

    def typing_a_call(self, args, kws):
        stack = _stack()
        stack.append(self)
        try:
            return get_call_template(self, args, kws)
        finally:
            stack.pop()

    def add_overload_(self, cres):
        if not _ours_unwrapped(self, cres):
            return add_overload(self, cres)
        self.overloads[tuple(cres.signature.args)] = cres  # for callers' typing, not for Python

    def compile(self, sig):
        entry = compile_(self, sig)
        if _as_callee(self):
            return entry
        with global_compiler_lock:
            args = tuple(sigutils.normalize_signature(sig)[0])
            cres = self.overloads.get(args)
            if cres is None or not _ours_unwrapped(self, cres):
                return entry
            # Python calls a specialisation made for callers only (here or in the disk
            # cache): compiled again with its wrapper, and that one cached.
            del self.overloads[args]
            cache, self._cache = self._cache, NullCache()
            try:
                entry = compile_(self, sig)
            finally:
                self._cache = cache
            cache.save_overload(sig, self.overloads[args])
            return entry

    _customize_flags.shadelab_wrappers = True
    _FunctionCompiler._customize_flags = _customize_flags
    Dispatcher.get_call_template = typing_a_call
    Dispatcher.add_overload = add_overload_
    Dispatcher.compile = compile
