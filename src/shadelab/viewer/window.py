"""The main window: the scene being edited, its viewport, panel, menus and files."""
from __future__ import annotations

import time
from collections import deque
from pathlib import Path

from PySide6.QtCore import QEventLoop, QSettings, Qt, QTimer
from PySide6.QtWidgets import QDockWidget, QLabel, QMainWindow

from ..errors import SceneError
from ..scene import MAX_SAMPLES, Scene
from .actions import LOOK_CHOICES, Actions, label, show_controls
from .documents import Documents
from .fields import FieldGuard
from .frame_size import REDUCE_OVER, FrameSizer
from .interaction import View, framing_scale, scale_limits
from .kernel_uses import uses_of
from .kernel_wait import KernelWait
from .body_chooser import install_body_chooser
from .user_model_panel import install_user_model
from .panel import Panel
from .plots_dock import PlotsDock
from .probe_dock import install_probe
from .reference import ReferenceCompare
from .render_worker import RenderRequest, RenderWorker
from .term_view_dock import install_term_views
from .viewport import Viewport

__all__ = ["MainWindow", "REFINE_LEVELS"]

_VIEW_KEYS = ("object.rotation", "object.scale", "object.translation")
# Ways of looking: saved with the scene, but never "modified" (the term view is one too).
_LOOK_KEYS = frozenset(_VIEW_KEYS) | LOOK_CHOICES | {"render.show"}
REFINE_LEVELS = (2, 3)  # k x k samples drawn at rest, in this order, after the 1 x 1 frame
_REST_MS = 150  # a still picture this long is refined (a burst of edits is not)
# During a gesture the panel, menus, title and status line are refreshed at most this
# often (and once more after the last frame): at 60-100 frames a second their text
# layout and repaints kept the GUI thread busy, which the render thread's two threads
# share the two cores with (see _frame_done).
_GESTURE_REFRESH_MS = 100
# Heavy meshes during a gesture: where the vertex stage dominates (more triangles than this,
# whose full-size frames fall behind the budget), a coarser tessellation of the same body is
# drawn while moving; the full mesh returns at rest.
COARSE_ABOVE = 50_000  # triangles
COARSE_SEGMENTS = 1024  # about 4k triangles for the cone: under 0.01 px of silhouette error at 1000 px radius
_RATE_WINDOW_S = 1.0  # the frame rate shown: frames put on screen over the last second of a gesture
_PANEL_WIDTH = 340  # pixels: the parameters dock's width to start with


def settings() -> QSettings:
    return QSettings(QSettings.IniFormat, QSettings.UserScope, "shadelab", "shadelab")


