"""A checked model file compiled with numba: its functions, the row kernels the pipeline
calls, and the check of its values over a grid of directions.

The file is executed twice, into two namespaces: as written (float64: flat and Gouraud
vertices, the probe's scalar path, the plots) and with every float literal, and every
integer literal an operator meets, as an np.float32 constant (float32: the per-pixel
pass, which lights in float32 as the built-in models' twins do, jit/twins.py). Every
function the file defines is njit-ed in its namespace (fast-math as the built-in row
kernels, without "no NaNs" and "no infinities"; forceinline, so that S is inlined into
the row loop as the built-in terms are), then the row kernels are made from generated
source in the built-in kernels' shape (models.shade_samples, term_kernel.shade_terms):
the same ``directions`` and ``half_vector``, the same colour ka Ia + kd Id max(0, n.l) +
ks Is S, S zero where n.l <= 0 and clamped to +-S_MAX. The float32 ones become C entry
points of the signature jit/entry_points.SIGNATURE, which the per-pixel pass and the float
buffers call; the plots' S (``s_frame``) a float64 C function of the block's address
(S_SIGNATURE), which analysis.py's one quadrature for every model calls.

A value of S that is not finite where n.l > 0 draws the pixel in ERROR_COLOUR (magenta,
saturating under every tone map) and puts 0 in the S and specular rows; a D, F or G that
is not finite is 0 there. ``check_directions`` finds such values before drawing: S, D, F
and G over GRID directions, one bad direction named in the error.

Compiled models are kept by the file's digest (sha256 of its text): an unchanged file is
not compiled again in this process, nor in the next (every function is cached on disk,
disk_cache.py), an edited one is. The same text at another path is the same compiled
model (_Model, compiled under a file name of the digest's, so that numba's disk cache
names its files after the text, not the path), seen through a CompiledModel per path
that names that path in every message. At load only the file's functions (alone, in both
precisions: where every mistake of the file is found) and the grid check's kernel are
compiled; each row kernel when a frame first asks for it (_Kernels). The grid check runs
at the defaults and the ends of the parameters' ranges (parameter_corners), on a thread
with a time limit (CHECK_LIMIT_S) that turns a function that never returns into an error
naming it.
"""
from __future__ import annotations

import ast
import contextlib
import linecache
import math
import os
import re
import sys
import threading
import types as pytypes
import traceback
import warnings
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numba import carray, cfunc, njit, types
from numba.core import errors as numba_errors
from numba.np.unsafe.ndarray import to_fixed_tuple

from ..jit.entry_points import SIGNATURE
from ..jit.twins import single
from ..shading.models import N_PARAMS, ROW_FASTMATH, S_MAX, directions, half_vector, summands
from ..shading.term_kernel import N_TERM_ROWS
from . import disk_cache
from .fast import FAST, half_dots_f32
from .model_file import DOT_PRODUCTS, MODEL_FUNCTIONS, TERM_FUNCTIONS, ModelSource, UserModelError

__all__ = ["compiled_model", "CompiledModel", "ERROR_COLOUR", "check_directions", "grid_directions", "loaded_here",
           "compiled_count"]

# The colour (before the tone map) of a pixel whose S is NaN or inf: magenta, large
# enough to saturate under every tone map and exposure (render.exposure >= -16), finite
# in float32.
ERROR_COLOUR = (1e30, 0.0, 1e30)
# cache=True: kept on disk by the file's digest and shadelab's code (disk_cache.py).
_USER_OPTIONS = {"error_model": "numpy", "fastmath": ROW_FASTMATH, "forceinline": True, "cache": True}
_ROW_OPTIONS = {"error_model": "numpy", "fastmath": ROW_FASTMATH, "nogil": True, "cache": True}
disk_cache.install()
# The grid check (7,332 directions: milliseconds) must return within this many seconds;
# SHADELAB_MODEL_CHECK_S sets another (a very slow machine; the tests: a short one).
CHECK_LIMIT_S = float(os.environ.get("SHADELAB_MODEL_CHECK_S", "") or 10.0)
_COMPILED: dict = {}  # (digest, path) -> CompiledModel: one path's view
_MODELS: dict = {}  # digest -> _Model: what the text compiled to, whatever its path
_LOADED: set = set()  # digests whose grid check at the defaults and ends has passed here
_LOCK = threading.RLock()
_COUNT = [0]  # models compiled in this process (tests: an unchanged file is not compiled again)


def compiled_count() -> int:
    """How many model texts this process has compiled (each digest once, whatever its path)."""
    return _COUNT[0]


# ---- turning numba's and Python's failures into one line ---------------------------------
_ANSI = re.compile(r"\x1b\[[0-9;]*m")
_MODULE = re.compile(r"Module\(<module '([\w.]+)'[^>]*>\)")


