"""The scene: every TOML table of a scene file, validated key by key.

A scene is an immutable mapping of dotted keys (``"body.a"``) to validated
values. ``SCHEMA`` describes each key once; loading a file, ``--set`` on the
command line, ``Scene.updated``, ``Scene(...)`` and the viewer's panel all go through
the same ``values.validate`` and the same ``LIMITS`` (rules over several keys), so a
value is refused the same way wherever it comes from.
"""
from __future__ import annotations

import os
import threading
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Callable, Iterable, Mapping

from .errors import SceneError, quote
from .geometry.bodies import KINDS as BODY_KINDS, MAX_PLANES, MAX_SIDES, PRESETS as BODY_PRESETS
from .limits import LENGTH_MAX, LENGTH_MIN, MAX_PROPORTION, fmt as _fmt, proportion_excess
from .geometry.tessellate import MAX_SEGMENTS
from .scene_io import parse_assignment, read_scene_file
from .shading.material import DISTRIBUTIONS, FRESNELS, GEOMETRIES, MATERIAL_MODELS, NORMALIZATIONS, RANGES, Material
from .usermodel import scene_keys as _user
from .shading.presets import PRESET_KEYS, PRESETS
from .values import show as _show, validate as _validate_key

__all__ = ["Scene", "SceneError", "SCHEMA", "LIMITS", "Key", "Limit", "parse_assignment", "frame_size", "check_tile"]

MAX_SIZE = 16384  # render.width / render.height upper bound, pixels
MAX_SAMPLES = 1 << 28  # width x height x ssaa^2: 1 GiB of float32 depth, drawn in tiles
# LENGTH_MIN, LENGTH_MAX, MAX_PROPORTION: see limits.py (the body class checks them too).
INTENSITY_MAX = 1e30  # light intensities: any larger saturates every pixel just the same
# Derived limits, so that every valid scene draws finite numbers. The float buffers
# (pipeline/buffers.py) hold world positions, depths and the lit colour in float32, whose
# largest number is 3.4e38: the body's world size (object.scale x its largest size) stays
# within WORLD_MAX (with translations and distances up to 1e30, every world coordinate is
# then under 3e30), and the lit colour, ka Ia + kd Id + ks Is S with S capped at
# shading.models.S_MAX = 1e30, within COLOUR_MAX.
WORLD_MAX = 1e30
COLOUR_MAX = 1e38
S_MAX = 1e30  # shading.models.S_MAX (not imported: the scene does not load numba); a test ties them


@dataclass(frozen=True)
class Key:
    """One scene key: its type, default, allowed range and a one-line doc."""

    name: str
    kind: str  # float | int | bool | enum | vec3 | rgb | rgb_hdr | plane
    default: Any
    doc: str
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple[str, ...] = ()
    optional: bool = False  # absent means "not given" (tessellation choice, preset overrides)
    bound: float | None = None  # vec3 / rgb_hdr: every component's magnitude at most this

    @property
    def section(self) -> str:
        return self.name.split(".", 1)[0]

    @property
    def leaf(self) -> str:
        return self.name.split(".", 1)[1]

    def allowed(self) -> str:
        """What is allowed, in words, for error messages and tooltips."""
        if self.kind == "enum":
            return "one of " + ", ".join(f'"{c}"' for c in self.choices)
        if self.kind == "bool":
            return "true or false"
        if self.kind == "planes":
            return f"a list of at most {int(self.hi)} planes [A, B, C, D], each of 4 finite numbers"
        if self.kind == "path":
            return "a file name (a non-empty string)"
        if self.kind == "params":
            return "a table of the model file's parameters, name = number within the file's range"
        if self.kind in ("vec3", "plane"):
            n = 4 if self.kind == "plane" else 3
            if self.bound is not None:
                return f"a list of {n} numbers in [-{_fmt(self.bound)}, {_fmt(self.bound)}]"
            return f"a list of {n} finite numbers"
        if self.kind == "rgb":
            return "a list of 3 numbers in [0, 1]"
        if self.kind == "rgb_hdr":
            return f"a list of 3 numbers in [0, {_fmt(self.bound)}]"
        what = "an integer" if self.kind == "int" else "a finite number"
        parts = []
        if self.lo is not None:
            parts.append(f"{'>' if self.lo_open else '>='} {_fmt(self.lo)}")
        if self.hi is not None:
            parts.append(f"{'<' if self.hi_open else '<='} {_fmt(self.hi)}")
        return what + (" " + " and ".join(parts) if parts else "")


