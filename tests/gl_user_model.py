"""A model file's frame redrawn by plain OpenGL from its frame record alone (issue #34; a
test oracle beside gl_reference.py, which it extends: shadelab never imports either).

The record (``render --frame-json``) of a model file's frame holds the file's source text
and every parameter's value (usermodel/record.py). ``glsl_of(source)`` translates the
file's subset of Python to GLSL with Python's own parser (ast): scalar float functions of
the four dot products and the parameters; + - * / // % ** and unary minus; comparisons
(chained too), ``and`` / ``or`` / ``not`` in conditions, ``x if c else y``; ``math.*``
functions and constants (and ``from math import ...``); ``min`` / ``max`` / ``abs`` /
``float``; ``if`` / ``elif`` / ``else``, ``return``, local assignments (``=`` and ``+=``
and the like); calls between the file's own functions; module-level number constants.
Anything else (a loop, a list, a keyword argument, a string, recursion, ...) is refused
with its line (GLSLRefused). ``x ** y`` follows Python's float power (0 ** 0 = 1, a
negative base with an integer exponent signed by its parity, a fractional one NaN);
``x ** n`` for a small integer literal n is a product, as numba computes it.

``UserModelGL`` is gl_reference.GLReference with the lighting's S taken from the
translated file: the built-in GLSL (gl_reference._LIGHTING: uniforms, tone map) is kept
as it is and the model file's path is added beside it: ``user_lit`` does what shadelab
does around S (usermodel/compiled.py): colour = ka Ia + kd Id max(0, n.l) + ks Is S,
h = normalize(l + v) (n where l + v vanishes), S only where n.l > 0, at most 1e30, and the
error colour (1e30, 0, 1e30) before the tone map where S is NaN or inf.
"""
from __future__ import annotations

import ast
import math

import numpy as np

from gl_reference import _FRAGMENT, _LIGHTING, _VERTEX, GLReference, from_record

__all__ = ["GLSLRefused", "glsl_of", "UserModelGL", "user_from_record", "FLOAT32_TINY"]

FLOAT32_TINY = float(np.finfo(np.float32).tiny)  # |l + v|^2 below this: h = n (usermodel/fast.py)
_DOTS = 4  # n.l, n.v, n.h, v.h: every model function's first four arguments
_SKIPPED = ("NAME", "FORMULA", "PARAMETERS")  # read by shadelab, not part of the lighting

# math.<name> -> (GLSL function, number of arguments); None: a formula below.
_MATH = {"sqrt": "sqrt", "exp": "exp", "log2": "log2", "sin": "sin", "cos": "cos", "tan": "tan", "asin": "asin",
         "acos": "acos", "atan": "atan", "sinh": "sinh", "cosh": "cosh", "tanh": "tanh", "floor": "floor",
         "ceil": "ceil", "fabs": "abs", "trunc": "trunc", "degrees": "degrees", "radians": "radians"}
_MATH_OTHER = {"log", "log10", "pow", "atan2", "hypot", "copysign", "isnan", "isinf", "isfinite", "exp2", "expm1",
               "log1p"}
_MATH_CONSTANTS = {"pi": math.pi, "e": math.e, "tau": math.tau, "inf": math.inf, "nan": math.nan}
_OPS = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/"}
_COMPARE = {ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">", ast.GtE: ">=", ast.Eq: "==", ast.NotEq: "!="}

# Python's float power, NaN and inf, in GLSL 3.30 (no literals for them).
_HELPERS = """
const float USER_INF = uintBitsToFloat(0x7f800000u);
const float USER_NAN = uintBitsToFloat(0x7fc00000u);
float py_pow(float x, float y) {  // x ** y as Python's float power
    if (y == 0.0 || x == 1.0) return 1.0;
    if (isnan(x) || isnan(y)) return USER_NAN;
    if (x == 0.0) return y > 0.0 ? 0.0 : USER_INF;
    if (x < 0.0) {
        if (floor(y) != y) return USER_NAN;
        float r = pow(-x, y);
        return mod(y, 2.0) == 1.0 ? -r : r;
    }
    return pow(x, y);
}
float py_mod(float x, float y) { return x - y * floor(x / y); }  // Python's %: the divisor's sign
"""