_NOISE = ("Failed in", "During:", "File ", "^", "- Resolution failure", "<source elided>", "def ", "Enable logging",
          "This error may have been caused")


def _numba_reason(message: str) -> str:
    """The first line of numba's message that says what is wrong, tidied; for a call no
    overload takes, the call with its argument types (">>> add(float64, unicode_type)")."""
    lines = [_ANSI.sub("", x).strip() for x in message.splitlines()]
    call = next((x[4:] for x in lines if x.startswith(">>> ")), None)
    if call and any(x.startswith("No implementation of function") for x in lines):
        return f"no implementation of {call} (the types numba found)"
    for x in lines:
        if x and not x.startswith(_NOISE):
            return _MODULE.sub(r"module \1", x).rstrip(":")
    return "numba could not compile it"


def _numba_line(message: str, shown: str) -> int | None:
    """The line of the model file numba's message points at (it names the file relative
    to the current directory, or absolute)."""
    text = _ANSI.sub("", message)
    found = [(m.start(), m.group(1), m.group(2)) for m in re.finditer(r'File "([^"]+)", line (\d+)', text)]
    found += [(m.start(), m.group(1), m.group(2)) for m in re.finditer(r" at (\S+) \((\d+)\)", text)]
    for _, name, line in sorted(found):
        if os.path.abspath(name) == os.path.abspath(shown):
            return int(line)
    return None


def _line_naming(source: ModelSource, fname: str, message: str) -> int:
    """The first line of ``fname``'s body naming what a message quotes ('powr'), else its def."""
    quoted = re.findall(r"'([A-Za-z_]\w*)'", _ANSI.sub("", message))
    lines = source.text.splitlines()
    start = source.lines[fname]
    end = next((source.lines[g] for g in sorted(source.lines, key=source.lines.get) if source.lines[g] > start),
               len(lines) + 1)
    for name in quoted:
        for number in range(start + 1, min(end, len(lines) + 1)):
            if re.search(rf"\b{re.escape(name)}\b", lines[number - 1]):
                return number
    return start


def _python_line(error: BaseException, shown: str) -> int:
    if isinstance(error, SyntaxError) and error.filename == shown:
        return error.lineno or 0
    frames = [f for f in traceback.extract_tb(error.__traceback__) if f.filename == shown]
    return frames[-1].lineno if frames else 0


# ---- the float32 source -------------------------------------------------------------------
_F32 = "__shadelab_f32"
_FAST = "__shadelab_fast_"


class _Single(ast.NodeTransformer):
    """Float literals, math.pi / e / inf / nan, and integer operands of arithmetic as
    float32 constants (np.float32(x)): the file's formulas computed in float32."""

    def __init__(self, shown: str):
        self.shown = shown

    def _wrap(self, node, value):
        x = np.float32(value)
        if value != 0 and math.isfinite(value) and (not np.isfinite(x) or abs(x) < np.finfo(np.float32).tiny):
            raise UserModelError(self.shown, getattr(node, "lineno", 0),
                                 f"{value!r} is not a float32 number (the per-pixel pass lights in float32): use "
                                 "one between 1.2e-38 and 3.4e38, or 0")
        return ast.copy_location(ast.Call(ast.Name(_F32, ast.Load()), [ast.Constant(value)], []), node)

    def visit_Constant(self, node):
        if isinstance(node.value, float):
            return self._wrap(node, node.value)
        return node

    def visit_Attribute(self, node):
        if isinstance(node.value, ast.Name) and node.value.id == "math" and node.attr in ("pi", "e", "inf", "nan"):
            return self._wrap(node, getattr(math, node.attr))
        if isinstance(node.value, ast.Name) and node.value.id == "math" and node.attr in FAST:
            # math.exp, log, log2, pow: their vectorisable float32 versions (fast.py)
            return ast.copy_location(ast.Name(f"{_FAST}{node.attr}", ast.Load()), node)
        return self.generic_visit(node)

    def visit_BinOp(self, node):
        self.generic_visit(node)
        small_int = [isinstance(v, ast.Constant) and type(v.value) is int and abs(v.value) < 2 ** 24
                     for v in (node.left, node.right)]
        if isinstance(node.op, ast.Pow):
            if small_int[1] and 0 <= node.right.value <= 8:  # x ** 2: numba multiplies, LLVM vectorises
                return node
            # x ** y: the vectorisable float32 power (libm's powf keeps the row loop scalar)
            return ast.copy_location(ast.Call(ast.Name(f"{_FAST}pow", ast.Load()), [node.left, node.right], []), node)
        for side, is_int in zip(("left", "right"), small_int):
            if is_int:
                setattr(node, side, self._wrap(getattr(node, side), float(getattr(node, side).value)))
        return node


