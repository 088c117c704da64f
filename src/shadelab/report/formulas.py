"""The lighting formulas as small expression trees: one tree per term and variant, written
once and turned into LaTeX (for MathML in HTML, through latex2mathml), typst math (for the
PDF), and a number (``value``), so a test can evaluate the very formula on the page and
hold it against the renderer's kernel (tests/test_report_formulas.py).

The variants are keyed exactly as shading/formulas.py keys the probe's text formulas (the
same choices the shader specialises on); the symbols are the probe's: c = N.H, m the
roughness, F0 = f0, s the shininess.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Mapping

__all__ = ["Expr", "Sym", "Num", "Equation", "model_equations", "dot", "COLOUR", "HALF", "REFLECT",
           "S_OF_MODEL", "D", "G", "F", "S_COOK_TORRANCE"]

Env = Mapping[str, float]
Fmt = Callable[[float], str]

# Precedence: sums bind loosest, then products, then quotients-as-fractions (need none), powers.
_SUM, _PRODUCT, _POWER, _ATOM = 1, 2, 3, 4


class Expr:
    prec = _ATOM

    def latex(self, subst: Env, fmt: Fmt) -> str:
        raise NotImplementedError

    def typst(self, subst: Env, fmt: Fmt) -> str:
        raise NotImplementedError

    def value(self, env: Env) -> float:
        raise NotImplementedError

    # building
    def __add__(self, o): return Add((self, _e(o)))
    def __radd__(self, o): return Add((_e(o), self))
    def __sub__(self, o): return Sub(self, _e(o))
    def __rsub__(self, o): return Sub(_e(o), self)
    def __mul__(self, o): return Mul((self, _e(o)))
    def __rmul__(self, o): return Mul((_e(o), self))
    def __truediv__(self, o): return Div(self, _e(o))
    def __rtruediv__(self, o): return Div(_e(o), self)
    def __pow__(self, o): return Pow(self, _e(o))


def _e(x) -> Expr:
    return x if isinstance(x, Expr) else Num(float(x))


def _wrap(e: Expr, prec: int, kind: str, subst: Env, fmt: Fmt) -> str:
    text = getattr(e, kind)(subst, fmt)
    if e.prec < prec:
        return (r"\left(" + text + r"\right)") if kind == "latex" else f"({text})"
    return text


@dataclass(frozen=True)
class Num(Expr):
    x: float

    def latex(self, subst, fmt):
        return "{" + fmt(self.x) + "}"

    def typst(self, subst, fmt):
        return _typst_number(fmt(self.x))

    def value(self, env):
        return self.x


def _typst_number(text: str) -> str:
    # A decimal comma (Russian) would separate arguments in typst math: quote it as text.
    return f'"{text}"' if "," in text else text


@dataclass(frozen=True)
class Sym(Expr):
    """A symbol; a parameter is shown as its value where ``subst`` has it."""

    key: str
    tex: str
    typ: str

    def latex(self, subst, fmt):
        return "{" + fmt(subst[self.key]) + "}" if self.key in subst else self.tex

    def typst(self, subst, fmt):
        return _typst_number(fmt(subst[self.key])) if self.key in subst else self.typ

    def value(self, env):
        return float(env[self.key])

    @property
    def prec(self):  # noqa: D401 - a substituted negative number would need brackets; ours are >= 0
        return _ATOM


@dataclass(frozen=True)
class Add(Expr):
    terms: tuple
    prec = _SUM

    def latex(self, subst, fmt):
        return " + ".join(_wrap(t, _SUM, "latex", subst, fmt) for t in self.terms)

    def typst(self, subst, fmt):
        return " + ".join(_wrap(t, _SUM, "typst", subst, fmt) for t in self.terms)

    def value(self, env):
        return sum(t.value(env) for t in self.terms)


@dataclass(frozen=True)
class Sub(Expr):
    a: Expr
    b: Expr
    prec = _SUM

    def latex(self, subst, fmt):
        return _wrap(self.a, _SUM, "latex", subst, fmt) + " - " + _wrap(self.b, _PRODUCT, "latex", subst, fmt)

    def typst(self, subst, fmt):
        return _wrap(self.a, _SUM, "typst", subst, fmt) + " - " + _wrap(self.b, _PRODUCT, "typst", subst, fmt)

    def value(self, env):
        return self.a.value(env) - self.b.value(env)


@dataclass(frozen=True)
class Mul(Expr):
    factors: tuple
    prec = _PRODUCT

    def latex(self, subst, fmt):
        return _join([_wrap(f, _POWER, "latex", subst, fmt) for f in self._flat()], r" \cdot ", r" \, ")

    def typst(self, subst, fmt):
        return _join([_wrap(f, _POWER, "typst", subst, fmt) for f in self._flat()], " dot.c ", " ")

    def _flat(self):
        out = []
        for f in self.factors:
            out.extend(f._flat() if isinstance(f, Mul) else [f])
        return out

    def value(self, env):
        return math.prod(f.value(env) for f in self.factors)


def _join(parts: list[str], dot: str, space: str) -> str:
    """Factors side by side, with a dot before a factor that starts with a digit (so two
    numbers, e.g. 4 and a substituted m, never read as one)."""
    out = parts[0]
    for p in parts[1:]:
        out += (dot if p.lstrip('{"')[:1].isdigit() else space) + p
    return out


@dataclass(frozen=True)
class Div(Expr):
    a: Expr
    b: Expr
    prec = _PRODUCT

    def latex(self, subst, fmt):
        return r"\frac{" + self.a.latex(subst, fmt) + "}{" + self.b.latex(subst, fmt) + "}"

    def typst(self, subst, fmt):
        return "(" + self.a.typst(subst, fmt) + ")/(" + self.b.typst(subst, fmt) + ")"

    def value(self, env):
        return self.a.value(env) / self.b.value(env)


@dataclass(frozen=True)
class Pow(Expr):
    a: Expr
    b: Expr
    prec = _POWER

    def latex(self, subst, fmt):
        return _wrap(self.a, _ATOM, "latex", subst, fmt) + "^{" + self.b.latex(subst, fmt) + "}"

    def typst(self, subst, fmt):
        return _wrap(self.a, _ATOM, "typst", subst, fmt) + "^(" + self.b.typst(subst, fmt) + ")"

    def value(self, env):
        return self.a.value(env) ** self.b.value(env)


_CALLS = {"max": (r"\max", "max", max), "min": (r"\min", "min", min), "exp": (r"\exp", "exp", math.exp),
          "sqrt": (None, "sqrt", math.sqrt)}


@dataclass(frozen=True)
class Call(Expr):
    name: str
    args: tuple

    def latex(self, subst, fmt):
        tex = _CALLS[self.name][0]
        inner = ", ".join(a.latex(subst, fmt) for a in self.args)
        return r"\sqrt{" + inner + "}" if tex is None else tex + r"\left(" + inner + r"\right)"

    def typst(self, subst, fmt):
        return _CALLS[self.name][1] + "(" + ", ".join(a.typst(subst, fmt) for a in self.args) + ")"

    def value(self, env):
        return _CALLS[self.name][2](*(a.value(env) for a in self.args))


def call(name, *args) -> Call:
    return Call(name, tuple(_e(a) for a in args))


@dataclass(frozen=True)
class Equation:
    """lhs = rhs, with side conditions in words (keys into the strings table) and, for
    the value, the cases the words describe (``zero_if``: any of these > 0 makes it 0)."""

    lhs: str  # LaTeX and typst of the left side: "tex|typst"
    rhs: Expr
    note: str = ""  # a strings-table key, e.g. "zero_if_nl"
    zero_if: tuple[Callable[[Env], bool], ...] = ()
    term: str = ""  # which term it defines (S, D, F, G, colour, H, R)

    def latex(self, subst: Env, fmt: Fmt) -> str:
        return self.lhs.split("|")[0] + " = " + self.rhs.latex(subst, fmt)

    def typst(self, subst: Env, fmt: Fmt) -> str:
        return self.lhs.split("|")[1] + " = " + self.rhs.typst(subst, fmt)

    def value(self, env: Env) -> float:
        return 0.0 if any(z(env) for z in self.zero_if) else self.rhs.value(env)


def dot(a: str, b: str) -> Sym:
    """The dot product of two unit vectors, e.g. dot("N", "L"): key "nl"."""
    return Sym(f"{a}{b}".lower(), rf"(\mathbf{{{a}}} \cdot \mathbf{{{b}}})", f"(bold({a}) dot bold({b}))")


NL, NV, NH, VH, RV = dot("N", "L"), dot("N", "V"), dot("N", "H"), dot("V", "H"), dot("R", "V")
M = Sym("m", "m", "m")
F0 = Sym("f0", "F_0", "F_0")
SHININESS = Sym("s", "s", "s")  # Phong's exponent a (material.shininess)
BLINN_SHININESS = Sym("b", "b", "b")  # Blinn-Phong's own exponent (material.blinn_shininess)
PI = Sym("pi", r"\pi", "pi")
KA, KD, KS = Sym("ka", "k_a", "k_a"), Sym("kd", "k_d", "k_d"), Sym("ks", "k_s", "k_s")
IA, ID, IS = Sym("ia", "I_a", "I_a"), Sym("id", "I_d", "I_d"), Sym("is", "I_s", "I_s")
S_SYM = Sym("S", "S", "S")
X = Sym("x", "x", "x")

COLOUR = Equation("I|I", KA * IA + KD * ID * call("max", 0, NL) + KS * IS * S_SYM, "colour_note", term="colour")
HALF = Equation(r"\mathbf{H}|bold(H)", Div(Sym("lv", r"\mathbf{L} + \mathbf{V}", "bold(L) + bold(V)"),
                                         Sym("lvn", r"\left|\mathbf{L} + \mathbf{V}\right|",
                                             "abs(bold(L) + bold(V))")), "half_note", term="H")
REFLECT = Equation(r"\mathbf{R}|bold(R)", Sub(Mul((Num(2.0), NL, Sym("n", r"\mathbf{N}", "bold(N)"))),
                                              Sym("l", r"\mathbf{L}", "bold(L)")), "reflect_note", term="R")


def _nl_off(env):
    return env["nl"] <= 0.0


def _nv_off(env):
    return env["nv"] <= 0.0


def _nh_off(env):
    return env["nh"] <= 0.0


S_OF_MODEL = {
    "lambert": Equation("S|S", Num(0.0), "lambert_note", term="S"),
    "phong": Equation("S|S", call("max", 0, RV) ** SHININESS, "zero_if_nl", (_nl_off,), term="S"),
    "blinn_phong": Equation("S|S", call("max", 0, NH) ** BLINN_SHININESS, "zero_if_nl", (_nl_off,), term="S"),
}
_C2 = NH ** 2
_BECKMANN_EXP = call("exp", Div(_C2 - 1, M ** 2 * _C2))
D = {
    ("beckmann", "text"): Equation("D|D", Div(_BECKMANN_EXP, Mul((Num(4.0), M ** 2, NH ** 4))),
                                   "zero_if_nh", (_nh_off,), term="D"),
    ("beckmann", "physical"): Equation("D|D", Div(_BECKMANN_EXP, Mul((PI, M ** 2, NH ** 4))),
                                       "zero_if_nh", (_nh_off,), term="D"),
    ("ggx", "text"): Equation("D|D", Div(M ** 2, PI * ((M ** 2 - 1) * _C2 + 1) ** 2), "zero_if_nh", (_nh_off,),
                              term="D"),
}
D[("ggx", "physical")] = D[("ggx", "text")]

_V_CAVITY = Equation("G|G", call("min", 1, Div(Mul((Num(2.0), NH, NV)), VH), Div(Mul((Num(2.0), NH, NL)), VH)),
                     term="G")


def _smith_beckmann_g1(x: Expr) -> Expr:
    """Walter et al. 2007's rational fit, shown through a = x / (m sqrt(1 - x^2))."""
    return Sym(f"g1b_{x.key}", rf"G_1\left({x.tex}\right)", f"G_1({x.typ})")