@dataclass(frozen=True)
class Limit:
    """A rule over several keys, checked wherever a scene is made, like a key's range."""

    keys: tuple[str, ...]
    doc: str  # what is allowed, in words (``shadelab scene`` and the messages say it)
    excess: Callable[[Mapping[str, Any]], str | None]  # what is wrong with these values, or None


def _proportions(values: Mapping[str, Any]) -> str | None:
    return proportion_excess(*(values[k] for k in ("body.a", "body.b", "body.height")))


def _samples(values: Mapping[str, Any]) -> str | None:
    w, h, k = values["render.width"], values["render.height"], values["render.ssaa"]
    if w * h * k * k <= MAX_SAMPLES:
        return None
    return (f"render.width x render.height x render.ssaa^2 = {w} x {h} x {k}^2 = {w * h * k * k:,} samples: "
            f"at most {MAX_SAMPLES:,} (2^28) are allowed")


def _world_size(values: Mapping[str, Any]) -> str | None:
    s, size = values["object.scale"], max(values[k] for k in ("body.a", "body.b", "body.height"))
    if s * size <= WORLD_MAX:
        return None
    return (f"object.scale x the body's largest size (body.a, body.b, body.height) = {_fmt(s)} x {_fmt(size)} = "
            f"{s * size:.3g}: at most {_fmt(WORLD_MAX)} (the float buffers hold world lengths in float32)")


def _reflectance(values: Mapping[str, Any], leaf: str) -> tuple:
    """material.<leaf> as the frame will use it: given, else the preset's, else the default."""
    given = values.get(f"material.{leaf}")
    if given is not None:
        return given
    return tuple(PRESETS.get(values["material.preset"], {}).get(leaf, SCHEMA[f"material.{leaf}"].default))


def _lit_colour(values: Mapping[str, Any]) -> str | None:
    light = {k: values[f"light.{k}"] for k in ("ambient", "diffuse", "specular")}
    k = {leaf: _reflectance(values, leaf) for leaf in ("ambient", "diffuse", "specular")}
    for c in range(3):
        specular = light["specular"][c] * k["specular"][c] * S_MAX
        total = light["ambient"][c] * k["ambient"][c] + light["diffuse"][c] * k["diffuse"][c] + specular
        if total > COLOUR_MAX:
            return (f"light.specular x material.specular x S (up to {_fmt(S_MAX)}) = {_fmt(light['specular'][c])} x "
                    f"{_fmt(k['specular'][c])} x {_fmt(S_MAX)} (channel {'RGB'[c]}): the lit colour would reach "
                    f"{total:.3g}; at most {_fmt(COLOUR_MAX)} fits the float32 colour buffer")
    return None


