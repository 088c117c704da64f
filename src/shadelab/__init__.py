"""shadelab: see how a lit, tessellated solid comes to look the way it does."""
from .jit import kernel_cache, wrappers

kernel_cache.install()  # before any kernel is defined: numba picks a kernel's locator then
wrappers.install()  # no C-callback wrapper for the kernels (jit/wrappers.py)

# The public names, imported after install (hence not at the top):
from .errors import SceneError  # noqa: E402
from .geometry import MAX_SEGMENTS, Mesh, TruncatedEllipticCone, export_mesh  # noqa: E402
from .pipeline import Renderer  # noqa: E402
from .scene import Scene  # noqa: E402


def show(scene, width: int = 640, height: int = 480, **options):
    """The interactive view of ``scene`` in a notebook (``shadelab[notebook]``)."""
    from .notebook import show as _show

    return _show(scene, width, height, **options)


__all__ = ["SceneError", "Scene", "Renderer", "TruncatedEllipticCone", "Mesh", "export_mesh", "MAX_SEGMENTS", "show"]
__version__ = "0.1.0"