def _smith_ggx_g1(x: Sym) -> Expr:
    return Div(Mul((Num(2.0), x)), x + call("sqrt", M ** 2 + (1 - M ** 2) * x ** 2))


A_SYM = Sym("a", "a", "a")
SMITH_BECKMANN_A = Equation("a|a", Div(X, M * call("sqrt", 1 - X ** 2)), term="a")
SMITH_BECKMANN_G1 = Equation(r"G_1(x)|G_1(x)",
                             Div(Num(3.535) * A_SYM + Num(2.181) * A_SYM ** 2,
                                 1 + Num(2.276) * A_SYM + Num(2.577) * A_SYM ** 2), "smith_beckmann_note",
                             term="G1")
G = {
    ("v_cavity", "beckmann"): _V_CAVITY,
    ("v_cavity", "ggx"): _V_CAVITY,
    ("smith", "beckmann"): Equation("G|G", Mul((_smith_beckmann_g1(NL), _smith_beckmann_g1(NV))), "smith_note",
                                    term="G"),
    ("smith", "ggx"): Equation("G|G", Mul((_smith_ggx_g1(NL), _smith_ggx_g1(NV))), term="G"),
}
F = {
    "schlick": Equation("F|F", F0 + (1 - F0) * (1 - NV) ** 5, term="F"),
    "schlick_vh": Equation("F|F", F0 + (1 - F0) * (1 - VH) ** 5, term="F"),
    "simple": Equation("F|F", Div(Num(1.0), 1 + NV), term="F"),
}
_FGD = Mul((Sym("F", "F", "F"), Sym("G", "G", "G"), Sym("D", "D", "D")))
S_COOK_TORRANCE = {
    "text": Equation("S|S", Div(_FGD, Mul((NV, NL))), "zero_if_nl_nv", (_nl_off, _nv_off), term="S"),
    "physical": Equation("S|S", Div(Mul((PI, _FGD)), Mul((Num(4.0), NV))), "zero_if_nl_nv", (_nl_off, _nv_off),
                         term="S"),
}