def _module(source: ModelSource, part: str) -> str:
    """The module name of one part of a model file's compiled code, registered with the
    disk cache under the file's digest."""
    module = f"{disk_cache.MODULE_PREFIX}{source.model.digest[:16]}_{part}"
    disk_cache.register(module, source.model.digest)
    return module


def _module_dict(name: str, values: dict) -> dict:
    """The namespace of a new module ``name`` in sys.modules, holding ``values``: numba
    finds a cached function's globals by its module's name when it loads it from disk."""
    module = pytypes.ModuleType(name)
    module.__dict__.update(values)
    sys.modules[name] = module
    return module.__dict__


def _code_file(source: ModelSource, module: str) -> str:
    """The file name a model file's text is compiled under: its module's, the same for the
    same text wherever the file lies (numba names its disk cache's files after it, so a
    copy of the file in another folder loads what the first compiled). Its lines are put
    in linecache, so numba's messages quote them as from the file itself; every message
    the student reads names the file as they named it (compiled_model's per-path view)."""
    where = f"{module}.py"
    lines = source.text.splitlines(keepends=True)
    linecache.cache[where] = (len(source.text), None, lines, where)
    return where


def _execute(source: ModelSource, single_precision: bool) -> tuple[dict, str]:
    """The file run into a fresh namespace, every function it defines njit-ed there, and the
    file name its code was compiled under."""
    shown = str(source.model.path)
    module = _module(source, 'f32' if single_precision else 'f64')
    where = _code_file(source, module)
    tree = ast.parse(source.text, filename=shown)
    if single_precision:
        tree = ast.fix_missing_locations(_Single(shown).visit(tree))
    namespace = _module_dict(module, {"__file__": shown, _F32: np.float32})
    if single_precision:
        namespace.update({f"{_FAST}{name}": f for name, f in FAST.items()})
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            exec(compile(tree, where, "exec"), namespace)
    except (KeyboardInterrupt, MemoryError):
        raise
    except BaseException as e:  # the file's own code failed as it ran (an import, a NameError, ...)
        raise UserModelError(shown, _python_line(e, where), f"running the file: {e.__class__.__name__}: "
                                                            f"{str(e).splitlines()[0] if str(e) else ''}") from None
    for fname in MODEL_FUNCTIONS:
        if fname in source.arguments and not callable(namespace.get(fname)):
            raise UserModelError(shown, source.lines[fname], f"{fname} is not a function once the file has run")
    for name, value in list(namespace.items()):
        code = getattr(value, "__code__", None)
        if isinstance(value, type(_execute)) and code is not None and code.co_filename == where:
            namespace[name] = njit(**_USER_OPTIONS)(value)
    return namespace, where


def _compile_function(namespace: dict, source: ModelSource, fname: str, float_type, where: str) -> None:
    """Compile ``fname`` for float arguments, or a UserModelError naming the line numba
    points at (``where``: the file name its code was compiled under); it must return one
    number. Each function compiled so in both precisions is what the row kernels call
    (the same argument types), so a file that gets through here compiles into them."""
    shown = str(source.model.path)
    n_args = 4 + len(source.arguments[fname])
    dispatcher = namespace[fname]
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            dispatcher.compile((float_type,) * n_args)
    except numba_errors.NumbaError as e:
        line = _numba_line(str(e), where) or _line_naming(source, fname, str(e))
        raise UserModelError(shown, line, f"numba cannot compile {fname}: {_numba_reason(str(e))}") from None
    except (KeyboardInterrupt, MemoryError):
        raise
    except Exception as e:  # numba's lowering can fail with other errors
        raise UserModelError(shown, _line_naming(source, fname, str(e)),
                             f"numba cannot compile {fname}: {e.__class__.__name__}: "
                                                         f"{str(e).splitlines()[0] if str(e) else ''}") from None
    returned = dispatcher.overloads[dispatcher.signatures[-1]].signature.return_type
    if not isinstance(returned, (types.Float, types.Integer, types.Boolean)):
        what = "nothing (None)" if returned == types.none else f"a {returned}"
        raise UserModelError(shown, source.lines[fname], f"{fname} returns {what}: it must return one number")


# ---- the generated kernels ----------------------------------------------------------------
def _call(source: ModelSource, fname: str, block: str) -> str:
    index = {p.name: N_PARAMS + i for i, p in enumerate(source.model.parameters)}
    args = "".join(f", {block}[{index[a]}]" for a in source.arguments[fname])
    return f"USER_{fname}(nl, nv, nh, vh{args})"