SCHEMA: dict[str, Key] = {k.name: k for k in [
    Key("body.preset", "enum", "none", "a lab variant's body; body keys given with it override it",
        choices=("none",) + tuple(BODY_PRESETS)),
    Key("body.kind", "enum", "truncated_elliptic_cone", "the solid (docs/bodies.md says what each is)",
        choices=tuple(BODY_KINDS)),
    Key("body.a", "float", 1.0, "base ellipse semi-axis along x (model units)", lo=LENGTH_MIN, hi=LENGTH_MAX),
    Key("body.b", "float", 0.6, "base ellipse semi-axis along y (model units)", lo=LENGTH_MIN, hi=LENGTH_MAX),
    Key("body.height", "float", 2.0, "apex height above the base plane z = 0", lo=LENGTH_MIN, hi=LENGTH_MAX),
    Key("body.plane", "plane", (0.0, 0.3, 1.0, -1.2),
        "cutting plane [A, B, C, D] of A*x + B*y + C*z + D = 0 of the truncated_elliptic_cone; "
        "the side without the apex is kept"),
    Key("body.planes", "planes", (), "further cuts [[A, B, C, D], ...]: each keeps A*x + B*y + C*z + D <= 0 "
        "(the normal points out of the kept part)", hi=MAX_PLANES),
    Key("body.angle", "float", 90.0, "sector angle in degrees about the axis (cone_sector, cylinder_sector); "
        "wider than 180 is not convex", lo=0, lo_open=True, hi=180),
    Key("body.cut", "float", 0.0, "cutting height z of a segment (spherical_segment, ellipsoid_segment): "
        "the part below it is kept", lo=-LENGTH_MAX, hi=LENGTH_MAX),
    Key("body.sides", "int", 6, "sides of the regular base polygon (prism, pyramid)", lo=3, hi=MAX_SIDES),
    Key("body.file", "path", None, "mesh file for body.kind = \"mesh\" (OBJ, PLY, STL, glTF)", optional=True),
    Key("tessellation.tolerance", "float", 0.002,
        "max distance between the polyhedron and the true surface (model units)",
        lo=0, lo_open=True, optional=True),
    Key("tessellation.segments", "int", None,
        "segments uniform in the parametric angle (instead of tolerance)", lo=3, hi=MAX_SEGMENTS,
        optional=True),
    Key("object.rotation", "vec3", (-60.0, 0.0, 20.0),
        "X, Y, Z angles in degrees, applied X first, then Y, then Z, about the world axes"),
    Key("object.scale", "float", 1.0, "uniform scale about the body's centre", lo=LENGTH_MIN, hi=LENGTH_MAX),
    Key("object.translation", "vec3", (0.0, 0.0, 0.0), "where the body's centre is placed (world units)",
        bound=LENGTH_MAX),
    Key("camera.projection", "enum", "perspective", "projection", choices=("perspective", "orthographic")),
    Key("camera.fov", "float", 35.0, "vertical field of view in degrees (perspective; orthographic frames the same)",
        lo=1, hi=170),
    Key("camera.distance", "float", 5.0, "eye distance from the origin along +Z (world units)",
        lo=LENGTH_MIN, hi=LENGTH_MAX),
    Key("light.position", "vec3", (0.5, 0.4, 1.5), "point light position (world units; stays put as the body turns)",
        bound=LENGTH_MAX),
    Key("light.ambient", "rgb_hdr", (0.3, 0.3, 0.3), "light ambient intensity Ia (RGB, >= 0, may exceed 1)",
        bound=INTENSITY_MAX),
    Key("light.diffuse", "rgb_hdr", (1.0, 1.0, 1.0), "light diffuse intensity Id (RGB, >= 0)", bound=INTENSITY_MAX),
    Key("light.specular", "rgb_hdr", (1.0, 1.0, 1.0), "light specular intensity Is (RGB, >= 0)", bound=INTENSITY_MAX),
    Key("material.preset", "enum", "gold", "published material; explicit keys below override it",
        choices=("none",) + tuple(PRESETS)),
    Key("material.model", "enum", "cook_torrance", "lighting model (\"user\": material.user_model's file)",
        choices=MATERIAL_MODELS),
    Key("material.user_model", "path", None, "the model file of material.model = \"user\" (docs/user-models.md; "
        "relative to the scene file's folder)", optional=True),
    Key("material.user", "params", None, "the model file's parameters, [material.user] name = number; missing "
        "ones take the file's defaults", optional=True),
    Key("material.ambient", "rgb", (0.2, 0.2, 0.2), "ambient reflectance ka (RGB in [0, 1])", optional=True),
    Key("material.diffuse", "rgb", (0.6, 0.6, 0.6), "diffuse reflectance kd (RGB in [0, 1])", optional=True),
    Key("material.specular", "rgb", (0.5, 0.5, 0.5), "specular reflectance ks (RGB in [0, 1])", optional=True),
    Key("material.shininess", "float", 32.0, "Phong exponent a in (R·V)^a (Blinn-Phong's too unless blinn_shininess "
        "is given)", lo=RANGES["shininess"][0], hi=RANGES["shininess"][1], optional=True),
    Key("material.blinn_shininess", "float", None, "Blinn-Phong exponent b in (H·N)^b (the lab's b; absent: equal "
        "to shininess; b = 4 x shininess gives Phong's highlight width in the plane of the light)",
        lo=RANGES["blinn_shininess"][0], hi=RANGES["blinn_shininess"][1], optional=True),
    Key("material.roughness", "float", 0.3, "Cook-Torrance microfacet roughness m", lo=RANGES["roughness"][0],
        hi=RANGES["roughness"][1], lo_open=RANGES["roughness"][2], optional=True),
    Key("material.f0", "float", 0.04, "Fresnel reflectance at normal incidence", lo=RANGES["f0"][0],
        hi=RANGES["f0"][1], optional=True),
    Key("material.distribution", "enum", "beckmann", "Cook-Torrance D term", choices=DISTRIBUTIONS),
    Key("material.geometry", "enum", "v_cavity", "Cook-Torrance G term", choices=GEOMETRIES),
    Key("material.fresnel", "enum", "schlick", "Cook-Torrance F term", choices=FRESNELS),
    Key("material.normalization", "enum", "text", "Cook-Torrance normalisation: the lab's formula or physical",
        choices=NORMALIZATIONS),
    Key("render.width", "int", 800, "image width in pixels", lo=1, hi=MAX_SIZE),
    Key("render.height", "int", 600, "image height in pixels", lo=1, hi=MAX_SIZE),
    Key("render.shading", "enum", "phong", "interpolation: per polygon, per vertex or per pixel",
        choices=("flat", "gouraud", "phong")),
    Key("render.side_interpolation", "enum", "generatrix",
        "per-pixel normals on the side: along the generatrices (smooth) or per triangle (shows the diagonal crease)",
        choices=("generatrix", "triangle")),
    Key("render.mode", "enum", "shaded", "what is drawn",
        choices=("shaded", "wireframe", "hidden_line", "shaded_edges")),
    Key("render.background", "rgb", (0.12, 0.12, 0.14), "background colour (RGB in [0, 1])"),
    Key("render.srgb", "bool", False, "encode the output as sRGB (false: values written as computed)"),
    Key("render.tonemap", "enum", "clamp",
        "tone mapping of the lit colour in linear light: per-channel clamp (the lab), Reinhard, ACES filmic",
        choices=("clamp", "reinhard", "aces")),
    Key("render.exposure", "float", 0.0, "exposure in stops: the lit colour is scaled by 2^exposure before tone mapping",
        lo=-16, hi=16),
    Key("render.ssaa", "int", 1, "k x k supersampling", lo=1, hi=8),
    Key("render.cull", "bool", True, "back-face culling (false leaves only the z-buffer)"),
    Key("render.show", "enum", "colour", "what the image shows: the colour, or one term in false colour",
        choices=("colour", "normal", "depth", "n_dot_l", "n_dot_v", "n_dot_h", "D", "F", "G", "S", "diffuse",
                 "specular", "clipped", "polygons")),
    Key("render.show_scale", "enum", "auto", "scale of a scalar term view (auto: log for D and S, else linear)",
        choices=("auto", "linear", "log")),
    Key("render.legend", "bool", False, "burn the term view's legend (colour bar, range, units) into the image"),
]}

