"""A student's model file read and checked without running it (no numba, no exec).

The form (docs/user-models.md says it to users):

    NAME = "Blinn-Phong (mine)"                     # optional: the display name
    FORMULA = "S = max(0, n.h)^b"                    # optional: one line for probe / report
    PARAMETERS = {"b": (32.0, 0.0, 10000.0, "exponent b of (n.h)^b")}  # name -> (default, lo, hi, text)

    def S(n_dot_l, n_dot_v, n_dot_h, v_dot_h, b):   # the specular factor
        return max(0.0, n_dot_h) ** b

    def D(...), F(...), G(...)                       # optional, all three or none

Every model function takes the four dot products first (n.l, n.v, n.h, v.h, in this
order, whatever the names), then the parameters it reads, by their PARAMETERS names, in
any order. PARAMETERS must be a literal (it is read with ast.literal_eval: the checks
here never execute the file), so the viewer can check a file as the student types.
"""
from __future__ import annotations

import ast
import hashlib
import math
import os
import pathlib
import stat
import warnings
from dataclasses import dataclass

from ..errors import LINE_LIMIT, SceneError, one_line, shorten

__all__ = ["UserModelError", "Parameter", "UserModel", "read_model_file", "ModelSource", "MODEL_FUNCTIONS",
           "TERM_FUNCTIONS", "DOT_PRODUCTS", "MAX_MODEL_BYTES"]

MODEL_FUNCTIONS = ("S", "D", "F", "G")
TERM_FUNCTIONS = ("D", "F", "G")
DOT_PRODUCTS = ("n.l", "n.v", "n.h", "v.h")
MAX_MODEL_BYTES = 1 << 20  # a model is a page of Python; a megabyte is a mistake
MAX_PARAMETERS = 32


class UserModelError(SceneError):
    """Something wrong with a model file: ``str(e)`` is "<file>:<line>: <reason>" (line 0
    where no line is to blame: the file missing, a function not defined)."""

    def __init__(self, path, line: int, reason: str):
        self.path, self.line, self.reason = _display(path), int(line), one_line(reason)
        # The whole line within errors.LINE_LIMIT, so that the CLI's guard never cuts out
        # the file and line: the reason gives way first, then the path's middle.
        room = LINE_LIMIT - len("shadelab: error: ") - len(f":{self.line}: ")
        self.reason = shorten(self.reason, max(60, room - min(len(self.path), 60)))
        self.path = shorten(self.path, max(20, room - len(self.reason)))
        super().__init__(f"{self.path}:{self.line}: {self.reason}")


def _display(path) -> str:
    """A model file's path as messages show it: from the current directory when the file
    lies under it (as the student named it), else absolute."""
    text = os.fsdecode(path)
    try:
        relative = os.path.relpath(text)
    except ValueError:  # another drive (Windows)
        return text
    return relative if not relative.startswith(os.pardir) else text


@dataclass(frozen=True)
class Parameter:
    """One parameter of a model file: a closed range [lo, hi], finite, lo <= default <= hi."""

    name: str
    default: float
    lo: float
    hi: float
    description: str

    def allowed(self) -> str:
        return f"must be a number in [{self.lo:g}, {self.hi:g}]"


@dataclass(frozen=True)
class UserModel:
    """A checked (and, from load_user_model with compile=True, compiled) model file."""

    path: pathlib.Path
    name: str
    parameters: tuple[Parameter, ...]
    has_terms: bool
    digest: str
    formula: str

    def parameter(self, name: str) -> Parameter | None:
        return next((p for p in self.parameters if p.name == name), None)

    def defaults(self) -> dict[str, float]:
        return {p.name: p.default for p in self.parameters}


@dataclass(frozen=True)
class ModelSource:
    """What read_model_file found: the model, the text, and each function's arguments
    after the four dot products and the line it is defined on."""

    model: UserModel
    text: str
    arguments: dict  # function name -> tuple of parameter names it takes
    lines: dict  # function name -> line of its def


def _shown(path) -> str:
    return os.fsdecode(path)


def _read_text(path: pathlib.Path, shown: str) -> str:
    try:
        # O_NONBLOCK: a FIFO must not block the viewer; fstat refuses anything not a file.
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise UserModelError(shown, 0, "no such model file") from None
    except OSError as e:
        raise UserModelError(shown, 0, f"cannot be opened ({e.strerror or e.__class__.__name__})") from None
    except ValueError:
        raise UserModelError(shown, 0, "the file name holds a NUL byte") from None
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            raise UserModelError(shown, 0, "is not a regular file (a model file is a .py file)")
        with os.fdopen(fd, "rb", closefd=False) as f:
            data = f.read(MAX_MODEL_BYTES + 1)
    except OSError as e:
        raise UserModelError(shown, 0, f"cannot be read ({e.strerror or e.__class__.__name__})") from None
    finally:
        os.close(fd)
    if len(data) > MAX_MODEL_BYTES:
        raise UserModelError(shown, 0, f"larger than {MAX_MODEL_BYTES:,} bytes: not a model file")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = data[:e.start].count(b"\n") + 1
        raise UserModelError(shown, line, "not UTF-8 text") from None


