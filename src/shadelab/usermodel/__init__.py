"""A lighting model written by the student in a Python file (issue #34).

``load_user_model(path)`` reads the file, checks it (model_file.py: without running it)
and, unless ``compile=False``, compiles its functions with numba into the row kernels
the pipeline calls (compiled.py), checking their values over a grid of directions.
``UserShader`` (shader.py) is the Shader of a Material whose model is "user".
docs/user-models.md describes the file's form for users. Importing this package does
not import numba (the scene checks a file's parameters without compiling it).
"""
from __future__ import annotations

import os
import pathlib

from .model_file import Parameter, UserModel, UserModelError, read_model_file

__all__ = ["UserModelError", "Parameter", "UserModel", "load_user_model", "resolve_model_path"]


def resolve_model_path(path, folder=None) -> pathlib.Path:
    """``path`` as an absolute path: a relative one is taken from ``folder`` (the scene
    file's folder), else from the current directory."""
    p = pathlib.Path(os.fsdecode(path)).expanduser()
    if not p.is_absolute():
        p = pathlib.Path(folder if folder is not None else os.getcwd()) / p
    return pathlib.Path(os.path.abspath(p))


def load_user_model(path, *, compile: bool = True) -> UserModel:
    """The model file at ``path``, checked; with ``compile`` (the default) its functions are
    compiled with numba and checked over a grid of directions at the default parameters
    (kernels kept per file digest: an unchanged file is not compiled again). Raises
    UserModelError ("<file>:<line>: <reason>")."""
    source = read_model_file(path)
    if compile:
        from .compiled import compiled_model

        compiled_model(source)
    return source.model
