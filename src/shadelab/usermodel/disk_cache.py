"""A model file's compiled kernels kept on disk, so that a second process loads them
instead of compiling them again (1-3 CPU-s a process without it).

Every function compiled for a model file (its own S, D, F, G in float64 and float32, the
generated row kernels, their C entry points) lives in a module named
``shadelab_user_model_<digest>_<part>`` (compiled.py names the namespaces so). A numba
cache locator in front of numba's own (``install``) takes exactly those functions and
keeps them in one folder per model under numba's cache folder:

    <NUMBA_CACHE_DIR, else the user's cache folder>/numba/shadelab-user-models/<key>/

(``SHADELAB_MODEL_CACHE_DIR`` replaces the whole path, for tests). The key, and numba's
source stamp of every function there, is the sha256 of the file's text together with the
code that turns a file into kernels: shadelab's kernel stamp (jit/kernel_cache.py, every
kernel module numba inlines into them) and this package's own files (the generated
kernels' template, the float32 rewriting, fast.py's functions), numba's and Python's
versions. An edited file has another digest, so another key: it is compiled. Nothing
else is ever read from there: a stale folder is simply never used again. One folder is no
file's: the plots' one quadrature for every model file (analysis.py, keyed by its
``_THROUGH`` in place of a file's digest), which depends on that code alone.
"""
from __future__ import annotations

import functools
import hashlib
import os
import sys
import threading
from pathlib import Path

from ..jit.kernel_cache import _numba

__all__ = ["install", "cache_root", "cache_key", "register", "MODULE_PREFIX", "ENV"]

MODULE_PREFIX = "shadelab_user_model_"
ENV = "SHADELAB_MODEL_CACHE_DIR"
_HERE = Path(__file__).resolve().parent
_KEYS: dict[str, str] = {}  # module name -> cache key
MAX_MODELS = 200  # key folders kept; beyond, the least recently used go (about 0.5 MB each)
_LOCK = threading.Lock()


def cache_root() -> Path:
    """The folder holding one folder per model file's key."""
    if os.environ.get(ENV):
        return Path(os.environ[ENV])
    from numba.core import config

    if config.CACHE_DIR:
        return Path(config.CACHE_DIR) / "shadelab-user-models"
    from numba.misc.appdirs import AppDirs

    return Path(AppDirs(appname="numba", appauthor=False).user_cache_dir) / "shadelab-user-models"


@functools.lru_cache(maxsize=None)
def code_stamp() -> str:
    """sha256 over what turns a model file into kernels (see the module)."""
    import numba

    from ..jit.kernel_cache import sources_stamp

    digest = hashlib.sha256()
    digest.update(f"{sources_stamp()}\0{numba.__version__}\0{sys.version}\0".encode())
    for path in sorted(_HERE.glob("*.py")):
        digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


def cache_key(file_digest: str) -> str:
    return hashlib.sha256(f"{file_digest}\0{code_stamp()}".encode()).hexdigest()[:40]


def register(module: str, file_digest: str) -> None:
    """Functions of module ``module`` (a model file's namespace) are cached under the key of
    ``file_digest``."""
    key = cache_key(file_digest)
    with _LOCK:
        _KEYS[module] = key
    folder = cache_root() / key
    if folder.exists():
        try:
            os.utime(folder)  # used: the last to go
        except OSError:
            pass
    else:
        _prune(cache_root())


def _prune(root: Path) -> None:
    """Remove the least recently used key folders beyond MAX_MODELS (best effort: another
    process may be pruning or loading at once; a folder it loses is compiled again)."""
    import shutil

    try:
        folders = [p for p in root.iterdir() if p.is_dir()]
    except OSError:
        return
    if len(folders) < MAX_MODELS:
        return
    folders.sort(key=lambda p: p.stat().st_mtime if p.exists() else 0.0)
    for p in folders[:len(folders) - MAX_MODELS + 1]:
        shutil.rmtree(p, ignore_errors=True)


class ModelFileLocator(_numba("CacheLocator")):
    """numba's cache locator for a model file's functions (by their module's name)."""

    def __init__(self, py_func, py_file, key: str, module: str):
        self._py_file = py_file  # numba's warnings name it
        self._key = key
        self._module = module

    def get_cache_path(self):
        return str(cache_root() / self._key)

    def get_source_stamp(self):
        return self._key

    def get_disambiguator(self):
        return self._module[len(MODULE_PREFIX):]

    @classmethod
    def from_function(cls, py_func, py_file):
        module = getattr(py_func, "__module__", None) or ""
        if not module.startswith(MODULE_PREFIX):
            return None
        with _LOCK:
            key = _KEYS.get(module)
        return None if key is None else cls(py_func, py_file, key, module)


def install() -> None:
    """The locator first among numba's (idempotent)."""
    classes = _numba("CacheImpl")._locator_classes
    if ModelFileLocator not in classes:
        classes.insert(0, ModelFileLocator)