def _assignments(tree: ast.Module) -> dict:
    """Module-level ``NAME = value`` statements: name -> the Assign node (the last one)."""
    out = {}
    for node in tree.body:
        if isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name):
            out[node.targets[0].id] = node
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name) and node.value is not None:
            out[node.target.id] = node
    return out


def _number(value) -> float | None:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    try:
        x = float(value)
    except OverflowError:
        return None
    return x if math.isfinite(x) else None


def _parameters(node, shown: str) -> tuple[Parameter, ...]:
    if node is None:
        return ()
    line = node.lineno
    try:
        table = ast.literal_eval(node.value)
    except (ValueError, TypeError, SyntaxError, MemoryError, RecursionError):
        raise UserModelError(shown, line, "PARAMETERS must be a literal dict {name: (default, lo, hi, "
                                          "\"description\")} of plain numbers and strings") from None
    if not isinstance(table, dict):
        raise UserModelError(shown, line, "PARAMETERS must be a dict {name: (default, lo, hi, \"description\")}")
    if len(table) > MAX_PARAMETERS:
        raise UserModelError(shown, line, f"PARAMETERS has {len(table)} entries: at most {MAX_PARAMETERS}")
    # Each entry's own line, so that the message points at the bad one.
    entry_lines = {}
    if isinstance(node.value, ast.Dict):
        for k, v in zip(node.value.keys, node.value.values):
            if isinstance(k, ast.Constant):
                entry_lines[k.value] = v.lineno
    out = []
    for name, entry in table.items():
        at = entry_lines.get(name, line)
        if not isinstance(name, str) or not name.isidentifier() or name.startswith("_"):
            raise UserModelError(shown, at, f"PARAMETERS key {name!r}: must be a Python name (not starting with _)")
        if not isinstance(entry, tuple) or len(entry) != 4:
            raise UserModelError(shown, at, f"PARAMETERS[{name!r}] = {entry!r}: must be (default, lo, hi, "
                                            "\"one-line description\")")
        default, lo, hi, text = *(_number(v) for v in entry[:3]), entry[3]
        if default is None or lo is None or hi is None:
            raise UserModelError(shown, at, f"PARAMETERS[{name!r}] = {entry!r}: default, lo and hi must be finite "
                                            "numbers")
        if lo > hi:
            raise UserModelError(shown, at, f"PARAMETERS[{name!r}]: lo = {lo:g} > hi = {hi:g}")
        if not lo <= default <= hi:
            raise UserModelError(shown, at, f"PARAMETERS[{name!r}]: default {default:g} outside [{lo:g}, {hi:g}]")
        if not isinstance(text, str) or "\n" in text or not text.strip():
            raise UserModelError(shown, at, f"PARAMETERS[{name!r}]: the description must be one non-empty line "
                                            "of text")
        out.append(Parameter(name, default, lo, hi, text.strip()))
    return tuple(out)


def _string(node, key: str, shown: str) -> str | None:
    if node is None:
        return None
    value = node.value
    if not (isinstance(value, ast.Constant) and isinstance(value.value, str)) or "\n" in value.value:
        raise UserModelError(shown, node.lineno, f"{key} must be one line of text (a string literal)")
    return value.value.strip()


def _functions(tree: ast.Module) -> dict:
    return {node.name: node for node in tree.body if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))}


def _arguments(fn: ast.FunctionDef, parameters: tuple[Parameter, ...], shown: str) -> tuple[str, ...]:
    """The parameter names ``fn`` takes after the dot products, or UserModelError."""
    a = fn.args
    names = [p.name for p in parameters]
    where = fn.lineno
    if isinstance(fn, ast.AsyncFunctionDef):
        raise UserModelError(shown, where, f"{fn.name} must be a plain def, not async")
    if a.vararg or a.kwarg or a.kwonlyargs or a.posonlyargs or a.defaults:
        raise UserModelError(shown, where, f"{fn.name}: plain arguments only (no *args, **kwargs, /, * or "
                                           "default values): the dot products, then parameter names")
    given = [x.arg for x in a.args]
    form = f"{fn.name}(n_dot_l, n_dot_v, n_dot_h, v_dot_h" + "".join(f", {n}" for n in names) + ")"
    if len(given) < 4:
        raise UserModelError(shown, where, f"{fn.name} takes {len(given)} argument(s): it must take the four dot "
                                           f"products n.l, n.v, n.h, v.h first, then parameters, e.g. {form}")
    for arg in given[:4]:
        if arg in names:
            raise UserModelError(shown, where, f"{fn.name}: {arg!r} is argument {given.index(arg) + 1}, where a dot "
                                               f"product goes: the first four are n.l, n.v, n.h, v.h, e.g. {form}")
    rest = given[4:]
    for arg in rest:
        if arg not in names:
            defined = ", ".join(names) if names else "no parameters"
            raise UserModelError(shown, where, f"{fn.name}: argument {arg!r} is not in PARAMETERS (it defines "
                                               f"{defined})")
    return tuple(rest)