class GLSLRefused(ValueError):
    """A construct of the model file the translator does not take: ``line`` and ``what``."""

    def __init__(self, line: int, what: str):
        self.line, self.what = line, what
        super().__init__(f"line {line}: {what}")


def _literal(value: float) -> str:
    if math.isnan(value):
        return "USER_NAN"
    if math.isinf(value):
        return "USER_INF" if value > 0 else "(-USER_INF)"
    text = repr(float(value))
    return text if any(c in text for c in ".e") else text + ".0"


def _name(kind: str, name: str, line: int) -> str:
    """A GLSL name for a Python one: a prefix per kind keeps clear of GLSL's own words."""
    if "__" in name:
        raise GLSLRefused(line, f"the name {name!r} (GLSL reserves names with '__')")
    return f"{kind}_{name}"


class _Function:
    """One def of the file translated: GLSL text, the file's functions it calls."""

    def __init__(self, node: ast.FunctionDef, translator: "_Translator"):
        self.node, self.t = node, translator
        a = node.args
        if a.posonlyargs or a.vararg or a.kwonlyargs or a.kwarg or a.defaults or a.kw_defaults:
            raise GLSLRefused(node.lineno, f"{node.name}: only plain positional arguments")
        if node.decorator_list:
            raise GLSLRefused(node.lineno, f"{node.name}: a decorator")
        self.arguments = [x.arg for x in a.args]
        self.calls: set[str] = set()
        self.types = self._local_types()

    def _local_types(self) -> dict:
        """Each local name -> "float" or "bool", from what is assigned to it."""
        types = {name: "float" for name in self.arguments}
        assigned: dict[str, set] = {}
        for node in ast.walk(self.node):
            if isinstance(node, (ast.For, ast.While, ast.With, ast.Try, ast.Lambda, ast.FunctionDef, ast.Global,
                                 ast.Nonlocal, ast.ListComp, ast.GeneratorExp)) and node is not self.node:
                raise GLSLRefused(node.lineno, f"{type(node).__name__.lower()} (not in the GLSL subset)")
            if isinstance(node, ast.Assign):
                for target in node.targets:
                    if not isinstance(target, ast.Name):
                        raise GLSLRefused(node.lineno, "an assignment to anything but one name")
                    assigned.setdefault(target.id, set()).add(self._kind(node.value))
            elif isinstance(node, (ast.AugAssign, ast.AnnAssign)):
                if not isinstance(node.target, ast.Name):
                    raise GLSLRefused(node.lineno, "an assignment to anything but one name")
                assigned.setdefault(node.target.id, set()).add("float")
        for name, kinds in assigned.items():
            if len(kinds) > 1 or name in types and kinds != {"float"}:
                raise GLSLRefused(self.node.lineno, f"{self.node.name}: {name!r} holds a number and a truth value")
            types.setdefault(name, kinds.pop())
        return types

    @staticmethod
    def _kind(node) -> str:
        if isinstance(node, (ast.Compare, ast.BoolOp)) or (isinstance(node, ast.UnaryOp)
                                                           and isinstance(node.op, ast.Not)):
            return "bool"
        return "float"

    # ---- expressions ----------------------------------------------------------------
    def number(self, node) -> str:
        """A float-valued expression."""
        line = getattr(node, "lineno", self.node.lineno)
        if isinstance(node, ast.Constant):
            if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
                raise GLSLRefused(line, f"the constant {node.value!r} (numbers only)")
            return _literal(float(node.value))
        if isinstance(node, ast.Name):
            if node.id in self.types:
                if self.types[node.id] != "float":
                    raise GLSLRefused(line, f"{node.id!r} is a truth value where a number is wanted")
                return _name("v", node.id, line)
            if node.id in self.t.constants:
                return _name("c", node.id, line)
            if node.id in self.t.from_math:
                return self.number(ast.copy_location(ast.Attribute(ast.Name("math", ast.Load()),
                                                                   self.t.from_math[node.id], ast.Load()), node))
            raise GLSLRefused(line, f"the name {node.id!r} (not a local, an argument or a number constant)")
        if isinstance(node, ast.Attribute):
            if isinstance(node.value, ast.Name) and node.value.id == "math" and node.attr in _MATH_CONSTANTS:
                return _literal(_MATH_CONSTANTS[node.attr])
            raise GLSLRefused(line, f"the attribute {ast.unparse(node)} (math's constants only)")
        if isinstance(node, ast.UnaryOp):
            if isinstance(node.op, ast.USub):
                return f"(-{self.number(node.operand)})"
            if isinstance(node.op, ast.UAdd):
                return self.number(node.operand)
            raise GLSLRefused(line, f"the operator {type(node.op).__name__} on a number")
        if isinstance(node, ast.BinOp):
            return self._binary(node, line)
        if isinstance(node, ast.IfExp):
            return f"({self.truth(node.test)} ? {self.number(node.body)} : {self.number(node.orelse)})"
        if isinstance(node, ast.Call):
            return self._call(node, line)
        raise GLSLRefused(line, f"{type(node).__name__} ({ast.unparse(node)!r}: not in the GLSL subset)")

    def _binary(self, node, line) -> str:
        a, b = self.number(node.left), node.right
        if isinstance(node.op, ast.Pow):
            if isinstance(b, ast.Constant) and type(b.value) is int and 0 <= b.value <= 8:
                return "(" + " * ".join([f"({a})"] * b.value) + ")" if b.value else "1.0"  # as numba: a product
            return f"py_pow({a}, {self.number(b)})"
        if isinstance(node.op, ast.Mod):
            return f"py_mod({a}, {self.number(b)})"
        if isinstance(node.op, ast.FloorDiv):
            return f"floor({a} / {self.number(b)})"
        if type(node.op) in _OPS:
            return f"({a} {_OPS[type(node.op)]} {self.number(b)})"
        raise GLSLRefused(line, f"the operator {type(node.op).__name__}")

    def _call(self, node, line) -> str:
        if node.keywords:
            raise GLSLRefused(line, "a keyword argument")
        args = [self.number(a) for a in node.args]
        f = node.func
        if isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name) and f.value.id == "math":
            return self._math(f.attr, args, node, line)
        if isinstance(f, ast.Name):
            if f.id in self.t.from_math:
                return self._math(self.t.from_math[f.id], args, node, line)
            if f.id in ("min", "max") and len(args) >= 2:
                out = args[0]
                for x in args[1:]:
                    out = f"{f.id}({out}, {x})"  # GLSL's min(x, y) is y < x ? y : x: Python's order
                return out
            if f.id == "abs" and len(args) == 1:
                return f"abs({args[0]})"
            if f.id == "float" and len(args) == 1:
                return args[0]
            if f.id in self.t.functions:
                wanted = len(self.t.functions[f.id].args.args)
                if len(args) != wanted:
                    raise GLSLRefused(line, f"{f.id} takes {wanted} argument(s), given {len(args)}")
                self.calls.add(f.id)
                return f"{_name('f', f.id, line)}({', '.join(args)})"
        raise GLSLRefused(line, f"the call {ast.unparse(node.func)}(...) (math.*, min, max, abs, float and the "
                                "file's own functions only)")

    def _math(self, name, args, node, line) -> str:
        one = len(args) == 1
        if name in _MATH and one:
            return f"{_MATH[name]}({args[0]})"
        if name == "log" and len(args) in (1, 2):
            return f"log({args[0]})" if one else f"(log({args[0]}) / log({args[1]}))"
        if name == "log10" and one:
            return f"(log({args[0]}) * {_literal(1 / math.log(10))})"
        if name == "exp2" and one:
            return f"exp2({args[0]})"
        if name == "expm1" and one:
            return f"(exp({args[0]}) - 1.0)"
        if name == "log1p" and one:
            return f"log(1.0 + {args[0]})"
        if name == "pow" and len(args) == 2:
            return f"py_pow({args[0]}, {args[1]})"
        if name == "atan2" and len(args) == 2:
            return f"atan({args[0]}, {args[1]})"
        if name == "hypot" and len(args) == 2:
            return f"length(vec2({args[0]}, {args[1]}))"
        if name == "copysign" and len(args) == 2:
            return f"(sign({args[1]}) < 0.0 ? -abs({args[0]}) : abs({args[0]}))"
        raise GLSLRefused(line, f"math.{name} with {len(args)} argument(s) (not translated)")

    def truth(self, node) -> str:
        """A condition."""
        line = getattr(node, "lineno", self.node.lineno)
        if isinstance(node, ast.Compare):
            parts, left = [], node.left
            for op, right in zip(node.ops, node.comparators):
                if type(op) not in _COMPARE:
                    raise GLSLRefused(line, f"the comparison {type(op).__name__}")
                parts.append(f"({self.number(left)} {_COMPARE[type(op)]} {self.number(right)})")
                left = right
            return "(" + " && ".join(parts) + ")"
        if isinstance(node, ast.BoolOp):
            joined = " && " if isinstance(node.op, ast.And) else " || "
            return "(" + joined.join(self.truth(v) for v in node.values) + ")"
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.Not):
            return f"(!{self.truth(node.operand)})"
        if isinstance(node, ast.Constant) and isinstance(node.value, bool):
            return "true" if node.value else "false"
        if isinstance(node, ast.Name) and self.types.get(node.id) == "bool":
            return _name("v", node.id, line)
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr in (
                "isnan", "isinf", "isfinite") and isinstance(node.func.value, ast.Name) and node.func.value.id == "math":
            x = self.number(node.args[0]) if len(node.args) == 1 else None
            if x is None:
                raise GLSLRefused(line, f"math.{node.func.attr} takes one argument")
            return {"isnan": f"isnan({x})", "isinf": f"isinf({x})",
                    "isfinite": f"(!isnan({x}) && !isinf({x}))"}[node.func.attr]
        return f"({self.number(node)} != 0.0)"  # a number as a condition: Python's truth

    # ---- statements -----------------------------------------------------------------
    def body(self, statements, depth: int) -> list[str]:
        pad = "    " * depth
        out = []
        for s in statements:
            line = s.lineno
            if isinstance(s, ast.Expr) and isinstance(s.value, ast.Constant) and isinstance(s.value.value, str):
                continue  # a docstring
            if isinstance(s, ast.Pass):
                continue
            if isinstance(s, ast.Return):
                if s.value is None:
                    raise GLSLRefused(line, "return without a value (a model function returns a number)")
                out.append(f"{pad}return {self.number(s.value)};")
            elif isinstance(s, ast.Assign):
                value = s.value
                for target in s.targets:
                    kind = self.types[target.id]
                    out.append(f"{pad}{_name('v', target.id, line)} = "
                               f"{self.truth(value) if kind == 'bool' else self.number(value)};")
            elif isinstance(s, ast.AugAssign):
                op = ast.BinOp(ast.Name(s.target.id, ast.Load()), s.op, s.value)
                out.append(f"{pad}{_name('v', s.target.id, line)} = {self.number(ast.copy_location(op, s))};")
            elif isinstance(s, ast.AnnAssign) and s.value is not None:
                out.append(f"{pad}{_name('v', s.target.id, line)} = {self.number(s.value)};")
            elif isinstance(s, ast.If):
                out.append(f"{pad}if ({self.truth(s.test)}) {{")
                out += self.body(s.body, depth + 1)
                if s.orelse:
                    out.append(f"{pad}}} else {{")
                    out += self.body(s.orelse, depth + 1)
                out.append(f"{pad}}}")
            else:
                raise GLSLRefused(line, f"the statement {type(s).__name__.lower()} (not in the GLSL subset)")
        return out

    def glsl(self) -> str:
        line = self.node.lineno
        head = ", ".join(f"float {_name('v', a, line)}" for a in self.arguments)
        body = self.body(self.node.body, 1)
        local = [f"    {kind} {_name('v', n, line)} = {'false' if kind == 'bool' else '0.0'};"
                 for n, kind in self.types.items() if n not in self.arguments]
        return f"float {_name('f', self.node.name, line)}({head}) {{\n" + "\n".join(local + body) + "\n}\n"