def smith_beckmann_g1_value(x: float, m: float) -> float:
    """G1 of the fit, evaluated from the two equations on the page (a, then G1 or 1)."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    a = SMITH_BECKMANN_A.rhs.value({"x": x, "m": m})
    return 1.0 if a >= 1.6 else SMITH_BECKMANN_G1.rhs.value({"a": a})


def model_equations(material: Mapping) -> list[Equation]:
    """The equations of the material's model, in reading order: colour, S, then (for
    Cook-Torrance) D, G (and Smith-Beckmann's a and G1), F."""
    model = material["model"]
    out = [COLOUR]
    if model != "cook_torrance":
        return out + [S_OF_MODEL[model]]
    d, g, f, n = material["distribution"], material["geometry"], material["fresnel"], material["normalization"]
    out += [S_COOK_TORRANCE[n], D[d, n], G[g, d]]
    if (g, d) == ("smith", "beckmann"):
        out += [SMITH_BECKMANN_A, SMITH_BECKMANN_G1]
    return out + [F[f]]


def parameters(material: Mapping) -> dict[str, float]:
    """The scalar parameters substituted into the formulas: m, F0, s, b (and pi stays a
    symbol); b, Blinn-Phong's exponent, is s where the material leaves it out (as a scene does)."""
    b = material.get("blinn_shininess")
    return {"m": float(material["roughness"]), "f0": float(material["f0"]), "s": float(material["shininess"]),
            "b": float(material["shininess"] if b is None else b)}