# The tables that make the solid: a change in them re-validates and re-tessellates the body.
BODY_SECTIONS = ("body", "tessellation")
SECTIONS: tuple[str, ...] = tuple(dict.fromkeys(k.section for k in SCHEMA.values()))
# Read on every frame (Renderer.frame_for), so listed once rather than filtered each time.
_BODY_NAMES = tuple(name for name, key in SCHEMA.items() if key.section in BODY_SECTIONS)
_MATERIAL_KEYS = tuple((name, key) for name, key in SCHEMA.items()
                       if key.section == "material" and key.leaf != "preset")

LIMITS: tuple[Limit, ...] = (
    Limit(("body.a", "body.b", "body.height"),
          f"the largest of a, b, height <= {_fmt(MAX_PROPORTION)} x the smallest", _proportions),
    Limit(("render.width", "render.height", "render.ssaa"),
          f"width x height x ssaa^2 <= {MAX_SAMPLES} (2^28) samples", _samples),
    Limit(("object.scale", "body.a", "body.b", "body.height"),
          f"scale x the largest of a, b, height <= {_fmt(WORLD_MAX)}", _world_size),
    Limit(("light.ambient", "light.diffuse", "light.specular", "material.ambient", "material.diffuse",
           "material.specular"),
          f"per channel, Ia ka + Id kd + Is ks x {_fmt(S_MAX)} (the largest S) <= {_fmt(COLOUR_MAX)}", _lit_colour),
    Limit(("material.model", "material.user_model", "material.user"),
          "material.model = \"user\" needs a model file that checks, and parameters it defines within its ranges",
          _user.user_model_excess),
)