class MainWindow(QMainWindow):
    # After the first frame, draw the kernels of every other model, interpolation, mode and
    # term view in the background (background_warmup.py). The tests turn it off: each of
    # their windows would load every kernel, seconds of the suite's two cores.
    background_warmup = True

    def __init__(self, scene: Scene, path: str | None = None, background_warmup: bool | None = None):
        super().__init__()
        if background_warmup is not None:  # (the screenshot mode: one picture, then the process ends)
            self.background_warmup = background_warmup
        self.scene = scene
        self.docs = Documents(self, path)
        self.mark_saved()  # also the view and light that R and Shift+L go back to
        self.refused: dict[str, str] = {}  # panel key -> why its value was refused
        self.last_frame = None
        self.sizer = FrameSizer()  # how large to draw frames during a gesture
        self.coarse_sizer = FrameSizer()  # the same for the coarse tessellation
        self._coarse_checked = None  # (mesh, whether the scene takes COARSE_SEGMENTS for it)
        self.shown_serial = 0
        self.shown_level = 0  # k of the k x k frame on screen (0: none yet)
        self._serial = 0
        self._unshown: set = set()  # keys drag steps changed that the panel does not show yet
        self._state_of = None  # (result, at full size) the status line describes
        self._shown_at = deque(maxlen=240)  # when gesture frames were put on screen: the frame rate
        self._marker_pending = False  # frames leave the light marker out until its kernels are drawn
        self.worker = RenderWorker(scene)
        self.worker.defer_marker = self.background_warmup
        self.worker.finished.connect(self._frame_done)
        self.viewport = Viewport(self)
        self.state_label, self.refusal_label = QLabel(), QLabel()
        # The kernels: the first start's compile steps, a later frame's wait for a compile,
        # the background warm-up (kernel_wait.py).
        self.kernels = KernelWait(self, self.viewport, self.state_label.setText,
                                  lambda: self.viewport.interacting, self.background_warmup)
        self.ready_uses, self.warmup = self.kernels.ready_uses, self.kernels.warmup
        self.kernels.warmed.connect(self._warmup_advanced)
        self.worker.preparing.connect(self.kernels.preparing)
        self.worker.compiling.connect(self.kernels.compiling)
        self.viewport.changed.connect(self.apply)
        self.viewport.moved.connect(self.apply_drag_step)
        self.viewport.released.connect(self.show_drag_steps)
        self.viewport.reset_requested.connect(self.reset_view)
        self.setCentralWidget(self.viewport)
        self.panel = Panel()
        self.panel.changed.connect(lambda changes: self.apply(changes, from_panel=True))
        dock = QDockWidget("Parameters", self)
        dock.setObjectName("parameters")
        dock.setWidget(self.panel)
        dock.setFeatures(QDockWidget.DockWidgetMovable | QDockWidget.DockWidgetFloatable
                         | QDockWidget.DockWidgetClosable)  # View -> Panels brings it back
        self.addDockWidget(Qt.RightDockWidgetArea, dock)
        self.resizeDocks([dock], [_PANEL_WIDTH], Qt.Horizontal)
        self.parameters_dock = dock
        self.guard = FieldGuard(self.viewport, self.panel)
        self.refusal_label.setStyleSheet("color: #e0443e;")
        self.statusBar().addPermanentWidget(self.refusal_label)
        # A normal widget, not a permanent one: a temporary message ("Exported ...") takes its
        # place for the message's whole time. As a permanent widget with stretch it left the
        # message no width at all.
        self.state_label.setMinimumWidth(1)  # its long line never widens the window
        self.statusBar().addWidget(self.state_label, 1)
        self._rest = QTimer(self, singleShot=True, interval=_REST_MS)
        self._rest.timeout.connect(self._refine)
        self._shown_result = None  # (result, at full size) shown, its panel and status line not yet refreshed
        self._gesture_refresh = QTimer(self, singleShot=True, interval=_GESTURE_REFRESH_MS)
        self._gesture_refresh.timeout.connect(self._refresh_shown)
        self.plots = PlotsDock.install(self)  # lobe and albedo of the material on screen
        self.reference = ReferenceCompare.install(self)  # pin, wipe, difference map, PSNR / dE
        self.menus = Actions(self)
        self.docs.refresh_recent()
        self.term_views = install_term_views(self, self.menus)  # T / Shift+T, the legend dock
        from .report_action import install_report

        self.report_action = install_report(self)  # File -> Report...
        self.probe = install_probe(self)
        self.body_chooser = install_body_chooser(self)  # presets, kind, mesh file, cutting planes
        self.user_model = install_user_model(self)  # "user model…": the file, its parameters, reload
        # The Plots dock draws its lobe at the pinned probe's light angle.
        self.probe.updated.connect(lambda r: self.plots.set_probe_theta_l(r["theta_l"] if r and r["hit"] else None))
        self.menus.add_panels()
        self.panel.show_scene(scene)
        self.menus.sync(scene)
        self._fit_to_screen(1200, 800)
        self._restore_layout()
        self._update_title()
        self.kernels.preparing(0, 0, "", True)
        self.worker.start()
        self.request_render()

    # ---- the scene ------------------------------------------------------------------
    def apply(self, changes: dict, from_panel: bool = False) -> bool:
        """Validate and apply; on a refused value keep the last valid scene and say why, in
        place, over the picture and in the status bar. from_panel: the change came from one of
        its controls, which is left as the user has it."""
        if not self._set_scene(changes):
            return False
        edited = next(iter(changes)) if from_panel and len(changes) == 1 else None
        # A gesture changes a key or two, dozens of times a second: refresh just those.
        only = None if from_panel or "material.preset" in changes else set(changes)
        self._show_scene(only, edited)
        return True

    def apply_drag_step(self, changes: dict) -> None:
        """A drag's step: the scene and its frame at once, the panel, menus and title that
        show it only when a frame comes back (and at the drag's end). A drag sends 120
        moves a second, and refreshing those for each kept the GUI thread busy most of the
        time on the 2-core VM, competing with the render thread for the cores and the GIL;
        no frame would have shown most of them."""
        if self._set_scene(changes):
            self._unshown |= set(changes)

    def show_drag_steps(self) -> None:
        """Refresh the panel, menus and title for the drag steps applied since the last time."""
        if self._unshown:
            only, self._unshown = self._unshown, set()
            self._show_scene(only, None)

    def _set_scene(self, changes: dict) -> bool:
        """The scene with ``changes``, and its frame requested; False (the refusal said) if refused."""
        try:
            scene = self.scene.updated(changes)
        except SceneError as e:
            message = str(e)
            named = message.split(" ", 1)[0]
            target = named if named in self.panel.editors else next(iter(changes))
            self.refused[target] = message
            self._show_refusals()
            return False
        self.scene = scene
        for name in changes:
            self.refused.pop(name, None)
        self.request_render()
        return True

    def _show_scene(self, only: set | None, edited: str | None) -> None:
        """The panel (the keys in ``only``, or all; not the one being ``edited``), refusals,
        menus and title for the scene as it is now."""
        self.dirty = self._modified()
        skip = set(self.refused) | ({edited} if edited and edited != "material.preset" else set())
        self.panel.show_scene(self.scene, skip=skip, only=only)
        self._show_refusals()
        self.menus.sync(self.scene)
        self._update_title()

    def _show_refusals(self):
        self.panel.show_refusals(self.refused)
        banner = None
        if self.refused:
            first = next(iter(self.refused.values()))
            more = f" (and {len(self.refused) - 1} more)" if len(self.refused) > 1 else ""
            banner = f"Showing the last valid scene: {first}{more}"
        # The status-bar note always (QLabel ignores an unchanged text; the tooltip lists every
        # refusal, which can change while the banner does not); the banner's repaint only on a
        # change, since every gesture step comes here.
        count = len(self.refused)
        self.refusal_label.setText(f"refused: {count} value{'s' if count > 1 else ''} · the picture is the last "
                                   "valid scene ·" if count else "")
        self.refusal_label.setToolTip("\n".join(self.refused.values()))
        if banner != self.viewport.banner:
            self.viewport.banner = banner
            self.viewport.update()

    def choose(self, name: str, value: str):
        """A View-menu choice (mode and interpolation are a way of looking: see _modified)."""
        self.apply({name: value})

    def mark_saved(self):
        """The scene as it is now is the one in the file (opened or just saved): R and
        Shift+L go back to its view and light from now on."""
        self._saved = self.scene
        self.dirty = False
        self.view_home = {k: self.scene[k] for k in _VIEW_KEYS}
        self.light_home = self.scene["light.position"]

    def _modified(self) -> bool:
        """Whether the scene differs from the file in anything but the way it is looked at:
        rotation, scale and translation, mode and interpolation are saved with the scene but
        never make it "modified" (whatever changed them: mouse, keys, menu or panel). A change
        undone (a colour dialog cancelled, the light put back) leaves it unmodified again."""
        def state(scene):  # material keys resolved: an override equal to the preset's is no change
            rest = {k: v for k, v in scene.values.items() if k not in _LOOK_KEYS and not k.startswith("material.")}
            return rest, scene.material(), scene["material.preset"], scene["material.model"]

        return state(self.scene) != state(self._saved)

    def reset_view(self):
        self.apply(dict(self.view_home))

    def reset_light(self):
        self.apply({"light.position": list(self.light_home)})

    def frame_body(self):
        """Home: the body's centre to the origin, scaled so that its bounding sphere fills
        most of the view's narrower side; the rotation is kept."""
        data = self.worker.renderer.mesh_data
        if data is None:
            return
        s = framing_scale(data.radius, View.of(self.scene, *self.viewport.full_size()))
        self.apply({"object.translation": [0.0, 0.0, 0.0], "object.scale": s})

    def zoom_limits(self) -> tuple[float, float]:
        """The wheel's bounds on object.scale for the body and view on screen."""
        data = self.worker.renderer.mesh_data
        if data is None:
            return 0.0, float("inf")
        depth = self.scene["camera.distance"] - self.scene["object.translation"][2]
        return scale_limits(data.radius, depth, View.of(self.scene, *self.viewport.full_size()))

    def set_scene(self, scene: Scene, path: str | None):
        self.scene = scene
        self.docs.path = Path(path) if path else None
        self.mark_saved()
        self.refused.clear()
        self.panel.show_scene(scene)
        self._show_refusals()
        self.menus.sync(scene)
        self._update_title()
        self.request_render()

    @property
    def path(self):
        return self.docs.path

    # ---- frames ---------------------------------------------------------------------
    def request_render(self):
        self._rest.stop()
        self._serial += 1
        coarse = self._coarse_segments() if self.viewport.interacting else None
        sizer = self.coarse_sizer if coarse else self.sizer
        if not self.viewport.interacting:
            self.coarse_sizer.size(self.viewport.full_size(), False)  # its next gesture chooses afresh too
        w, h = sizer.size(self.viewport.full_size(), self.viewport.interacting)
        marker = w / self.viewport.full_size()[0] if self._marker_shown() else 0.0
        waits_for = self.kernels.missing_for(self._serial, uses_of(self.scene, 1, marker > 0))
        self.worker.submit(RenderRequest(self._serial, self.scene, w, h, marker, self.viewport.interacting,
                                         waits_for=waits_for, coarse_segments=coarse))

    def _coarse_segments(self) -> int | None:
        """Segments of the coarser tessellation to draw during this gesture, or None (the
        full mesh): only for a mesh of over COARSE_ABOVE triangles whose full-size frames
        at rest fell behind the budget (so fewer pixels would not help: the cost is in
        the vertices), and only if the scene takes that accuracy."""
        mesh = self.worker.renderer.mesh
        full_ms = self.sizer.full_ms
        if (mesh is None or len(mesh.triangles) <= COARSE_ABOVE or full_ms is None
                or full_ms <= self.sizer.budget_ms * REDUCE_OVER or mesh.segments <= 2 * COARSE_SEGMENTS):
            return None
        # Whether the scene takes that accuracy, asked once a mesh: the check re-validates the
        # body (46 ms for the 250k-triangle cone on the loaded VM), and every mouse move of a
        # drag comes here, which kept the GUI thread busy and the drag frozen.
        if self._coarse_checked is None or self._coarse_checked[0] is not mesh:
            try:
                self.scene.updated({"tessellation.segments": COARSE_SEGMENTS})
                self._coarse_checked = (mesh, True)
            except SceneError:
                self._coarse_checked = (mesh, False)
        return COARSE_SEGMENTS if self._coarse_checked[1] else None

    def _marker_shown(self) -> bool:
        """Whether frames draw the light marker now. With the background warm-up on, the
        first frames leave it out until the warm-up has drawn its kernels (its first item):
        the first frame compiles only what it draws, and the marker follows a moment later."""
        if not self.viewport.show_light or getattr(self, "reference", None) and self.reference.pinned is not None:
            return False  # while comparing, the marker is painted over the picture (viewport.py)
        shown = self.kernels.ready(("light marker",))
        self._marker_pending = not shown
        return shown

    def _warmup_advanced(self, what: str, done: int, total: int):
        if self._marker_pending and ("light marker",) in self.ready_uses:
            self.request_render()  # the frames left it out until now
        # The refinement at rest waits for the supersampling kernels (see _refine).
        if (("supersampling",) in self.ready_uses and self.shown_level == 1 and not self.viewport.interacting
                and self.shown_serial == self._serial):
            self._rest.start()
        if self._state_of is not None:  # the "n of m" in the status line
            self._show_state(*self._state_of)

    def cancel_refinement(self):
        self._rest.stop()
        self.worker.cancel()

    def _refine(self):
        """At rest: the frame on screen again with the next level's k x k samples."""
        following = [k for k in self._refine_levels() if k > self.shown_level]
        if not following or self.viewport.interacting:
            return
        if self.warmup.total and ("supersampling",) not in self.ready_uses:
            return  # the warm-up draws its kernels first (then _warmup_advanced starts this again)
        w, h = self.viewport.full_size()
        marker = 1.0 if self._marker_shown() else 0.0
        self.worker.submit(RenderRequest(self._serial, self.scene, w, h, marker, False, following[0]))

    def _refine_levels(self) -> list[int]:
        """The refinement levels the frame on screen gets at rest (none: it is final at 1 x 1)."""
        # Against a pinned reference (drawn 1 x 1) the live view stays 1 x 1 too, so that the
        # wipe and the difference map compare like with like.
        # A term view is one sample per pixel by definition (its buffers are): nothing to refine.
        if self.reference.pinned is not None or self.scene["render.show"] != "colour":
            return []
        w, h = self.viewport.full_size()
        return [k for k in REFINE_LEVELS if w * h * k * k <= MAX_SAMPLES]  # the schema's sample limit

    def _frame_done(self, result):
        request = result.request
        stale = request.serial < self.shown_serial or (request.samples > 1 and request.serial != self._serial)
        if result.cancelled or stale:
            return
        self.shown_serial = request.serial
        self.kernels.frame_done(request.serial)
        if result.image is None:
            self.statusBar().showMessage(f"render failed: {result.error}", 10000)
            return
        first = not self.kernels.frames_shown
        self.kernels.frame_shown(request)
        comparable = request.samples == 1 and not request.light_marker and not request.coarse_segments
        self.viewport.show_frame(self.reference.compose(result.image, request.scene, comparable))
        self.plots.scene_shown(request.scene)
        self.shown_level = request.samples
        if result.frame is not None:
            self.last_frame = result.frame
            self.term_views.frame_shown(result.legend)
            self.probe.frame_shown(result.frame)
        full = self.viewport.full_size()
        at_full_size = (result.image.shape[1], result.image.shape[0]) == full
        # The first frame also loads kernels, and a frame that compiled or waited for a kernel
        # took a compile's time: neither says what a frame costs.
        timed = not first and not self.kernels.compile_time(result)
        if request.samples == 1 and timed:
            sizer = self.coarse_sizer if request.coarse_segments else self.sizer
            sizer.observe((result.image.shape[1], result.image.shape[0]), full, result.ms)
        if self.viewport.interacting and request.samples == 1:
            self._shown_at.append(time.monotonic())
        else:
            self._shown_at.clear()
        self._shown_result = (result, at_full_size)
        if not self.viewport.interacting:
            self._refresh_shown()
        elif not self._gesture_refresh.isActive():  # the first frame now, the next after the interval
            self._refresh_shown()
            self._gesture_refresh.start()
        if at_full_size and not self.viewport.interacting and request.serial == self._serial:
            self._rest.start()

    def _refresh_shown(self) -> None:
        """The panel, menus, title and status line for the frame on screen."""
        self.show_drag_steps()
        if self._shown_result is not None:
            result, at_full_size = self._shown_result
            self._shown_result = None
            if not result.request.coarse_segments:  # the panel's certificate is the full mesh's
                self.panel.show_mesh(result.mesh)
            self._show_state(result, at_full_size)

    def frame_rate(self) -> float | None:
        """Frames put on screen a second over the last second of the gesture under way (None
        at rest, or before two frames): what the user sees, not 1 / the render time."""
        now = time.monotonic()
        recent = [t for t in self._shown_at if now - t <= _RATE_WINDOW_S]
        if len(recent) < 2 or recent[-1] <= recent[0]:
            return None
        return (len(recent) - 1) / (recent[-1] - recent[0])

    def _show_state(self, result, at_full_size: bool):
        self._state_of = (result, at_full_size)
        request = result.request
        s, mesh, k = request.scene, result.mesh, request.samples
        h, w = result.image.shape[:2]
        level = f"{k}×{k} samples" if at_full_size else f"1×1 at {w}×{h}, reduced while moving"
        if s["render.show"] != "colour":  # a term view is no shaded picture
            parts = [f"term view {s['render.show']}", label("material.model", s["material.model"]),
                     "1 sample per pixel"]
        else:
            parts = [label("render.mode", s["render.mode"]), label("material.model", s["material.model"]),
                     label("render.shading", s["render.shading"]), level]
        state = " · ".join(parts)
        if self.kernels.compile_time(result):  # a compile's time, not a frame's
            what = f"compiling {result.compiled} kernel{'s' if result.compiled != 1 else ''}" if result.compiled \
                else "the kernels"
            timing = f"drawn after {what}: {result.ms / 1000:.1f} s, no frame time"
        elif k > 1:  # drawn at rest, in strips: its time is no frame rate
            timing = f"refined in {result.ms:.0f} ms"
        else:
            rate = self.frame_rate()
            timing = f"{result.ms:.1f} ms to render" + (f" · {rate:.0f} frames/s on screen" if rate else "")
        if request.coarse_segments:  # the certificate of what is on screen, and that it is not the scene's
            certificate = (f"coarse while moving: {mesh.segments:,} segments, {len(mesh.triangles):,} triangles, "
                           f"deviation {mesh.max_deviation:.3g} (the full mesh at rest)")
        else:
            certificate = f"{len(mesh.triangles):,} triangles · deviation {mesh.max_deviation:.3g}"
        # The background warm-up's progress last: it is passing, and a line too long for the
        # window loses its end (the coarse mesh's certificate was cut off at 1200 px).
        text = f"{state}  |  {timing} · {certificate}{self.kernels.background_note()}"
        self.state_label.setText(text)
        self.state_label.setToolTip(text)  # the whole line, where the window is too narrow for it

    def render_now(self, timeout: float = 120.0, refined: bool = False) -> bool:
        """Render the current state and wait until it is on screen (tests, screenshots);
        refined: until the last refinement level is."""
        self.request_render()
        target = self._serial
        last = max(self._refine_levels(), default=1) if refined else 1  # a term view: its first frame
        done = lambda: self.shown_serial >= target and self.shown_level >= last
        if done():
            return True
        # Waited for in an event loop (the frames, refinement timers and paints all need it),
        # which sleeps between events: checked on a coarse timer, quit at the deadline.
        loop = QEventLoop()
        check = QTimer()
        check.timeout.connect(lambda: loop.quit() if done() else None)
        check.start(10)
        QTimer.singleShot(max(1, int(1000 * timeout)), loop.quit)
        loop.exec()
        check.stop()
        return done()

    # ---- menus and files ------------------------------------------------------------
    def toggle_light(self):
        self.viewport.show_light = not self.viewport.show_light
        self.menus.light_marker.setChecked(self.viewport.show_light)
        self.request_render()

    def show_controls(self):
        self.controls_dialog = show_controls(self, self.menus.controls_html())

    def _update_title(self):
        name = self.path.name if self.path else "untitled"
        self.setWindowTitle(f"{name}[*] — shadelab")
        self.setWindowModified(self.dirty)

    # ---- layout -------------------------------------------------------------------------
    def _fit_to_screen(self, width: int, height: int):
        """The default size, but never taller or wider than the screen's free area (so the
        status bar stays in view on a small screen)."""
        screen = self.screen().availableGeometry() if self.screen() else None
        if screen is not None and screen.height() > 0:
            width, height = min(width, int(screen.width() * 0.95)), min(height, int(screen.height() * 0.92))
        self.resize(width, height)

    def _restore_layout(self):
        s = settings()
        geometry, state = s.value("geometry"), s.value("state")
        if geometry is not None:
            self.restoreGeometry(geometry)
        if state is not None:
            self.restoreState(state)

    def closeEvent(self, event):
        if not self.docs.maybe_keep_changes():
            event.ignore()
            return
        s = settings()
        s.setValue("geometry", self.saveGeometry())
        s.setValue("state", self.saveState())
        self.kernels.stop()
        self.worker.stop()
        self.probe.stop()
        event.accept()