_READ: dict = {}  # (path, inode, size, mtime_ns) -> ModelSource: the scene checks a file at every change
_GIVEN: dict = {}  # (path as given, current directory) -> ((inode, size, mtime_ns), ModelSource)


def read_model_file(path) -> ModelSource:
    """The model file at ``path`` parsed and checked (syntax, PARAMETERS, the functions
    and their arguments) without executing it; UserModelError otherwise."""
    # Called several times a frame (the scene's material, the shader): a path seen before
    # costs one stat (pathlib and abspath cost a drag frame about 0.1 ms, 2% of it).
    given = (path, os.getcwd()) if isinstance(path, str) else None
    try:
        st = os.stat(path)
        seen = (st.st_ino, st.st_size, st.st_mtime_ns)
    except (OSError, ValueError, TypeError):
        seen = None
    hit = _GIVEN.get(given)
    if hit is not None and seen is not None and hit[0] == seen:
        return hit[1]
    shown = _shown(path)
    resolved = pathlib.Path(os.path.abspath(os.fsdecode(path)))
    stamp = (str(resolved),) + seen if seen is not None else None
    source = _READ.get(stamp) if stamp is not None else None
    if source is None:
        source = _read_checked(resolved, shown)
    if stamp is not None:
        if len(_READ) > 64:
            _READ.clear()
            _GIVEN.clear()
        _READ[stamp] = source
        if given is not None:
            _GIVEN[given] = (seen, source)
    return source


def _read_checked(resolved: pathlib.Path, shown: str) -> ModelSource:
    text = _read_text(resolved, shown)
    try:
        with warnings.catch_warnings():  # "invalid escape sequence" and the like: no warning lines
            warnings.simplefilter("ignore")
            tree = ast.parse(text, filename=shown)
    except SyntaxError as e:
        raise UserModelError(shown, e.lineno or 0, f"syntax error: {e.msg}") from None
    except (ValueError, MemoryError, RecursionError) as e:  # NUL bytes, absurd nesting
        raise UserModelError(shown, 0, f"cannot be parsed ({e.__class__.__name__})") from None
    assigned = _assignments(tree)
    parameters = _parameters(assigned.get("PARAMETERS"), shown)
    name = _string(assigned.get("NAME"), "NAME", shown) or resolved.stem
    formula = _string(assigned.get("FORMULA"), "FORMULA", shown) or ""
    functions = _functions(tree)
    if "S" not in functions:
        near = [n for n in functions if n.lower() == "s" or n.upper().startswith("S")]
        hint = f" (found {', '.join(near)}: names are case-sensitive)" if near else ""
        raise UserModelError(shown, 0, f"no function S (the specular factor: def S(n_dot_l, n_dot_v, n_dot_h, "
                                       f"v_dot_h, <parameters>)){hint}")
    terms = [t for t in TERM_FUNCTIONS if t in functions]
    if terms and len(terms) != 3:
        missing = [t for t in TERM_FUNCTIONS if t not in functions]
        raise UserModelError(shown, functions[terms[0]].lineno,
                             f"defines {', '.join(terms)} but not {', '.join(missing)}: define all of D, F, G or "
                             "none")
    arguments, lines = {}, {}
    for fname in MODEL_FUNCTIONS:
        if fname in functions:
            arguments[fname] = _arguments(functions[fname], parameters, shown)
            lines[fname] = functions[fname].lineno
    used = set().union(*arguments.values())
    unused = [p for p in parameters if p.name not in used]
    if unused:
        node = assigned["PARAMETERS"]
        raise UserModelError(shown, node.lineno, f"parameter {unused[0].name!r} is taken by none of "
                                                 f"{', '.join(arguments)}: add it to their arguments or remove it")
    digest = hashlib.sha256(text.encode("utf-8")).hexdigest()
    model = UserModel(resolved, name, parameters, bool(terms), digest, formula)
    return ModelSource(model, text, arguments, lines)