def _unknown(name: Any) -> SceneError:
    if not isinstance(name, str):
        return SceneError(f"unknown key {_show(name)}: keys are strings such as \"body.a\"")
    section = name.split(".", 1)[0]
    allowed = [k.leaf for k in SCHEMA.values() if k.section == section]
    if not allowed:
        return SceneError(f"unknown key {_show(name)}: allowed tables are " + ", ".join(SECTIONS))
    return SceneError(f"unknown key {_show(name)}: allowed keys in [{section}] are " + ", ".join(allowed))


def _flatten(values: Any) -> dict[str, Any]:
    """Dotted keys from a mapping of dotted keys, of tables, or of both."""
    if not isinstance(values, Mapping):
        raise SceneError(f"scene = {_show(values)}: must be a mapping of keys (\"body.a\") or tables")
    flat: dict[str, Any] = {}
    for name, value in values.items():
        if isinstance(name, str) and name in SECTIONS and isinstance(value, Mapping):
            for leaf, v in value.items():
                flat[f"{name}.{leaf}" if isinstance(leaf, str) else leaf] = v
        else:
            flat[name] = value
    return flat


def _checked(flat: Mapping[Any, Any], check_body: bool) -> dict[str, Any]:
    """Canonical values (every non-optional key present) or SceneError: each key against
    its schema entry, then the LIMITS, then (check_body) the body and its accuracy."""
    values: dict[str, Any] = {}
    flat = _user.merge_dotted(flat)  # material.user.<name> = v into the material.user table
    for name, value in flat.items():
        key = SCHEMA.get(name) if isinstance(name, str) else None
        if key is None:
            raise _unknown(name)
        if value is None:  # None removes an optional key; the others cannot be removed
            if not key.optional:
                raise SceneError(f"{name} cannot be removed (None): it is not optional; "
                                 f"give {key.allowed()}")
            continue
        if key.kind == "params":
            values[name] = _user.validate_user(value)
        elif name == _user.FILE_KEY:
            values[name] = _user.canonical_file(value)
        else:
            values[name] = _validate_key(key, value)
    for name, value in BODY_PRESETS.get(values.get("body.preset", "none"), {}).items():
        values.setdefault(name, value)
    for name, key in SCHEMA.items():
        if not key.optional:
            values.setdefault(name, key.default)
    if "tessellation.tolerance" not in values and "tessellation.segments" not in values:
        values["tessellation.tolerance"] = SCHEMA["tessellation.tolerance"].default
    for limit in LIMITS:
        why = limit.excess(values)
        if why:
            raise SceneError(why)
    if check_body:
        _check_body(values)
    return values


# The bodies (with their tolerance) that passed _check_body, most recent last: checking one
# builds it and its certificate's integrals (5-10 ms for the default cone, 0.65 s for the
# torus hull), and the same body comes back again and again: every Scene.default(), a
# scene file loaded twice, the viewer's way back to a body it showed. A mesh file's body
# is always checked (its file may have changed). What fails is checked again each time.
_CHECKED_BODIES: dict[tuple, None] = {}
_CHECKED_KEPT = 64
_CHECKED_LOCK = threading.Lock()


def _check_body(values: Mapping[str, Any]) -> None:
    from .solid import body_key, body_of  # geometry never imports scene

    tol = values.get("tessellation.tolerance")
    key = body_key(values)
    key = None if key is None else (key, tol)
    with _CHECKED_LOCK:
        if key in _CHECKED_BODIES:
            _CHECKED_BODIES[key] = _CHECKED_BODIES.pop(key)  # the most recent last
            return
    body = body_of(values)
    if values.get("body.kind") == "mesh":
        return
    if tol is not None:
        body.check_tolerance(tol)
    if key is not None:
        with _CHECKED_LOCK:
            _CHECKED_BODIES[key] = None
            while len(_CHECKED_BODIES) > _CHECKED_KEPT:
                del _CHECKED_BODIES[next(iter(_CHECKED_BODIES))]


