"""The interactive view of a scene in a notebook: ``scene.show()`` / ``shadelab.show(scene)``.

A jupyter_rfb frame buffer (numpy frames sent as JPEG while they change, a lossless PNG
when they settle; no X server, no GPU, no OpenGL) with ipywidgets controls beside it:

- drag to turn (arcball), right-drag or Shift+drag to roll, the wheel to zoom
  (``gestures.py``, the desktop viewer's math);
- sliders for the light's position and the material (shininess, roughness, f0) and the
  exposure; the model, the interpolation and the preset from lists;
- a click probes the pixel: the probe record's terms (``probe.probe_record``, what
  ``shadelab probe`` prints) in a table below.

``View.scene`` is the current scene, ``View.image`` the last frame (a numpy array).
Exported notebooks keep the last frame: the view's display is the widget and, as an
output of its own, the last frame as a PNG, refreshed when a drag ends or the controls
pause; it is hidden where the widget is live and shown on nbconvert's page.
"""
from __future__ import annotations

import asyncio
import html
import time
from collections import deque

import contextlib

import ipywidgets as widgets
import numba
import numpy as np
from IPython.utils.capture import capture_output
from jupyter_rfb import RemoteFrameBuffer

from ..errors import SceneError
from ..image_io import encode_png
from ..pipeline import Renderer
from ..probe import probe_pixel, record_rows
from ..scene import MAX_SIZE, SCHEMA
from .arrays import as_index
from .display import SNAPSHOT_CLASS, image_html, table_html
from .gestures import Gestures

__all__ = ["View", "show", "SNAPSHOT_CLASS"]

_FPS_WINDOW = 30  # frames the status line's rate is the mean over
_LIGHT_RANGE = 6.0  # the light sliders' reach, world units (the body is about 2 across)
_SETTLE_DELAY_S = 0.3  # the probe and the output's last frame follow once changes pause this long


class _Canvas(RemoteFrameBuffer):
    """The frame buffer: its events go to the View, its frames come from it."""

    def __init__(self, view: "View", width: int, height: int):
        super().__init__(css_width=f"{width}px", css_height=f"{height}px", resizable=False)
        self._view = view

    def handle_event(self, event):
        self._view.handle_event(event)

    def get_frame(self):
        return self._view.frame()