def _kernel_source(source: ModelSource) -> str:
    n_block = N_PARAMS + len(source.model.parameters)
    has_terms = source.model.has_terms
    terms = "\n".join(f"        {t.lower()} = FLOAT({_call(source, t, 'block')})\n"
                      f"        {t.lower()} = {t.lower()} if math.isfinite({t.lower()}) else ZERO" for t in TERM_FUNCTIONS) \
        if has_terms else "        d = f = g = NAN"
    # Both kernels' loop head: the sample's directions, dot products and the file's S.
    loop = f"""    block = to_fixed_tuple(params, {n_block})
    not_finite = ZERO
    for i in range(count):
        nx, ny, nz = n[0, i], n[1, i], n[2, i]
        lx, ly, lz, vx, vy, vz = directions(block, nx, ny, nz, p[0, i], p[1, i], p[2, i])
        hx, hy, hz, nh, vh = half_dots(nx, ny, nz, lx, ly, lz, vx, vy, vz)
        nl = nx * lx + ny * ly + nz * lz
        nv = nx * vx + ny * vy + nz * vz
        s = FLOAT({_call(source, "S", "block")})
"""
    return f'''
def lit_rows(params, count, n, p, out):
    """The colours; where the file's S is not finite at a lit sample, the error colour."""
{loop}        # The guard costs two fused multiply-adds and a clamp a sample: S * 0 is NaN
        # exactly where S is NaN or inf (no "no NaNs" flag, so LLVM keeps it). The row's sum
        # is NaN once any sample's is, and the colour is NaN exactly where S is not finite:
        # a finite S is kept (capped at +-S_MAX), and the summands of a finite S, products
        # of finite factors >= 0 and S, are never NaN. Only a row with an error looks at its
        # samples again, without calling S: a second loop over S with the error colour's
        # selects was about two fifths of the kernel's compile.
        s = s if nl > ZERO else ZERO
        not_finite += s * ZERO
        s = max(min(s, S_MAX), -S_MAX) + s * ZERO
        diffuse = max(ZERO, nl)
        a0, d0, s0 = summands(block, 0, diffuse, s)
        a1, d1, s1 = summands(block, 1, diffuse, s)
        a2, d2, s2 = summands(block, 2, diffuse, s)
        out[0, i] = a0 + d0 + s0
        out[1, i] = a1 + d1 + s1
        out[2, i] = a2 + d2 + s2
    if not_finite != not_finite:
        for i in range(count):
            if out[0, i] != out[0, i]:
                out[0, i] = ERROR_R
                out[1, i] = ERROR_G
                out[2, i] = ERROR_B


def bad_rows(params, count, n, p, out):
    """1 where lit_rows draws the error colour (S not finite where n.l > 0), else 0: the
    shader's own flag, which the probe reads at Gouraud's vertices."""
{loop}        out[i] = ONE if (nl > ZERO) & (not math.isfinite(s)) else ZERO


def terms_rows(params, count, n, p, out):
{loop}        s = max(min(s, S_MAX), -S_MAX) if (nl > ZERO) & math.isfinite(s) else ZERO
{terms}
        out[0, i], out[1, i], out[2, i] = lx, ly, lz
        out[3, i], out[4, i], out[5, i] = vx, vy, vz
        out[6, i], out[7, i], out[8, i] = hx, hy, hz
        out[9, i], out[10, i], out[11, i], out[12, i] = nl, nv, nh, vh
        out[13, i], out[14, i], out[15, i], out[16, i] = d, f, g, s
        diffuse = max(ZERO, nl)
        for c in range(3):
            out[17 + c, i], out[20 + c, i], out[23 + c, i] = summands(block, c, diffuse, s)


def raw_values(params, dots, out, progress):
    """S, D, F, G as the file returns them (no guard) at (4, k) dot products; progress
    holds the direction and the function (0 S, 1 D, 2 F, 3 G) being called, so that one
    that never returns can be named (check_directions)."""
    block = to_fixed_tuple(params, {n_block})
    for i in range(dots.shape[1]):
        nl, nv, nh, vh = dots[0, i], dots[1, i], dots[2, i], dots[3, i]
        progress[0], progress[1] = i, 0
        out[0, i] = FLOAT({_call(source, "S", "block")})
''' + ("".join(f"        progress[1] = {k + 1}\n        out[{k + 1}, i] = FLOAT({_call(source, t, 'block')})\n"
               for k, t in enumerate(TERM_FUNCTIONS))
       if has_terms else "        out[1, i] = out[2, i] = out[3, i] = NAN\n") + f'''

def s_frame(params, lx, ly, lz, vx, vy, vz):
    """S about the normal n = +z for unit l and v: the analysis' S (plots), guarded as
    the row kernels guard it (0 where n.l <= 0 or where it is not finite). The file's
    parameters are read from the array itself: a call is one S, and copying the block into
    a tuple (the row kernels' way, once a row) cost 750 ns a call, 15 times S itself."""
    hx, hy, hz = half_vector(ZERO, ZERO, ONE, lx, ly, lz, vx, vy, vz)
    nl, nv, nh = lz, vz, hz
    vh = vx * hx + vy * hy + vz * hz
    s = FLOAT({_call(source, "S", "params")})
    return max(min(s, S_MAX), -S_MAX) if (nl > ZERO) & math.isfinite(s) else ZERO
'''


