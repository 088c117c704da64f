"""shadelab in a notebook (``pip install shadelab[notebook]``).

- A scene shows itself: ``Scene`` as the last expression of a cell shows its frame and a
  table (body, certificate, model): ``display.py``, through ``Scene._repr_png_`` and
  ``Scene._repr_html_``.
- ``show(scene)`` / ``scene.show()``: the interactive view (``view.py``; needs
  ipywidgets and jupyter_rfb, imported only then).
- ``render``, ``buffers``, ``probe``: numpy arrays and the probe record of a scene
  (``arrays.py``).
"""
from __future__ import annotations

from .arrays import buffers, probe, render

__all__ = ["show", "render", "buffers", "probe"]


def show(scene, width: int = 640, height: int = 480, threads: int | None = 1):
    """The interactive view of ``scene`` at width x height (an ipywidgets box); threads:
    the numba threads its frames use (1 by default: a notebook's server is often busy
    with other work, where more threads were far slower; None: numba's default, every core)."""
    from .view import show as _show

    return _show(scene, width, height, threads)
