"""Exported notebooks keep the view's last frame.

A view's output carries its last frame as a PNG (``text/html``, ``image/png``) beside the
live widget (``application/vnd.jupyter.widget-view+json``), and the view refreshes that
output whenever its frame settles (a drag ends, a control changes). nbconvert's HTML
exporter prefers the widget, which is blank without a kernel; ``LastFrames`` drops the
widget from the outputs that hold a shadelab snapshot (as jupyter_rfb's
``remove_rfb_models_from_nb`` does for nbsphinx), so the page shows the image:

    jupyter nbconvert --to html --Exporter.preprocessors=shadelab.notebook.export.LastFrames lab.ipynb

Scenes need nothing of this: their output is an image and a table, no widget.
"""
from __future__ import annotations

from nbconvert.preprocessors import Preprocessor

from .display import SNAPSHOT_CLASS

__all__ = ["LastFrames", "WIDGET_VIEW", "drop_live_views"]

WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"


def _has_snapshot(data: dict) -> bool:
    html = data.get("text/html", "")
    return SNAPSHOT_CLASS in ("".join(html) if isinstance(html, list) else html)


def drop_live_views(outputs) -> int:
    """Remove the widget view from each output that also holds a shadelab snapshot;
    returns how many were removed."""
    removed = 0
    for output in outputs:
        data = output.get("data", {})
        if WIDGET_VIEW in data and _has_snapshot(data):
            del data[WIDGET_VIEW]
            removed += 1
    return removed


class LastFrames(Preprocessor):
    """nbconvert preprocessor: shadelab views exported as their last frame."""

    def preprocess_cell(self, cell, resources, index):
        drop_live_views(cell.get("outputs", []))
        return cell, resources