@njit(error_model="numpy", inline="always")
def _half_dots(nx, ny, nz, lx, ly, lz, vx, vy, vz):
    """(hx, hy, hz, n.h, v.h) in float64: models.half_vector, then the dot products (the
    float32 pass's is fast.half_dots_f32)."""
    hx, hy, hz = half_vector(nx, ny, nz, lx, ly, lz, vx, vy, vz)
    return hx, hy, hz, nx * hx + ny * hy + nz * hz, vx * hx + vy * hy + vz * hz


# The analysis' S (s_frame) as a C function of the block's address, for the plots' one
# quadrature of every model file (usermodel/analysis.py calls it through its address).
S_SIGNATURE = types.float64(types.CPointer(types.float64), *(types.float64,) * 6)
_S_ENTRY_SOURCE = '''
def {name}(block_at, lx, ly, lz, vx, vy, vz):
    return kernel(carray(block_at, ({n_block},)), lx, ly, lz, vx, vy, vz)
'''
_ENTRY_SOURCE = '''
def {name}(params_at, count, normals_at, points_at, out_at, width):
    kernel(carray(params_at, ({n_block},)), count, carray(normals_at, (3, width)),
           carray(points_at, (3, width)), carray(out_at, ({rows}, width)))
'''


# The float64 kernels' argument types: those the shader (shader.py), the grid check and
# the plots (analysis.py) pass. Each is compiled for them when first asked for
# (_Kernels): a frame in per-pixel interpolation runs none of them, the grid check only
# raw_values. The float32 kernels are compiled as the C entry points' callees.
_VECTOR, _ROWS = types.float64[::1], types.float64[:, ::1]
_SIGNATURES64 = {
    "lit_rows": (_VECTOR, types.int64, _ROWS, _ROWS, _ROWS),
    "terms_rows": (_VECTOR, types.int64, _ROWS, _ROWS, _ROWS),
    "raw_values": (_VECTOR, _ROWS, _ROWS, types.int64[::1]),
    "bad_rows": (_VECTOR, types.int64, _ROWS, _ROWS, _VECTOR),
    "s_frame": (_VECTOR,) + (types.float64,) * 6,
}