class _Section:
    """Read-only attribute view of one table: ``scene.body.a``."""

    def __init__(self, scene: "Scene", name: str):
        self._scene, self._name = scene, name

    def __getattr__(self, leaf: str) -> Any:
        try:
            return self._scene[f"{self._name}.{leaf}"]
        except KeyError:
            raise AttributeError(leaf) from None


# Tables a scene file may hold that are not part of the scene: [report], the report's title
# page (student, group, ...), read from the file by report/titlepage.py.
FOREIGN_TABLES = ("report",)


def foreign_tables_text(path: str | os.PathLike | None) -> str:
    """The FOREIGN_TABLES of the scene file at ``path`` as TOML ("" if none, no file, or
    the file no longer reads): what a viewer's Save appends to the scene it writes, so
    that saving a scene never drops the report's title page from the student's file."""
    if path is None:
        return ""
    try:
        tables = read_scene_file(path)
    except SceneError:
        return ""
    kept = {name: tables[name] for name in FOREIGN_TABLES if isinstance(tables.get(name), Mapping)}
    if not kept:
        return ""
    import tomlkit

    return "\n" + tomlkit.dumps(kept)


@dataclass(frozen=True)
class Scene:
    """A validated scene: ``values`` holds every key, except optional keys not given
    (the unused accuracy key, material keys left to the preset)."""

    values: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        # The public constructor validates like every other way in: Scene({"body.a": 2.0})
        # or Scene({"body": {"a": 2.0}}) is checked exactly as a file would be.
        flat = _flatten(self.values)
        if "tessellation.tolerance" in flat and "tessellation.segments" in flat:
            raise SceneError("tessellation: give either tolerance or segments, not both")
        object.__setattr__(self, "values", MappingProxyType(_checked(flat, check_body=True)))

    @classmethod
    def _trusted(cls, values: dict[str, Any]) -> "Scene":
        """A scene from values that ``_checked`` returned (no second validation)."""
        scene = object.__new__(cls)
        object.__setattr__(scene, "values", MappingProxyType(values))
        return scene

    # ---- construction -------------------------------------------------
    @classmethod
    def default(cls) -> "Scene":
        return cls.from_dict({})

    @classmethod
    def from_dict(cls, tables: Mapping[str, Any]) -> "Scene":
        """From nested tables as tomllib gives them; every value validated."""
        if not isinstance(tables, Mapping):
            raise SceneError("scene must be a table of tables")
        flat: dict[str, Any] = {}
        for section, table in tables.items():
            if section in FOREIGN_TABLES:  # not the scene: its reader checks it
                continue
            if section not in SECTIONS:
                raise SceneError(f"unknown table [{quote(str(section), marks='')}]: allowed tables are "
                                 + ", ".join(f"[{s}]" for s in SECTIONS))
            if not isinstance(table, Mapping):
                raise SceneError(f"{section} = {_show(table)}: must be a table [{section}]")
            for leaf, value in table.items():
                flat[f"{section}.{leaf}"] = value
        if "tessellation.tolerance" in flat and "tessellation.segments" in flat:
            raise SceneError("tessellation: give either tolerance or segments, not both")
        return cls._trusted(_checked(flat, check_body=True))

    @classmethod
    def load(cls, path: str | os.PathLike) -> "Scene":
        """From a TOML file; anything wrong with the file is a SceneError naming it."""
        tables = read_scene_file(path)  # the model file is named from the scene file's folder
        return cls.from_dict(_user.resolve_in_tables(tables, os.path.dirname(os.path.abspath(os.fsdecode(path)))))

    # ---- access ---------------------------------------------------------
    def __getitem__(self, name: str) -> Any:
        key = SCHEMA[name]
        if name in self.values:
            return self.values[name]
        return None if key.optional else key.default

    def __getattr__(self, section: str) -> _Section:
        if section in SECTIONS:
            return _Section(self, section)
        raise AttributeError(section)

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """Nested tables of every non-absent key, defaults filled in (tuples as lists)."""
        out: dict[str, dict[str, Any]] = {s: {} for s in SECTIONS}
        for name, key in SCHEMA.items():
            v = self[name]
            if v is not None:
                out[key.section][key.leaf] = dict(v) if key.kind == "params" else _plain(v)
        return out

    def body_key(self) -> tuple:
        """The values that make the body and its polyhedron: equal keys, the same solid."""
        return tuple(self[name] for name in _BODY_NAMES)

    def material(self) -> Material:
        """The typed Material: the preset resolved, explicit keys on top (blinn_shininess,
        when not given, equal to the resolved shininess)."""
        preset = PRESETS.get(self["material.preset"], {})
        out: dict[str, Any] = {"preset": self["material.preset"]}
        for name, key in _MATERIAL_KEYS:
            if key.kind == "params" or name == _user.FILE_KEY:
                continue
            v = self[name]
            if v is None:
                v = preset.get(key.leaf, key.default)
            out[key.leaf] = tuple(v) if isinstance(v, (list, tuple)) else v
        out["user_model"] = self[_user.FILE_KEY] or ""
        out["user"] = _user.user_pairs(self.values)
        return Material.of(out)

    # ---- changes -------------------------------------------------------------
    def updated(self, changes: Mapping[str, Any]) -> "Scene":
        """A changed copy, validated exactly like a file.

        Setting one of tessellation.tolerance / segments replaces the other;
        setting material.preset drops explicit overrides not set in the same call;
        a value of None removes an optional key.
        """
        if not isinstance(changes, Mapping):
            raise SceneError(f"changes = {_show(changes)}: must be a mapping of keys to values")
        flat = dict(self.values)
        if "tessellation.tolerance" in changes:
            flat.pop("tessellation.segments", None)
        if "tessellation.segments" in changes:
            flat.pop("tessellation.tolerance", None)
        if "body.preset" in changes:  # the preset's body, with only the body keys given beside it
            for name in list(flat):
                if isinstance(name, str) and name.startswith("body.") and name not in changes:
                    flat.pop(name)
        if "material.preset" in changes:
            for leaf in PRESET_KEYS:
                flat.pop(f"material.{leaf}", None)
        _user.drop_other_files_values(flat, changes)  # a model file's parameters are that file's
        if "tessellation.tolerance" in changes and "tessellation.segments" in changes \
                and changes["tessellation.tolerance"] is not None and changes["tessellation.segments"] is not None:
            raise SceneError("tessellation: give either tolerance or segments, not both")
        for name, value in changes.items():
            if value is None and isinstance(name, str) and name in SCHEMA and not SCHEMA[name].optional:
                raise SceneError(f"{name} cannot be removed: it is not optional")
            flat[name] = value
        # This scene's body was checked already; a drag that only turns it need not redo that.
        body_changed = any(not isinstance(name, str) or name.split(".", 1)[0] in BODY_SECTIONS
                           for name in changes)
        return self._trusted(_checked(flat, check_body=body_changed))

    def replace(self, **changes: Any) -> "Scene":
        """``updated`` with keywords, the table and the key joined by a double underscore:
        ``scene.replace(material__model="phong", light__position=(1, 2, 3))``."""
        return self.updated({name.replace("__", ".", 1): value for name, value in changes.items()})

    # ---- notebooks: the IPython display protocol and the interactive view (notebook/) ----
    def _repr_png_(self) -> bytes:
        from .notebook.display import scene_png

        return scene_png(self)

    def _repr_html_(self) -> str:
        from .notebook.display import scene_html

        return scene_html(self)

    def show(self, width: int = 640, height: int = 480, **options):
        """The interactive view in a notebook (``shadelab[notebook]``; options: notebook.show's)."""
        from .notebook import show

        return show(self, width, height, **options)

    # ---- output ----------------------------------------------------------
    def to_toml(self) -> str:
        """The whole scene as TOML with a comment per key; loads back unchanged."""
        import tomlkit

        doc = tomlkit.document()
        doc.add(tomlkit.comment("shadelab scene. Every key can be overridden with --set section.key=value."))
        material = self.material()
        for section in SECTIONS:
            table = tomlkit.table()
            for name, key in SCHEMA.items():
                if key.section != section:
                    continue
                v = self[name]
                if v is None:
                    if section == "material":  # the resolved value: the preset's, or shininess for b
                        shown = getattr(material, key.leaf)
                        note = ("equal to shininess" if key.leaf == "blinn_shininess" else "from the preset") \
                            + "; uncomment to override"
                    else:
                        shown = key.default if key.default is not None else 64
                        note = "alternative; uncomment to use instead"
                    table.add(tomlkit.comment(f"{key.leaf} = {_toml_value(shown)}  # {key.doc}; "
                                              f"{key.allowed()} ({note})"))
                    continue
                if key.kind == "params":  # inline, so that the commented keys after it stay in [material]
                    item = tomlkit.inline_table()
                    item.update(dict(v))
                else:
                    item = tomlkit.item(_plain(v))
                item.comment(f"{key.doc}; {key.allowed()}")
                table.add(key.leaf, item)
            for limit in LIMITS:
                if limit.keys[0].split(".", 1)[0] == section:
                    table.add(tomlkit.comment(f"limit: {limit.doc}"))
            doc.add(section, table)
        return tomlkit.dumps(doc)


