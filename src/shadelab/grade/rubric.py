"""The rubric: a TOML file of tests, validated like a scene (one SceneError naming the
key, the value and what is allowed).

    [grade]                                  # optional
    title = "Lab 3"

    [[test]]
    name = "Blinn-Phong, per pixel"          # required, unique
    scene = "scenes/blinn.toml"              # a scene file (relative to the rubric) or an inline table
    submission = "blinn.png"                 # relative to SUBMISSION_DIR; .png (image) or .obj/.ply/.stl (mesh)
    metric = "flip"                          # image tests: flip | ciede2000 | share_beyond | rms
    threshold = 0.05                         # the largest value that passes, inside the body
    outside_threshold = 0.05                 # outside the body (default: threshold)
    level = 4                                # share_beyond only: a pixel counts beyond this many levels
    points = 2                               # > 0
    visibility = "visible"                   # visible | hidden | after_due_date | after_published

    [[test]]
    name = "Your Blinn-Phong, as a model file"
    scene = "scenes/blinn.toml"              # the reference: the scene under its built-in model
    submission = "blinn_phong_model.py"      # .py: a model test (the student's file drawn in its place)
    user = { b = 64.0 }                      # model tests: the file's parameters (material.user.*)
    s_rtol = 0.001                           # model tests: S within this of the reference's, x its peak
    points = 2

    [[test]]
    name = "The polyhedron"
    scene = { body = { a = 1.0 }, tessellation = { tolerance = 0.002 } }
    submission = "cone.obj"
    tolerance = 0.002                        # mesh tests: two-sided distance allowed (default: the scene's)
    volume_rtol = 0.01                       # optional: |V - V_true| / V_true allowed
    points = 3
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from ..errors import SceneError, quote
from ..scene import Scene
from ..scene_io import read_scene_file

__all__ = ["Rubric", "TestSpec", "load_rubric", "rubric_from_dict", "METRICS", "VISIBILITIES", "IMAGE_EXTENSIONS",
           "MESH_EXTENSIONS"]

METRICS = {  # name -> (what it measures, its default threshold)
    "flip": ("mean LDR-FLIP error in [0, 1]", 0.05),
    "ciede2000": ("mean CIEDE2000 colour difference", 2.0),
    "share_beyond": ("share of pixels differing by more than `level` levels in some channel, in [0, 1]", 0.01),
    "rms": ("root mean square difference in levels over the pixels and channels", 4.0),
}
DEFAULT_LEVEL = 4  # Blender's render tests: 0.016 of full scale, 4 of 255 levels
VISIBILITIES = ("visible", "hidden", "after_due_date", "after_published")
IMAGE_EXTENSIONS = (".png",)
MESH_EXTENSIONS = (".obj", ".ply", ".stl")
MODEL_EXTENSIONS = (".py",)
_TEST_KEYS = {"name", "scene", "submission", "metric", "threshold", "outside_threshold", "level", "points",
              "visibility", "tolerance", "volume_rtol", "user", "s_rtol"}
_IMAGE_ONLY = ("metric", "threshold", "outside_threshold", "level")
_MESH_ONLY = ("tolerance", "volume_rtol")
_MODEL_ONLY = ("user", "s_rtol")
# A model test draws the student's file with shadelab's own pipeline, beside the built-in
# model it stands in for: the same pixels, so the same image within a level is asked
# (the "renders within one level"), and S within a thousandth of its peak.
MODEL_METRIC, MODEL_LEVEL, MODEL_THRESHOLD, MODEL_S_RTOL = "share_beyond", 1, 0.0, 1e-3
MAX_TESTS = 1000


@dataclass(frozen=True)
class TestSpec:
    """One test of the rubric, validated. ``kind`` is "image" or "mesh" (by the
    submission's extension); image tests use metric .. level, mesh tests tolerance and
    volume_rtol."""

    __test__ = False  # not a pytest class, whatever its name

    name: str
    scene: Scene
    submission: str
    kind: str
    points: float
    visibility: str
    metric: str = "flip"
    threshold: float = 0.0
    outside_threshold: float = 0.0
    level: int = DEFAULT_LEVEL
    tolerance: float = 0.0
    volume_rtol: float | None = None
    user: tuple[tuple[str, float], ...] = ()  # model tests: material.user.* for the student's file
    s_rtol: float = MODEL_S_RTOL


@dataclass(frozen=True)
class Rubric:
    title: str
    tests: tuple[TestSpec, ...]

    @property
    def max_score(self) -> float:
        return float(sum(t.points for t in self.tests))


def load_rubric(path: str | os.PathLike) -> Rubric:
    """The rubric at ``path``; scene files named in it are relative to its folder."""
    try:
        tables = read_scene_file(path)
    except SceneError as e:
        raise SceneError(str(e).replace("scene file", "rubric file", 1)) from None
    return rubric_from_dict(tables, Path(path).parent)


def _where(i: int, name: str | None = None) -> str:
    return f"test[{i}]" + (f" ({quote(name)})" if name else "")


def _number(where: str, key: str, value: Any, lo: float, hi: float = math.inf, lo_open: bool = False) -> float:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    ok = ok and (value > lo if lo_open else value >= lo) and value <= hi
    if not ok:
        bound = f"{'>' if lo_open else '>='} {lo:g}" + (f" and <= {hi:g}" if math.isfinite(hi) else "")
        raise SceneError(f"{where}.{key} = {quote(repr(value), marks='')}: must be a finite number {bound}")
    return float(value)


def _scene_of(where: str, value: Any, base: Path) -> Scene:
    if isinstance(value, str):
        path = base / value
        try:
            return Scene.load(path)
        except SceneError as e:
            raise SceneError(f"{where}.scene: {e}") from None
    if isinstance(value, Mapping):
        try:
            return Scene.from_dict(value)
        except SceneError as e:
            raise SceneError(f"{where}.scene: {e}") from None
    raise SceneError(f"{where}.scene = {quote(repr(value), marks='')}: must be a scene file's path (a string) "
                     "or an inline table of scene tables")


def _test_of(i: int, table: Any, base: Path) -> TestSpec:
    if not isinstance(table, Mapping):
        raise SceneError(f"{_where(i)} = {quote(repr(table), marks='')}: must be a table [[test]]")
    name = table.get("name")
    if not isinstance(name, str) or not name.strip():
        raise SceneError(f"{_where(i)}.name = {quote(repr(name), marks='')}: must be a non-empty string")
    where = _where(i, name)
    unknown = sorted(set(map(str, table)) - _TEST_KEYS)
    if unknown:
        raise SceneError(f"{where}: unknown key {quote(unknown[0])}; allowed keys are " + ", ".join(sorted(_TEST_KEYS)))
    for key in ("scene", "submission", "points"):
        if key not in table:
            raise SceneError(f"{where}: {key} is missing")
    submission = table["submission"]
    if not isinstance(submission, str) or not submission or Path(submission).is_absolute() \
            or ".." in Path(submission).parts:
        raise SceneError(f"{where}.submission = {quote(repr(submission), marks='')}: must be a file name relative "
                         "to the submission folder (no absolute path, no ..)")
    ext = Path(submission).suffix.lower()
    if ext in IMAGE_EXTENSIONS:
        kind = "image"
    elif ext in MESH_EXTENSIONS:
        kind = "mesh"
    elif ext in MODEL_EXTENSIONS:
        kind = "model"
    else:
        raise SceneError(f"{where}.submission = {quote(submission)}: unknown extension {quote(ext)}; allowed are "
                         + ", ".join(IMAGE_EXTENSIONS + MESH_EXTENSIONS + MODEL_EXTENSIONS))
    not_for = {"image": _MESH_ONLY + _MODEL_ONLY, "mesh": _IMAGE_ONLY + _MODEL_ONLY, "model": _MESH_ONLY}[kind]
    wrong = [k for k in not_for if k in table]
    if wrong:
        owner = "mesh" if wrong[0] in _MESH_ONLY else ("model" if wrong[0] in _MODEL_ONLY else "image")
        what = {"image": "an image", "mesh": "a mesh", "model": "a model file"}[kind]
        raise SceneError(f"{where}.{wrong[0]}: is for {owner} tests; this test's submission {quote(submission)} is "
                         f"{what}")
    points = _number(where, "points", table["points"], 0.0, 1e6, lo_open=True)
    visibility = table.get("visibility", "visible")
    if visibility not in VISIBILITIES:
        raise SceneError(f"{where}.visibility = {quote(repr(visibility), marks='')}: must be one of "
                         + ", ".join(f'"{v}"' for v in VISIBILITIES))
    scene = _scene_of(where, table["scene"], base)
    if kind == "mesh":
        tol = table.get("tolerance", scene["tessellation.tolerance"])
        if tol is None:
            raise SceneError(f"{where}: tolerance is missing, and the scene gives tessellation.segments rather "
                             "than a tolerance to take it from")
        tolerance = _number(where, "tolerance", tol, 0.0, lo_open=True)
        rtol = table.get("volume_rtol")
        rtol = None if rtol is None else _number(where, "volume_rtol", rtol, 0.0)
        return TestSpec(name, scene, submission, kind, points, visibility, tolerance=tolerance, volume_rtol=rtol)
    model = kind == "model"
    metric = table.get("metric", MODEL_METRIC if model else "flip")
    if metric not in METRICS:
        raise SceneError(f"{where}.metric = {quote(repr(metric), marks='')}: must be one of "
                         + ", ".join(f'"{m}"' for m in METRICS))
    hi = 1.0 if metric in ("flip", "share_beyond") else (255.0 if metric == "rms" else 1000.0)
    default = MODEL_THRESHOLD if model and metric == MODEL_METRIC else METRICS[metric][1]
    threshold = _number(where, "threshold", table.get("threshold", default), 0.0, hi)
    outside = _number(where, "outside_threshold", table.get("outside_threshold", threshold), 0.0, hi)
    level = table.get("level", MODEL_LEVEL if model else DEFAULT_LEVEL)
    if "level" in table and metric != "share_beyond":
        raise SceneError(f"{where}.level: is for the share_beyond metric only; this test's metric is {quote(metric)}")
    if isinstance(level, bool) or not isinstance(level, int) or not 0 <= level <= 254:
        raise SceneError(f"{where}.level = {quote(repr(level), marks='')}: must be an integer in [0, 254] (levels)")
    if scene["render.mode"] != "shaded" or scene["render.show"] != "colour":
        raise SceneError(f"{where}.scene: render.mode = {quote(scene['render.mode'])}, render.show = "
                         f"{quote(scene['render.show'])}: image tests grade the shaded colour image "
                         '(render.mode = "shaded", render.show = "colour")')
    if not model:
        return TestSpec(name, scene, submission, kind, points, visibility, metric, threshold, outside, level)
    s_rtol = _number(where, "s_rtol", table.get("s_rtol", MODEL_S_RTOL), 0.0, 1.0)
    return TestSpec(name, scene, submission, kind, points, visibility, metric, threshold, outside, level,
                    user=_user_values(where, table.get("user", {})), s_rtol=s_rtol)


def _user_values(where: str, table: Any) -> tuple[tuple[str, float], ...]:
    """The model file's parameters a model test sets: names and finite numbers (whether the
    file defines them, and their ranges, is the file's to say: checked when it is loaded)."""
    if not isinstance(table, Mapping):
        raise SceneError(f"{where}.user = {quote(repr(table), marks='')}: must be a table of the model file's "
                         "parameters, name = number")
    out = []
    for name, value in table.items():
        if not str(name).isidentifier():
            raise SceneError(f"{where}.user.{name}: must be a parameter's name (a Python identifier)")
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise SceneError(f"{where}.user.{name} = {quote(repr(value), marks='')}: must be a finite number")
        out.append((str(name), float(value)))
    return tuple(out)


def rubric_from_dict(tables: Mapping[str, Any], base: Path = Path(".")) -> Rubric:
    """A Rubric from tomllib's tables; ``base``: the folder scene paths are relative to."""
    unknown = sorted(set(map(str, tables)) - {"grade", "test"})
    if unknown:
        raise SceneError(f"unknown table {quote(unknown[0])}: a rubric has [grade] and [[test]] tables")
    head = tables.get("grade", {})
    if not isinstance(head, Mapping) or set(map(str, head)) - {"title"}:
        raise SceneError("[grade]: must be a table with at most the key title")
    title = head.get("title", "shadelab grade")
    if not isinstance(title, str):
        raise SceneError(f"grade.title = {quote(repr(title), marks='')}: must be a string")
    tests = tables.get("test")
    if not isinstance(tests, list) or not tests:
        raise SceneError("test: the rubric has no tests; give at least one [[test]] table")
    if len(tests) > MAX_TESTS:
        raise SceneError(f"test: {len(tests)} tests; at most {MAX_TESTS} are allowed")
    specs = tuple(_test_of(i, t, base) for i, t in enumerate(tests))
    seen = set()
    for i, t in enumerate(specs):
        if t.name in seen:
            raise SceneError(f"{_where(i, t.name)}.name: given twice; every test needs its own name")
        seen.add(t.name)
    return Rubric(title, specs)