class View(widgets.HBox):
    """The scene's interactive view (an ipywidgets box). ``handle_event`` takes
    jupyter_rfb's event dicts, so tests and benchmarks drive it without a browser."""

    def __init__(self, scene, width: int = 640, height: int = 480, threads: int | None = 1):
        self.width = as_index("width", width, 1, MAX_SIZE + 1)
        self.height = as_index("height", height, 1, MAX_SIZE + 1)
        # numba threads for this view's frames (numba's setting is per calling thread, so
        # nothing else changes; None: numba's default, every core). 1 by default: on the
        # 2-core VM with other work keeping its cores busy (load 16), a 640x480 frame took
        # about 14 ms on one thread and 75-230 ms on two, whose parallel regions wait for
        # each other's time slices (docs/notebook.md, Frame rate); on idle cores one thread
        # still draws such a frame in a few milliseconds.
        self.threads = None if threads is None else as_index("threads", threads, 1, numba.config.NUMBA_NUM_THREADS + 1)
        self.scene = scene
        self.renderer = Renderer()  # its own: the displays' renderer keeps their mesh
        self.gestures = Gestures()
        self.image: np.ndarray | None = None
        self.record: dict | None = None  # the last probe's record
        self.frame_times: deque = deque(maxlen=_FPS_WINDOW)
        self._display_size = (self.width, self.height)  # what the browser shows the frame at
        self._syncing = False
        self._stale = True  # the scene changed since self.image was drawn
        self._handle = None  # the DisplayHandle of the view's output, once displayed
        self._settle_timer = None
        # jupyter_rfb displays the output area its callbacks' errors go to as it is made;
        # it is put under the frame instead, as part of the view.
        with capture_output():
            self.canvas = _Canvas(self, self.width, self.height)
        self.controls = self._make_controls()
        self.status = widgets.HTML()
        self.probe_table = widgets.HTML("<i>click the body to probe a pixel</i>")
        left = widgets.VBox([self.canvas, self.canvas._output_context, self.status, self.probe_table])
        # The controls beside the frame, or under it where the notebook is narrower.
        super().__init__([left, widgets.VBox(list(self.controls.values()))],
                         layout=widgets.Layout(flex_flow="row wrap"))
        self._sync_controls()
        self.frame()  # the first frame now, so that the view shows (and exports) an image at once

    # ---- controls ---------------------------------------------------------------
    def _make_controls(self) -> dict[str, widgets.Widget]:
        style = {"description_width": "90px"}
        layout = widgets.Layout(width="320px")

        def slider(cls, desc, **kw):
            return cls(description=desc, continuous_update=True, style=style, layout=layout, **kw)

        def dropdown(desc, key):
            return widgets.Dropdown(description=desc, options=SCHEMA[key].choices, style=style, layout=layout)

        controls = {
            "material.model": dropdown("model", "material.model"),
            "render.shading": dropdown("interpolation", "render.shading"),
            "material.preset": dropdown("preset", "material.preset"),
            "light.position.0": slider(widgets.FloatSlider, "light x", min=-_LIGHT_RANGE, max=_LIGHT_RANGE, step=0.05),
            "light.position.1": slider(widgets.FloatSlider, "light y", min=-_LIGHT_RANGE, max=_LIGHT_RANGE, step=0.05),
            "light.position.2": slider(widgets.FloatSlider, "light z", min=-_LIGHT_RANGE, max=_LIGHT_RANGE, step=0.05),
            "material.shininess": slider(widgets.FloatLogSlider, "shininess", base=10, min=0, max=3, step=0.01),
            "material.roughness": slider(widgets.FloatSlider, "roughness", min=0.02, max=1.0, step=0.01),
            "material.f0": slider(widgets.FloatSlider, "f0", min=0.0, max=1.0, step=0.005),
            "render.exposure": slider(widgets.FloatSlider, "exposure", min=-4.0, max=4.0, step=0.1),
        }
        for name, control in controls.items():
            control.observe(lambda change, name=name: self._control_changed(name, change["new"]), names="value")
        return controls

    def _control_values(self) -> dict:
        material = self.scene.material()
        light = self.scene["light.position"]
        values = {name: self.scene[name] for name in ("material.model", "render.shading", "material.preset",
                                                      "render.exposure")}
        values.update({f"light.position.{i}": light[i] for i in range(3)})
        values.update({f"material.{k}": getattr(material, k) for k in ("shininess", "roughness", "f0")})
        return values

    def _sync_controls(self) -> None:
        """The controls show the scene (after a change from elsewhere: a preset, set())."""
        self._syncing = True
        try:
            for name, value in self._control_values().items():
                if self.controls[name].value != value:
                    self.controls[name].value = value
        finally:
            self._syncing = False

    def _control_changed(self, name: str, value) -> None:
        if self._syncing:
            return
        if name.startswith("light.position."):
            light = list(self.scene["light.position"])
            light[int(name[-1])] = float(value)
            self.set({"light.position": light})
        else:
            self.set({name: value})

    # ---- changes and events ------------------------------------------------------
    def set(self, changes: dict, settle: bool = True) -> None:
        """Apply scene changes (dotted keys), as the controls and gestures do; a refused
        value leaves the scene as it was and says why in the status line. ``settle``: once
        changes pause, probe the pinned pixel again and refresh the output's last frame
        (a drag's steps leave that to the drag's end)."""
        try:
            self.scene = self.scene.updated(changes)
        except SceneError as e:
            self.status.value = f"<span style='color:#b00'>{html.escape(str(e))}</span>"
            self._sync_controls()
            return
        self._stale = True
        self._sync_controls()
        self.canvas.request_draw()
        if settle:
            self._schedule_settle()

    def handle_event(self, event: dict) -> None:
        """One jupyter_rfb event: a resize, a drag step, a wheel notch, a click."""
        kind = event.get("type", event.get("event_type"))
        if kind == "resize":
            self._display_size = (max(1.0, float(event["width"])), max(1.0, float(event["height"])))
            return
        event = self._in_frame_pixels(event)
        radius = self.renderer.mesh_data.radius if self.renderer.mesh_data is not None else None
        action = self.gestures.handle(event, self.scene, self.width, self.height, radius)
        if action.changes:
            self.set(action.changes, settle=kind != "pointer_move")
        if action.probe is not None:
            self.probe(*action.probe)
            self.refresh_snapshot()
        elif kind == "pointer_up":
            self.settle()  # a drag ended: once per drag, so not put off

    def _in_frame_pixels(self, event: dict) -> dict:
        """The event's x, y in frame pixels (the browser may show the frame smaller)."""
        sx, sy = self.width / self._display_size[0], self.height / self._display_size[1]
        if (sx, sy) == (1.0, 1.0) or "x" not in event:
            return event
        return dict(event, x=event["x"] * sx, y=event["y"] * sy)

    # ---- frames and probes ---------------------------------------------------------
    def frame(self) -> np.ndarray:
        """The current scene rendered at the view's size (with the light's marker)."""
        t0 = time.perf_counter()
        with self._numba_threads():
            image = self.renderer.render(self.scene, self.width, self.height, light_marker=True)
        self.frame_times.append(time.perf_counter() - t0)
        self._stale = False
        self.image = self._mark_probe(image)
        mean = sum(self.frame_times) / len(self.frame_times)
        self.status.value = (f"<small>{self.width}×{self.height} · render {1e3 * mean:.0f} ms a frame "
                             f"(mean of the last {len(self.frame_times)}) · drag: turn, right-drag or "
                             f"Shift+drag: roll, wheel: zoom, click: probe</small>")
        return self.image

    @contextlib.contextmanager
    def _numba_threads(self):
        if self.threads is None:
            yield
            return
        before = numba.get_num_threads()
        numba.set_num_threads(self.threads)
        try:
            yield
        finally:
            numba.set_num_threads(before)

    def _mark_probe(self, image: np.ndarray) -> np.ndarray:
        """A small cross at the probed pixel (on a copy: the frame itself stays as drawn)."""
        if self.record is None:
            return image
        x, y = self.record["pixel"]
        out = image.copy()
        colour = np.array([255, 40, 200], np.uint8)
        out[y, max(0, x - 6):max(0, x - 1)] = out[y, x + 2:x + 7] = colour
        out[max(0, y - 6):max(0, y - 1), x] = out[y + 2:y + 7, x] = colour
        return out

    def probe(self, x: int, y: int) -> dict:
        """Probe pixel (x, y) of the view's frame; the record is shown and returned."""
        x, y = as_index("x", x, 0, self.width), as_index("y", y, 0, self.height)
        r = self.renderer
        with self._numba_threads():
            self.record = probe_pixel(r, r.frame_for(self.scene, self.width, self.height), x, y)[0]
        self.probe_table.value = probe_html(self.record)
        self._stale = True  # the frame's probe mark moved
        self.canvas.request_draw()
        return self.record

    # ---- display: the live widget, and its last frame for exported notebooks --------------
    def __repr__(self) -> str:
        # The widget's text/plain, which an exported page shows where no widget state was saved.
        return f"shadelab view, {self.width}×{self.height}"

    def snapshot_html(self) -> str:
        """The last frame as an HTML image (a PNG data URI). Hidden where the widget is
        live; shown on the page ``jupyter nbconvert --to html`` makes (its template's
        body is ``.jp-Notebook``, which no live frontend's body is but Voila's, marked
        ``data-voila``), where the widget, without a kernel, is blank."""
        image = self.frame() if self._stale or self.image is None else self.image
        return (f'<div class="{SNAPSHOT_CLASS}" style="display:none">'
                f'{image_html(encode_png(image), self.width, self.height, "shadelab view")}'
                f'<div><small>shadelab view: the last frame (interactive in a live notebook)</small></div></div>'
                f'<style>body.jp-Notebook:not([data-voila]) .{SNAPSHOT_CLASS} {{display: block !important}}</style>')

    def _snapshot_bundle(self) -> dict:
        return {"text/html": self.snapshot_html(),
                "text/plain": "shadelab view: its last frame, shown in exported notebooks"}

    def _ipython_display_(self):
        """The widget, then its last frame as an output of its own (with an id, so that
        refresh_snapshot can replace it: what a saved and exported notebook keeps)."""
        from IPython.display import display

        display(super()._repr_mimebundle_(), raw=True)
        self._handle = display(self._snapshot_bundle(), raw=True, display_id=True)

    def refresh_snapshot(self) -> None:
        """Put the current frame into the view's output (what a saved notebook keeps)."""
        if self._handle is not None:
            self._handle.update(self._snapshot_bundle(), raw=True)

    def settle(self) -> None:
        """After a change: the pinned pixel probed again (a probe is two more frames, so
        not at every step of a gesture) and the output's last frame refreshed."""
        if self._settle_timer is not None:
            self._settle_timer.cancel()
            self._settle_timer = None
        if self.record is not None:
            self.probe(*self.record["pixel"])
        self.refresh_snapshot()

    def _schedule_settle(self) -> None:
        """settle once changes pause for _SETTLE_DELAY_S (at once where no event loop runs)."""
        if self._settle_timer is not None:
            self._settle_timer.cancel()
        try:
            loop = asyncio.get_running_loop()
        except RuntimeError:
            self.settle()
            return
        self._settle_timer = loop.call_later(_SETTLE_DELAY_S, self.settle)


def probe_html(record: dict) -> str:
    """The probe record as an HTML table (the rows of ``shadelab probe``)."""
    if not record["hit"]:
        return f"<b>pixel {record['pixel']}</b>: off the body"
    values = record_rows(record, with_formulas=False)
    formulas = [(f"formula {k}", v) for k, v in record.get("formulas", {}).items()]
    half = (len(values) + 1) // 2  # the values in two columns, the formulas under them
    return (f'<div style="font-size:85%"><div style="display:flex;gap:2em">{table_html(values[:half])}'
            f'{table_html(values[half:])}</div>{table_html(formulas)}</div>')


def show(scene, width: int = 640, height: int = 480, threads: int | None = 1) -> View:
    """The interactive view of ``scene`` (the last expression of a cell shows it)."""
    return View(scene, width, height, threads)