class _Translator:
    def __init__(self, source: str):
        tree = ast.parse(source)
        self.functions: dict[str, ast.FunctionDef] = {}
        self.constants: dict[str, float] = {}
        self.from_math: dict[str, str] = {}
        for node in tree.body:
            if isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant) and isinstance(node.value.value,
                                                                                                   str):
                continue
            if isinstance(node, ast.Import) and all(a.name == "math" and a.asname in (None, "math")
                                                    for a in node.names):
                continue
            if isinstance(node, ast.ImportFrom) and node.module == "math" and not node.level:
                for a in node.names:
                    self.from_math[a.asname or a.name] = a.name
                continue
            if isinstance(node, ast.FunctionDef):
                self.functions[node.name] = node
                continue
            if isinstance(node, (ast.Assign, ast.AnnAssign)):
                targets = node.targets if isinstance(node, ast.Assign) else [node.target]
                names = [t.id for t in targets if isinstance(t, ast.Name)]
                if len(names) == len(targets) and all(n in _SKIPPED for n in names):
                    continue
                if len(names) == 1 == len(targets):
                    try:
                        value = ast.literal_eval(node.value)
                    except ValueError:
                        value = None
                    if isinstance(value, (int, float)) and not isinstance(value, bool):
                        self.constants[names[0]] = float(value)
                        continue
            raise GLSLRefused(node.lineno, f"the top-level {type(node).__name__.lower()} (a model file holds "
                                           "functions, number constants, NAME, FORMULA, PARAMETERS and import math)")
        if "S" not in self.functions:
            raise GLSLRefused(0, "no function S")

    def glsl(self) -> str:
        made = {name: _Function(node, self) for name, node in self.functions.items()}
        texts = {name: f.glsl() for name, f in made.items()}  # fills each one's calls
        order, state = [], {}

        def visit(name, line):  # GLSL needs a function defined before its callers; no recursion
            if state.get(name) == "done":
                return
            if state.get(name) == "open":
                raise GLSLRefused(line, f"{name} calls itself (recursion: GLSL has none)")
            state[name] = "open"
            for callee in sorted(made[name].calls):
                visit(callee, made[name].node.lineno)
            state[name] = "done"
            order.append(name)

        for name in made:
            visit(name, made[name].node.lineno)
        constants = "".join(f"const float {_name('c', n, 0)} = {_literal(v)};\n" for n, v in self.constants.items())
        return _HELPERS + constants + "".join(texts[n] for n in order)