@contextlib.contextmanager
def _compiling(source: ModelSource, what: str):
    """Warnings kept in, and any failure of numba one UserModelError naming the file (as
    this caller named it) at S's line. Every function of the file has compiled alone in
    both precisions, for the argument types the kernels pass it, before any kernel is
    made (_compile_function: what a student's file can get wrong is reported at load);
    this is a guard, so that even a failure of the generated code is one line, not a
    traceback."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            yield
    except (KeyboardInterrupt, MemoryError):
        raise
    except Exception as e:
        reason = _numba_reason(str(e)) if isinstance(e, numba_errors.NumbaError) else \
            f"{e.__class__.__name__}: {str(e).splitlines()[0] if str(e) else ''}"
        raise UserModelError(str(source.model.path), source.lines["S"],
                             f"numba cannot compile {what} over the file's functions: {reason}") from None


class _Kernels:
    """A model's row kernels in one precision, njit-ed over the file's functions (cheap)
    and compiled each when first asked for (seconds each)."""

    def __init__(self, namespace: dict, source: ModelSource, single_precision: bool, lock):
        self._made = _kernel_dispatchers(namespace, source, single_precision)
        self._lock = lock  # the model's: a compile here holds up no other model's frame
        self._signatures = {} if single_precision else _SIGNATURES64
        self._ready: set = set()

    def get(self, name: str, source: ModelSource):
        """The kernel ``name``, compiled for its arguments (errors name ``source``'s path)."""
        kernel = self._made[name]
        if name not in self._ready:
            with self._lock:
                if name not in self._ready:
                    signature = self._signatures.get(name)
                    if signature is not None:
                        with _compiling(source, name):
                            kernel.compile(signature)
                    self._ready.add(name)
        return kernel

    def dispatchers(self) -> list:
        return list(self._made.values())

    def named(self) -> dict:
        return dict(self._made)


class _KernelView:
    """``kernels64["lit_rows"]``: one precision's kernels, as one path's view asks for them."""

    def __init__(self, kernels: _Kernels, source: ModelSource):
        self._kernels, self._source = kernels, source

    def __getitem__(self, name: str):
        return self._kernels.get(name, self._source)


def _kernel_dispatchers(namespace: dict, source: ModelSource, single_precision: bool) -> dict:
    """lit_rows, terms_rows, bad_rows, raw_values, s_frame njit-ed over the file's
    functions (not compiled)."""
    f = np.float32 if single_precision else np.float64
    names = {"math": math, "to_fixed_tuple": to_fixed_tuple, "FLOAT": f, "ZERO": f(0.0), "ONE": f(1.0),
             "NAN": f(math.nan), "S_MAX": f(S_MAX), "ERROR_R": f(ERROR_COLOUR[0]), "ERROR_G": f(ERROR_COLOUR[1]),
             "ERROR_B": f(ERROR_COLOUR[2]),
             "directions": single(directions) if single_precision else directions,
             "half_vector": single(half_vector) if single_precision else half_vector,
             "half_dots": half_dots_f32 if single_precision else _half_dots,
             "summands": single(summands) if single_precision else summands}
    names.update({f"USER_{t}": namespace[t] for t in source.arguments})
    names = _module_dict(_module(source, f"kernels_{'f32' if single_precision else 'f64'}"), names)
    where = f"{names['__name__']}.py"  # no such file: the disk cache's locator keys it by digest
    exec(compile(_kernel_source(source), where, "exec"), names)
    return {k: njit(**_ROW_OPTIONS)(names[k]) for k in ("lit_rows", "bad_rows", "terms_rows", "raw_values", "s_frame")}


# ---- the grid of directions ---------------------------------------------------------------
def grid_directions() -> np.ndarray:
    """(4, k) dot products n.l, n.v, n.h, v.h over a grid of unit l and v about n: n.l
    from 1 down to grazing (1e-6), n.v from 1 through 0 to -1 (an interpolated normal can
    face away from the eye at a silhouette, where S is still called), the azimuth between
    them 0..180 degrees; h = normalize(l + v), the normal where l = -v (as the kernels)."""
    nl = np.array([1.0, 0.95, 0.8, 0.6, 0.4, 0.2, 0.1, 0.03, 1e-2, 1e-3, 1e-4, 1e-6])
    nv = np.unique(np.concatenate([np.linspace(-1.0, 1.0, 41), [-1e-3, -1e-6, 0.0, 1e-6, 1e-3, 0.999, 0.99999]]))
    phi = np.radians(np.arange(0.0, 181.0, 15.0))
    a, b, c = np.meshgrid(nl, nv, phi, indexing="ij")
    a, b, c = a.ravel(), b.ravel(), c.ravel()
    l = np.stack([np.sqrt(1 - a * a), np.zeros_like(a), a])
    sv = np.sqrt(np.maximum(0.0, 1 - b * b))
    v = np.stack([sv * np.cos(c), sv * np.sin(c), b])
    h = l + v
    length = np.linalg.norm(h, axis=0)
    ok = length > 1e-12
    h = np.where(ok, h / np.where(ok, length, 1.0), np.array([[0.0], [0.0], [1.0]]))
    return np.ascontiguousarray(np.stack([a, b, h[2], np.sum(v * h, axis=0)]))


_GRID = grid_directions()


class _Model:
    """What one text compiles to, shared by every path it is loaded from: the file's
    namespaces (its njit-ed functions) in float64 and float32, the row kernels (each
    compiled when first asked for), the C entry points, the parameter values the grid
    check has passed. It names no path: CompiledModel, one per path, does."""

    def __init__(self, source: ModelSource):
        self.double, where64 = _execute(source, False)
        self.single_ns, where32 = _execute(source, True)
        for fname in source.arguments:
            _compile_function(self.double, source, fname, types.float64, where64)
        for fname in source.arguments:
            _compile_function(self.single_ns, source, fname, types.float32, where32)
        self.checked: dict = {}  # parameter values -> None (checked fine)
        # Held while a kernel of this model compiles (not the module's _LOCK: the viewer's
        # frames of the model on screen look theirs up meanwhile).
        self.lock = threading.RLock()
        self._kernels: dict = {}  # single_precision -> _Kernels
        self._entries: dict = {}  # kind -> the C entry point (a numba CFunc)

    def kernels(self, single_precision: bool, source: ModelSource) -> _Kernels:
        with self.lock:
            made = self._kernels.get(single_precision)
            if made is None:
                with _compiling(source, "the row kernels"):
                    made = self._kernels[single_precision] = _Kernels(
                        self.single_ns if single_precision else self.double, source, single_precision, self.lock)
            return made

    def entry(self, kind: str, rows: int, source: ModelSource):
        """The float32 C entry point of ``kind``_rows (compiling the kernel with it); kind
        "s": the float64 s_frame as a C function of the block's address (S_SIGNATURE)."""
        with self.lock:
            made = self._entries.get(kind)
            if made is None:
                single_precision = kind != "s"
                kernel = self.kernels(single_precision, source).get("s_frame" if kind == "s" else f"{kind}_rows",
                                                                    source)
                n_block = N_PARAMS + len(source.model.parameters)
                name = f"user_{kind}_entry__{source.model.digest[:16]}"
                module = _module(source, f"entry_{kind}")
                namespace = _module_dict(module, {"kernel": kernel, "carray": carray})
                text = (_S_ENTRY_SOURCE.format(name=name, n_block=n_block) if kind == "s" else
                        _ENTRY_SOURCE.format(name=name, n_block=n_block, rows=rows))
                exec(compile(text, f"{module}.py", "exec"), namespace)
                what = "the plots' S" if kind == "s" else f"the per-pixel {kind} kernel"
                with _compiling(source, what):
                    made = cfunc(S_SIGNATURE if kind == "s" else SIGNATURE, nogil=True, error_model="numpy",
                                 cache=True)(namespace[name])
                self._entries[kind] = made
            return made

    def cache_counts(self) -> tuple[int, int]:
        hits = misses = 0
        dispatchers = [v for ns in (self.double, self.single_ns) for v in ns.values()
                       if getattr(getattr(v, "py_func", None), "__module__", "").startswith(disk_cache.MODULE_PREFIX)]
        for made in self._kernels.values():
            dispatchers += made.dispatchers()
        for d in dispatchers:
            hits += sum(d.stats.cache_hits.values())
            misses += sum(d.stats.cache_misses.values())
        for made in self._entries.values():
            hits += made.cache_hits
            misses += 0 if made.cache_hits else 1
        return hits, misses


@dataclass(eq=False)
class CompiledModel:
    """A model file's compiled functions and kernels (float64 and float32), as loaded from
    one path: the compiled code is the text's (_Model, shared by every path of the same
    text), every message names this path."""

    source: ModelSource
    model: _Model

    @property
    def double(self) -> dict:
        return self.model.double

    @property
    def single_ns(self) -> dict:
        return self.model.single_ns

    @property
    def _checked(self) -> dict:
        return self.model.checked

    @cached_property
    def kernels64(self) -> _KernelView:
        return _KernelView(self.model.kernels(False, self.source), self.source)

    @cached_property
    def kernels32(self) -> _KernelView:
        return _KernelView(self.model.kernels(True, self.source), self.source)

    def cache_counts(self) -> tuple[int, int]:
        """(loaded from disk, compiled) over every function of this model compiled so far
        in this process (numba's own counts: tests of the disk cache)."""
        return self.model.cache_counts()

    def compiled_kernels(self) -> set[tuple[str, str]]:
        """("f64" or "f32", name) of every row kernel of this text compiled or loaded in this
        process (numba's dispatchers' signatures), and ("f32", "lit_entry" / "terms_entry"),
        ("f64", "s_entry") of its C entry points made (a float32 kernel loaded from disk inside its entry point
        has no signature of its own): tests of what a frame needs."""
        made = {("f32" if single else "f64", name) for single, kernels in self.model._kernels.items()
                for name, kernel in kernels.named().items() if kernel.signatures}
        return made | {("f64" if kind == "s" else "f32", f"{kind}_entry") for kind in self.model._entries}

    @property
    def lit_cfunc(self):
        return self.model.entry("lit", 3, self.source)

    @property
    def terms_cfunc(self):
        return self.model.entry("terms", N_TERM_ROWS, self.source)

    @property
    def s_cfunc(self):
        """The analysis' S as a C function (S_SIGNATURE) of the block's address."""
        return self.model.entry("s", 0, self.source)

    def raw_values(self, params: np.ndarray, dots: np.ndarray, limit: float | None = None) -> np.ndarray:
        """(4, k) S, D, F, G (NaN where the file has no D, F, G) as the file's float64
        functions return them at (4, k) dot products, unguarded. With ``limit`` (seconds)
        the call runs on a thread of its own (numba's nogil: the GIL is free meanwhile),
        and a function that has not returned by then is a UserModelError naming it and
        the direction; that thread is left running in the file's loop (see the docs)."""
        out = np.empty((4, dots.shape[1]))
        progress = np.zeros(2, np.int64)
        kernel = self.kernels64["raw_values"]  # compiled here, not against the limit
        args = (np.ascontiguousarray(params, np.float64), np.ascontiguousarray(dots, np.float64), out, progress)
        if limit is None:
            kernel(*args)
            return out
        worker = threading.Thread(target=kernel, args=args, daemon=True, name="shadelab-model-check")
        worker.start()
        worker.join(limit)
        if worker.is_alive():
            k, which = (int(v) for v in progress)
            fname = MODEL_FUNCTIONS[which]
            at = ", ".join(f"{n} = {v:.6g}" for n, v in zip(DOT_PRODUCTS, dots[:, k]))
            model = self.source.model
            values = ", ".join(f"{p.name} = {params[N_PARAMS + i]:g}" for i, p in enumerate(model.parameters))
            raise UserModelError(str(model.path), self.source.lines[fname],
                                 f"{fname} did not return within {limit:g} s at {at}"
                                 + (f" ({values})" if values else "") + ": an endless loop?")
        return out

    def check_directions(self, values: dict[str, float]) -> None:
        """UserModelError naming one direction where S, D, F or G is not finite (n.l > 0),
        at these parameter values (name -> value)."""
        key = tuple(sorted(values.items()))
        if key in self._checked:
            return
        model = self.source.model
        params = np.zeros(N_PARAMS + len(model.parameters))
        for i, p in enumerate(model.parameters):
            params[N_PARAMS + i] = values.get(p.name, p.default)
        with np.errstate(all="ignore"):
            out = self.raw_values(params, _GRID, CHECK_LIMIT_S)
        lit = _GRID[0] > 0.0
        for row, fname in enumerate(MODEL_FUNCTIONS):
            if fname not in self.source.arguments:
                continue
            bad = np.flatnonzero(lit & ~np.isfinite(out[row]))
            if bad.size:
                # The direction to name: in front of the eye if there is one, the light highest.
                k = bad[np.lexsort((-_GRID[1, bad], -_GRID[0, bad], _GRID[1, bad] <= 0.0))[0]]
                nl, nv, nh, vh = _GRID[:, k]
                at = ", ".join(f"{n} = {v:.6g}" for n, v in zip(("n.l", "n.v", "n.h", "v.h"), (nl, nv, nh, vh)))
                shown_values = ", ".join(_value_text(p, values.get(p.name, p.default)) for p in model.parameters)
                raise UserModelError(str(model.path), self.source.lines[fname],
                                     f"{fname} returns {out[row, k]} at {at}"
                                     + (f" ({shown_values})" if shown_values else "")
                                     + f": it must be finite wherever n.l > 0 ({bad.size} of {int(lit.sum())} "
                                       "directions tried)")
        if len(self._checked) > 256:
            self._checked.clear()
        self._checked[key] = None


def _value_text(p, value: float) -> str:
    """"b = 0 (its lo)": a parameter's value, said to be an end of its range where it is one
    (and not the default)."""
    end = " (its lo)" if value == p.lo != p.default else (" (its hi)" if value == p.hi != p.default else "")
    return f"{p.name} = {value:g}{end}"


def parameter_corners(model) -> list[dict[str, float]]:
    """The parameter values the grid check tries when a file loads: the defaults, each
    parameter at its lo and at its hi (the others at their defaults), all at lo, all at
    hi, and, for up to 4 parameters, every corner of the box."""
    defaults = model.defaults()
    out = [defaults]
    for p in model.parameters:
        out += [defaults | {p.name: p.lo}, defaults | {p.name: p.hi}]
    if model.parameters:
        out += [{p.name: p.lo for p in model.parameters}, {p.name: p.hi for p in model.parameters}]
    if 1 < len(model.parameters) <= 4:
        import itertools

        for ends in itertools.product(*[(p.lo, p.hi) for p in model.parameters]):
            out.append({p.name: v for p, v in zip(model.parameters, ends)})
    unique = {tuple(sorted(v.items())): v for v in out}
    return list(unique.values())


def compiled_model(source: ModelSource) -> CompiledModel:
    """The compiled model of a checked file, its functions compiled in float64 and float32
    and checked over the grid at the default parameters and the ends of their ranges. The
    compiled code is kept by the text's digest (the same text at another path compiles
    nothing), the view naming the path by (digest, path)."""
    key = (source.model.digest, str(source.model.path))
    with _LOCK:
        made = _COMPILED.get(key)
        if made is not None:
            return made
        model = _MODELS.get(source.model.digest)
        if model is None:
            model = _Model(source)
            # Kept before the grid check: a text the check refuses is refused again from
            # any path (its own message) without compiling again.
            _MODELS[source.model.digest] = model
            _COUNT[0] += 1
        made = CompiledModel(source, model)
        for values in parameter_corners(source.model):
            made.check_directions(values)
        _COMPILED[key] = made
        _LOADED.add(source.model.digest)
        return made


def loaded_here(digest: str) -> bool:
    """Whether a text of this digest has loaded in this process: run, compiled and passed
    the grid check at its defaults and the ends of its ranges (the viewer starts no child
    to check it again)."""
    return digest in _LOADED


def check_directions(source: ModelSource, values: dict[str, float]) -> None:
    """The grid check at these parameter values (compiling the file if need be)."""
    compiled_model(source).check_directions(values)

