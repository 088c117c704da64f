"""Drawing the pinned probe over the viewport: a ring at the point and N, L, V, H and R
as labelled arrows, projected with the frame's own matrices."""
from __future__ import annotations

import math

import numpy as np
from PySide6.QtCore import QPointF, Qt
from PySide6.QtGui import QColor, QPen

from ..linalg import window_from_ndc

__all__ = ["draw_probe", "draw_ring", "ARROWS"]

# Buffer or record key -> (label, colour).
ARROWS = {"normal": ("N", "#ffffff"), "L": ("L", "#ffd400"), "V": ("V", "#35d0ff"), "H": ("H", "#ff5cf0"),
          "R": ("R", "#ff8a2a")}
_ARROW_FRACTION = 0.35  # arrow length, as a fraction of the body's radius on screen


def _to_widget(frame, p_world, width, height):
    c = frame.clip_from_world @ np.array([*p_world, 1.0])
    if c[3] <= 1e-9:
        return None
    x, y, _ = window_from_ndc(c[0] / c[3], c[1] / c[3], c[2] / c[3], width, height)
    return QPointF(x, y)


def draw_probe(painter, frame, record: dict, width: int, height: int, hidden: bool) -> None:
    """Ring and arrows of ``record`` (a hit) over a widget of width x height pixels."""
    p = np.asarray(record["position"], float)
    at = _to_widget(frame, p, width, height)
    if at is None:
        return
    painter.setRenderHint(painter.RenderHint.Antialiasing, True)
    scale = float(np.cbrt(abs(np.linalg.det(frame.world_from_model[:3, :3]))))
    length = _ARROW_FRACTION * frame.mesh.radius * scale
    for key, (label, colour) in ARROWS.items():
        tip = _to_widget(frame, p + length * np.asarray(record[key], float), width, height)
        if tip is None:
            continue
        pen = QPen(QColor(colour), 2.0)
        pen.setStyle(Qt.DashLine if hidden else Qt.SolidLine)
        painter.setPen(pen)
        painter.drawLine(at, tip)
        angle = math.atan2(tip.y() - at.y(), tip.x() - at.x())
        for side in (-0.45, 0.45):
            painter.drawLine(tip, QPointF(tip.x() - 9 * math.cos(angle + side), tip.y() - 9 * math.sin(angle + side)))
        # the label just beyond the tip, centred on the arrow's line
        painter.drawText(QPointF(tip.x() + 11 * math.cos(angle) - 4, tip.y() + 11 * math.sin(angle) + 5), label)
    _ring(painter, at)


def draw_ring(painter, frame, p_world, width: int, height: int) -> None:
    """The ring alone, at a world point (the pinned point while its arrows are not current)."""
    at = _to_widget(frame, p_world, width, height)
    if at is not None:
        painter.setRenderHint(painter.RenderHint.Antialiasing, True)
        _ring(painter, at)


def _ring(painter, at) -> None:
    painter.setPen(QPen(QColor("#ff2020"), 2.0))
    painter.setBrush(Qt.NoBrush)
    painter.drawEllipse(at, 5.0, 5.0)