def glsl_of(source: str) -> str:
    """The model file's functions in GLSL 3.30 (each ``f_<name>``, its arguments ``v_<name>``),
    Python's power and modulo as helpers; GLSLRefused naming the line of what it does not take."""
    return _Translator(source).glsl()


def _user_lighting(source: str, s_arguments: list[str]) -> str:
    """gl_reference's lighting (uniforms, tone map) as it is, then the file's functions and
    ``user_lit``: shadelab's colour around the file's S."""
    parameters = s_arguments[_DOTS:]
    uniforms = "".join(f"uniform float {_name('p', p, 0)};\n" for p in parameters)
    call = ", ".join(["nl", "nv", "nh", "vh"] + [_name("p", p, 0) for p in parameters])
    return _LIGHTING + uniforms + glsl_of(source) + f"""
vec3 user_lit(vec3 n_in, vec3 p) {{  // usermodel/compiled.py's lit_rows, the file's S in it
    vec3 n = normalize(n_in);
    vec3 l = normalize(light_pos - p);
    vec3 v = ortho == 1 ? view_dir : normalize(eye - p);
    float nl = dot(n, l);
    float s = 0.0;
    if (nl > 0.0) {{
        vec3 hs = l + v;
        vec3 h = dot(hs, hs) < {FLOAT32_TINY!r} ? n : normalize(hs);
        float nv = dot(n, v), nh = dot(n, h), vh = dot(v, h);
        s = f_S({call});
        if (isnan(s) || isinf(s)) return tone_map(vec3(1e30, 0.0, 1e30));  // the error colour
        s = min(s, S_MAX);
    }}
    return tone_map(ka * Ia + kd * Id * max(0.0, nl) + ks * Is * s);
}}
"""


