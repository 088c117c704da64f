"""Pointer events of the notebook view as scene changes, without widgets.

The events are jupyter_rfb's dicts (``{"type": "pointer_down", "x": ..., "y": ...,
"button": 1, "modifiers": ("Shift",)}``, x and y in the view's logical pixels, row 0 at
the top); the geometry is the desktop viewer's own (``viewer/interaction.py``, which is
Qt-free): left-drag turns the body by the arcball, right-drag or Shift+left-drag rolls
it about the view axis, the wheel zooms (x1.1 a notch, within the viewer's limits), and
a press released where it began is a click, which probes that pixel.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..linalg import Quaternion
from ..viewer.interaction import View, arcball, roll, scale_limits, sphere_point, zoomed

__all__ = ["Gestures", "Action", "CLICK_SLOP_PX", "WHEEL_NOTCH_PX", "drag_rotation"]

CLICK_SLOP_PX = 3.0  # a press that moved less than this before its release is a click
WHEEL_NOTCH_PX = 100.0  # browsers report one notch of a mouse wheel as about 100 pixels of deltaY


@dataclass(frozen=True)
class Action:
    """What one event asks of the view: scene changes, a pixel to probe, or nothing."""

    changes: dict = field(default_factory=dict)
    probe: tuple[int, int] | None = None

    @property
    def empty(self) -> bool:
        return not self.changes and self.probe is None


NOTHING = Action()


def drag_rotation(kind: str, start: tuple[float, float], now: tuple[float, float], width: int, height: int,
                  rotation_xyz) -> tuple[float, float, float]:
    """object.rotation after a drag from ``start`` to ``now`` (window pixels) that began at
    ``rotation_xyz``: the gesture's rotation applied in world space (view axes are world
    axes), as the desktop viewer does it."""
    if kind == "rotate":
        q = arcball(sphere_point(*start, width, height), sphere_point(*now, width, height))
    else:
        q = roll(*start, *now, width, height)
    return (q * Quaternion.from_euler_xyz(rotation_xyz)).to_euler_xyz()


class Gestures:
    """Turns a stream of pointer events into Actions; holds only the drag in progress."""

    def __init__(self):
        self._drag = None  # (kind, (x0, y0), rotation at the press, moved)

    def handle(self, event: dict, scene, width: int, height: int, radius_model: float | None = None) -> Action:
        """The Action for ``event`` on a width x height view of ``scene``; radius_model is
        the body's bounding radius at scale 1 (for the wheel's limits), None if unknown."""
        kind = event.get("type", event.get("event_type"))
        x, y = float(event.get("x", 0.0)), float(event.get("y", 0.0))
        if kind == "pointer_down":
            shift = "Shift" in tuple(event.get("modifiers", ()))
            button = event.get("button", 1)
            drag = "roll" if button == 2 or (button == 1 and shift) else "rotate" if button == 1 else None
            self._drag = (drag, (x, y), scene["object.rotation"], False) if drag else None
            return NOTHING
        if kind == "pointer_move" and self._drag is not None:
            drag, start, rotation, moved = self._drag
            moved = moved or math.hypot(x - start[0], y - start[1]) >= CLICK_SLOP_PX
            self._drag = (drag, start, rotation, moved)
            if not moved:
                return NOTHING
            return Action({"object.rotation": drag_rotation(drag, start, (x, y), width, height, rotation)})
        if kind == "pointer_up" and self._drag is not None:
            drag, start, _, moved = self._drag
            self._drag = None
            moved = moved or math.hypot(x - start[0], y - start[1]) >= CLICK_SLOP_PX
            if not moved and drag == "rotate" and 0 <= x < width and 0 <= y < height:
                return Action(probe=(int(x), int(y)))
            return NOTHING
        if kind == "wheel":
            notches = -float(event.get("dy", 0.0)) / WHEEL_NOTCH_PX
            if notches == 0.0:
                return NOTHING
            limits = (0.0, math.inf)
            if radius_model:
                depth = scene["camera.distance"] - scene["object.translation"][2]
                limits = scale_limits(radius_model, depth, View.of(scene, width, height))
            return Action({"object.scale": zoomed(scene["object.scale"], notches, limits)})
        return NOTHING
