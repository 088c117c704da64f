"""The scene's user-model keys (scene.py calls these; no numba here):

- ``material.user_model``: the model file (kept as an absolute path: Scene.load resolves
  a relative one from the scene file's folder, ``--set`` and ``Scene.updated`` from the
  current directory);
- ``material.user``: its parameters, a table ``[material.user]`` (or ``--set
  material.user.<name>=<number>``), kept as (name, value) pairs sorted by name; a name the
  file does not define, or a value outside the file's [lo, hi], is refused (when
  material.model = "user", the one time the file is read).
"""
from __future__ import annotations

import functools
import os
from collections.abc import Mapping
from typing import Any

from ..errors import SceneError, quote
from ..values import finite_number, show
from . import resolve_model_path
from .model_file import UserModelError, read_model_file

__all__ = ["USER_KEY", "FILE_KEY", "PREFIX", "merge_dotted", "validate_user", "user_model_excess", "user_pairs",
           "user_model_stamp",
           "resolve_in_tables", "canonical_file", "drop_other_files_values"]

USER_KEY = "material.user"
FILE_KEY = "material.user_model"
PREFIX = USER_KEY + "."


def _pairs(value: Any) -> dict:
    if value is None:
        return {}
    if isinstance(value, Mapping):
        return dict(value)
    if isinstance(value, (list, tuple)) and all(isinstance(p, (list, tuple)) and len(p) == 2 for p in value):
        return {k: v for k, v in value}
    raise SceneError(f"{USER_KEY} = {show(value)}: must be a table of parameter values, name = number")


def merge_dotted(flat: Mapping[Any, Any]) -> dict:
    """``flat`` with every ``material.user.<name>`` key merged into ``material.user`` (a
    value of None removes that parameter)."""
    dotted = [n for n in flat if isinstance(n, str) and n.startswith(PREFIX)]
    if not dotted:
        return dict(flat)
    out = {n: v for n, v in flat.items() if n not in dotted}
    merged = _pairs(out.get(USER_KEY))
    for name in dotted:
        leaf, value = name[len(PREFIX):], flat[name]
        if value is None:
            merged.pop(leaf, None)
        else:
            merged[leaf] = value
    out[USER_KEY] = merged or None
    return out


def validate_user(value: Any) -> tuple[tuple[str, float], ...]:
    """``material.user`` as sorted (name, float) pairs: names are Python identifiers,
    values finite numbers (their ranges are the file's: ``user_model_excess``)."""
    out = {}
    for name, v in _pairs(value).items():
        if not isinstance(name, str) or not name.isidentifier():
            raise SceneError(f"{PREFIX}{show(name)}: a parameter's name is a Python name, as the model file's "
                             "PARAMETERS spells it")
        x = finite_number(v)
        if x is None:
            raise SceneError(f"{PREFIX}{name} = {show(v)}: must be a finite number")
        out[name] = x
    return tuple(sorted(out.items()))


def canonical_file(value: Any) -> str:
    """``material.user_model`` as an absolute path (relative: from the current directory)."""
    if not isinstance(value, str) or not value or "\0" in value:
        raise SceneError(f"{FILE_KEY} = {show(value)}: must be a file name (a non-empty string)")
    return _canonical(value, os.getcwd(), os.environ.get("HOME"))


@functools.lru_cache(maxsize=256)
def _canonical(value: str, cwd: str, home) -> str:
    """canonical_file's answer, kept: every Scene.updated checks the key again (a drag's
    every frame), and pathlib costs tens of microseconds a call."""
    return str(resolve_model_path(value, cwd))


def resolve_in_tables(tables: Any, folder) -> Any:
    """Scene file tables with a relative ``[material] user_model`` taken from ``folder``."""
    material = tables.get("material") if isinstance(tables, Mapping) else None
    value = material.get("user_model") if isinstance(material, Mapping) else None
    if isinstance(value, str) and value and "\0" not in value and not os.path.isabs(os.path.expanduser(value)):
        tables = dict(tables)
        tables["material"] = dict(material, user_model=str(resolve_model_path(value, folder)))
    return tables


def _shown_file(path: str) -> str:
    return os.path.basename(path) or path


def user_model_excess(values: Mapping[str, Any]) -> str | None:
    """What is wrong with the user-model keys, or None: model "user" needs the file, the
    file must read and check (model_file.py), each given parameter must be the file's
    and within its range."""
    path, given = values.get(FILE_KEY), dict(values.get(USER_KEY) or ())
    if values.get("material.model") != "user":
        return None
    if not path:
        return f'material.model = "user": give the model file, {FILE_KEY} = "my_model.py"'
    try:
        model = read_model_file(path).model
    except UserModelError as e:
        return str(e)
    for name, v in given.items():
        parameter = model.parameter(name)
        if parameter is None:
            defined = ", ".join(p.name for p in model.parameters) or "no parameters"
            return f"{PREFIX}{name}: not a parameter of {quote(_shown_file(path))} (it defines {defined})"
        if not parameter.lo <= v <= parameter.hi:
            return f"{PREFIX}{name} = {v!r}: {parameter.allowed()} ({_shown_file(path)})"
    return None


def drop_other_files_values(flat: dict, changes: Mapping[Any, Any]) -> None:
    """Setting material.user_model to another file drops the parameter values set for the
    old one (they are that file's), unless the same change gives values too."""
    if FILE_KEY not in changes or changes[FILE_KEY] == flat.get(FILE_KEY):
        return
    try:
        same = flat.get(FILE_KEY) is not None and canonical_file(changes[FILE_KEY]) == flat.get(FILE_KEY)
    except SceneError:
        same = False  # refused later, naming the value
    gives = any(isinstance(n, str) and (n == USER_KEY or n.startswith(PREFIX)) for n in changes)
    if not same and not gives:
        flat.pop(USER_KEY, None)


def user_pairs(values: Mapping[str, Any]) -> tuple[tuple[str, float], ...]:
    """Every parameter of the scene's user model, the given values over the file's
    defaults (model "user"); otherwise the given values alone."""
    given = dict(values.get(USER_KEY) or ())
    path = values.get(FILE_KEY)
    if values.get("material.model") != "user" or not path:
        return tuple(sorted(given.items()))
    return tuple(sorted((read_model_file(path).model.defaults() | given).items()))


def user_model_stamp(values: Mapping[str, Any]) -> str | None:
    """What a scene's Material takes from its model file (the defaults of its parameters),
    as a key: the sha256 of the file's text (read_model_file keeps it while the file is
    unchanged on disk: one stat); None without a file. A file that does not read raises,
    as Scene.material() would."""
    path = values.get(FILE_KEY)
    return read_model_file(path).model.digest if path else None