def _plain(v: Any) -> Any:
    """Tuples (nested too) as lists, as TOML and JSON write them."""
    return [_plain(x) for x in v] if isinstance(v, (tuple, list)) else v


def _toml_value(v: Any) -> str:
    import tomlkit

    return tomlkit.item(_plain(v)).as_string()


def frame_size(scene: "Scene", width: Any = None, height: Any = None) -> tuple[int, int]:
    """(width, height) of a frame of ``scene`` drawn at the size given (the scene's where
    None), checked as the scene's keys are: the library's Renderer.render(scene, width=2**31)
    is refused like ``--set render.width=2147483648``, never run until killed."""
    if width is None and height is None:  # the scene's own, checked (samples too) when it was made
        return scene["render.width"], scene["render.height"]
    values = {"render.width": scene["render.width"] if width is None else width,
              "render.height": scene["render.height"] if height is None else height,
              "render.ssaa": scene["render.ssaa"]}
    checked = {name: _validate_key(SCHEMA[name], v) for name, v in values.items()}
    why = _samples(checked)
    if why:
        raise SceneError(why)
    return checked["render.width"], checked["render.height"]


def check_tile(tile: Any, width: int, height: int) -> tuple[int, int, int, int]:
    """``tile = (x0, y0, x1, y1)`` as integers with 0 <= x0 < x1 <= width and 0 <= y0 < y1 <= height."""
    import numbers

    ok = isinstance(tile, (list, tuple)) and len(tile) == 4 and all(
        isinstance(v, numbers.Integral) and not isinstance(v, bool) for v in tile)
    if ok:
        x0, y0, x1, y1 = (int(v) for v in tile)
        ok = 0 <= x0 < x1 <= width and 0 <= y0 < y1 <= height
    if not ok:
        raise SceneError(f"tile = {_show(tile)}: must be (x0, y0, x1, y1), integers with 0 <= x0 < x1 <= {width} "
                         f"and 0 <= y0 < y1 <= {height} (at least one pixel)")
    return x0, y0, x1, y1


# Keys that exclude each other: setting one drops the others (a later --set wins).
EXCLUSIVE = (("tessellation.tolerance", "tessellation.segments"),)


def apply_assignments(scene: Scene, assignments: Iterable[str]) -> Scene:
    """``--set`` assignments in order: a later one replaces an earlier one of the same key
    or of a key it excludes (``tolerance`` then ``segments``: segments), as the viewer's
    "by" choice does."""
    changes: dict[str, Any] = {}
    for text in assignments:
        name, value = parse_assignment(text)
        for group in EXCLUSIVE:
            if name in group:
                for other in group:
                    changes.pop(other, None)
        changes.pop(name, None)  # re-inserted last, so the order of changes is the order given
        changes[name] = value
    return scene.updated(changes) if changes else scene