def _with_user_lighting(shader: str, lighting: str) -> str:
    """A gl_reference shader with its lighting extended and its main calling user_lit."""
    head, main = shader.split(_LIGHTING)
    return head + lighting + main.replace(" lit(", " user_lit(")


class UserModelGL(GLReference):
    """gl_reference's context with a model file's S: ``UserModelGL(source, s_arguments)``,
    then ``set_frame(frame, mesh, parameters, ...)`` and ``draw(background)``."""

    def __init__(self, source: str, s_arguments: list[str]):
        import moderngl

        self.ctx = moderngl.create_standalone_context(backend="egl")
        self.renderer_name = self.ctx.info["GL_RENDERER"]
        lighting = _user_lighting(source, s_arguments)
        self.program = self.ctx.program(vertex_shader=_with_user_lighting(_VERTEX, lighting),
                                        fragment_shader=_with_user_lighting(_FRAGMENT, lighting))
        self.parameters = s_arguments[_DOTS:]
        self._mesh = self._vao = self._fbo = self._size = None

    def _set(self, name, value):
        try:
            uniform = self.program[name]
        except KeyError:  # not read by this program (the compiler dropped it)
            return
        uniform.value = value

    def set_frame(self, frame, mesh, parameters: dict, tonemap: str = "clamp", exposure: float = 0.0,
                  lighting: str = "phong", cull: bool = True, front_face: str = "ccw"):
        """Every uniform of a frame built by from_record, the file's parameters by name."""
        import moderngl

        self._bind_mesh(mesh)
        self._bind_size(frame.width, frame.height)
        self._set_field(mesh)  # the torus hull's tube normal (gl_reference's fragment shader)
        p = self.program
        p["world_from_model"].write(frame.world_from_model.T.astype("f4").tobytes())
        p["clip_from_world"].write(frame.clip_from_world.T.astype("f4").tobytes())
        linear = frame.world_from_model[:3, :3]
        p["normal_from_model"].write((linear / np.cbrt(np.linalg.det(linear))).T.astype("f4").tobytes())
        toward = frame.view_from_world[2, :3]
        ortho = frame.camera.projection == "orthographic"
        light, mat = frame.light, frame.material
        values = {"eye": tuple(frame.camera.eye_world), "ortho": int(ortho),
                  "view_dir": tuple(toward / np.linalg.norm(toward)), "light_pos": tuple(light["position"]),
                  "Ia": tuple(light["ambient"]), "Id": tuple(light["diffuse"]), "Is": tuple(light["specular"]),
                  "ka": tuple(mat["ambient"]), "kd": tuple(mat["diffuse"]), "ks": tuple(mat["specular"]),
                  "tonemap": ("clamp", "reinhard", "aces").index(tonemap), "exposure_gain": 2.0 ** exposure,
                  "lighting": ("phong", "gouraud", "flat").index(lighting), "srgb_count": 0}
        field = getattr(mesh, "normal_field", None)  # the torus tube's normals, as gl_reference sets them
        if field is not None:
            values.update({"field_centre": tuple(field.centre), "field_axis": tuple(field.axis),
                           "field_radius": float(field.major_radius)})
        values.update({_name("p", name, 0): float(parameters[name]) for name in self.parameters})
        for name, value in values.items():
            self._set(name, value)
        self.ctx.front_face = front_face
        self.ctx.enable(moderngl.DEPTH_TEST)
        if cull:
            self.ctx.enable(moderngl.CULL_FACE)
        else:
            self.ctx.disable(moderngl.CULL_FACE)


def user_from_record(record: dict):
    """(gl, frame, mesh, options) to redraw a model file's frame from its record alone:
    ``gl.set_frame(frame, mesh, **options); gl.draw(record["render"]["background"])``."""
    model = record["model_file"]
    source = model["source"]
    s = next(node for node in ast.parse(source).body if isinstance(node, ast.FunctionDef) and node.name == "S")
    gl = UserModelGL(source, [a.arg for a in s.args.args])
    frame, mesh, tone = from_record(record)
    options = dict(tone, parameters={k: v["value"] for k, v in model["parameters"].items()},
                   lighting=record["render"]["shading"], cull=record["render"]["cull"])
    return gl, frame, mesh, options
