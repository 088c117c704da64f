"""shadelab: see how a lit, tessellated solid comes to look the way it does.

Importing shadelab imports neither numba nor the pipeline: a command that needs neither
(``shadelab --help``, ``scene``, ``info``, an error in ``--set``) starts in a fraction of
a second. The public names below are imported when first used. numba's cache locators
(jit/kernel_cache.py) and the wrapper choice (jit/wrappers.py) must be installed before
any kernel is defined, and every kernel's module imports numba first: so they are
installed the moment numba has been imported (at once when it already was), whoever
imports it.
"""
import importlib
import importlib.util
import sys


def _install_kernel_cache() -> None:
    from .jit import kernel_cache, wrappers

    kernel_cache.install()
    wrappers.install()  # no C-callback wrapper for the kernels (jit/wrappers.py)


class _InstallAfterNumba:
    """A meta-path finder that lets the import of numba proceed as ever and runs
    ``_install_kernel_cache`` when numba's own ``__init__`` has run (then leaves)."""

    def find_spec(self, name, path=None, target=None):
        if name != "numba":
            return None
        if self in sys.meta_path:
            sys.meta_path.remove(self)
        spec = importlib.util.find_spec("numba")
        if spec is None or spec.loader is None or not hasattr(spec.loader, "exec_module"):
            return spec
        run_numba = spec.loader.exec_module

        def exec_module(module):  # this spec's own loader only
            run_numba(module)
            _install_kernel_cache()

        spec.loader.exec_module = exec_module
        return spec


if "numba" in sys.modules:
    _install_kernel_cache()
elif not any(isinstance(f, _InstallAfterNumba) for f in sys.meta_path):
    sys.meta_path.insert(0, _InstallAfterNumba())

# The public names, each from its module when first asked for.
_PUBLIC = {"SceneError": ".errors", "Scene": ".scene", "Renderer": ".pipeline",
           "TruncatedEllipticCone": ".geometry", "Mesh": ".geometry", "export_mesh": ".geometry",
           "MAX_SEGMENTS": ".geometry"}


def __getattr__(name: str):
    if name in _PUBLIC:
        value = getattr(importlib.import_module(_PUBLIC[name], __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def show(scene, width: int = 640, height: int = 480, **options):
    """The interactive view of ``scene`` in a notebook (``shadelab[notebook]``)."""
    from .notebook import show as _show

    return _show(scene, width, height, **options)


__all__ = ["SceneError", "Scene", "Renderer", "TruncatedEllipticCone", "Mesh", "export_mesh", "MAX_SEGMENTS", "show"]
__version__ = "0.1.0"
