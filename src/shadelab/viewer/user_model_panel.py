"""The user's own lighting model in the viewer (issue 34): "user model…" in the panel's
model choice, a file chooser, the file's parameters as fields, and a reload whenever the
file changes on disk.

A model file is the student's code, run inside the viewer, so nothing it does may take
the window or the scene with it:

- Its top level is first run in a **child process** (``run_top_level``) with a time
  limit: an endless loop there, ``os._exit`` or a crash of the interpreter is reported as
  one line and never reaches this process. The child then compiles the file into the
  disk cache (usermodel/disk_cache.py) and runs its grid check, whose time limit
  (compiled.CHECK_LIMIT_S) names a function that never returns; the child is then ended,
  and this process never runs that version.
- Then, **off the GUI thread** (``ModelLoader``), it is checked and compiled by
  ``usermodel.load_user_model`` and drawn once in a tiny real frame through a Renderer of
  its own, which compiles every kernel the full-size frame will run (numba specialises on
  types, never on sizes) and meets any error the first frame would. Meanwhile the
  viewport shows the same preparation overlay as any other compile.
- Only a version that got through all of that is put into the scene. One that did not
  leaves the last good version on screen and in the scene, and its message
  (``file:line: reason``) stays in the panel, in the status bar and in a banner over the
  picture until a later save of the file fixes it.

The window knows nothing of this module but ``install_user_model(window)``.
"""
from __future__ import annotations

import hashlib
import shutil
import tempfile
import threading
import time
import weakref
from dataclasses import dataclass
from pathlib import Path

from PySide6.QtCore import QFileSystemWatcher, QObject, QRectF, Qt, QTimer, Signal
from PySide6.QtGui import QColor
from PySide6.QtWidgets import QFileDialog, QFormLayout, QGroupBox, QHBoxLayout, QLabel, QPushButton, QVBoxLayout

from ..errors import SceneError
from ..scene import Key
from ..top_level_check import TOP_LEVEL_TIMEOUT_S, run_top_level
from .controls import NumberEditor

__all__ = ["UserModelPanel", "ModelLoader", "install_user_model", "USER_ITEM", "TOP_LEVEL_TIMEOUT_S", "LOAD_WATCH_S"]

USER_ITEM = "user model…"  # the model choice's entry for material.model = "user"
LOAD_WATCH_S = 90.0  # a check and compile still running after this is said to be stuck
_SETTLE_MS = 150  # after the last change signal of a save, read the file (editors write in steps)
_PROBE_SIZE = (16, 12)
# The file's top level run in a child process first (top_level_check.py), so that an
# endless loop or a crash there never reaches the window.
CHECK_TOP_LEVEL = True  # the tiny frame that compiles and tries the model before it is shown
def digest_of(path: Path) -> str | None:
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError:
        return None


class Snapshots:
    """Copies of the versions of model files that loaded, one folder per text (by its
    digest) under a temporary folder of this window's own: the window's scene names the
    copy, so that a later save of the file on disk, broken or not, changes nothing that
    draws, validates or probes the scene until it has loaded (the scene re-reads a model
    file whenever it is checked). Save writes the file's own path (``file_of``)."""

    def __init__(self):
        # Removed when the Snapshots go (the window closes, or the interpreter exits),
        # quietly: TemporaryDirectory's own clean-up warns (ResourceWarning) when it runs
        # from the garbage collector, which a window destroyed without closeEvent leaves to.
        self.root = Path(tempfile.mkdtemp(prefix="shadelab-user-models-")).resolve()
        self._remove = weakref.finalize(self, shutil.rmtree, str(self.root), True)
        self.original: dict[str, Path] = {}  # a copy's path -> the file it was copied from

    def keep(self, original: Path, data: bytes) -> Path:
        digest = hashlib.sha256(data).hexdigest()
        copy = self.root / digest[:20] / original.name  # the file's own name: its display name is its stem
        if not copy.exists():
            copy.parent.mkdir(parents=True, exist_ok=True)
            tmp = copy.with_suffix(".part")
            tmp.write_bytes(data)
            tmp.replace(copy)
        self.original[str(copy)] = original
        return copy

    def file_of(self, path: str | None) -> Path | None:
        """The model file a scene's material.user_model stands for (a copy's original)."""
        if not path:
            return None
        return self.original.get(str(path), Path(path))

    def is_copy(self, path: str | None) -> bool:
        return bool(path) and str(path) in self.original


@dataclass(frozen=True)
class LoadResult:
    serial: int
    path: Path  # the file on disk
    copy: Path | None = None  # the copy of the version that loaded
    model: object = None  # usermodel.UserModel (of the copy), or None
    error: str = ""  # "file:line: reason", naming the file on disk
    seconds: float = 0.0


class ModelLoader(QObject):
    """Reads, checks, compiles and tries a model file on a thread of its own; ``finished``
    (on the GUI thread) with a LoadResult. Only the latest load counts: an older one
    that ends later is dropped by its serial."""

    finished = Signal(object)

    def __init__(self, snapshots: Snapshots, parent=None):
        super().__init__(parent)
        self.snapshots = snapshots
        self.serial = 0

    def load(self, path: Path, scene) -> int:
        self.serial += 1
        threading.Thread(target=self._run, args=(self.serial, Path(path), scene),
                         name=f"shadelab-user-model-{self.serial}",
                         daemon=True).start()  # daemon: a load stuck in the file's code never holds the exit
        return self.serial

    def _run(self, serial: int, path: Path, scene) -> None:
        start = time.perf_counter()
        copy = None
        try:
            copy, model, error = self._load(path, scene)
        except BaseException as e:  # noqa: BLE001 - SystemExit and all: the file's doing, never the window's end
            model, error = None, f"{path}:0: {e.__class__.__name__}: {e}"
        if copy is not None:
            error = error.replace(str(copy), str(path))  # the messages name the student's file
        self.finished.emit(LoadResult(serial, path, copy if model is not None else None, model, error,
                                      time.perf_counter() - start))

    def _load(self, path: Path, scene):
        """(copy, UserModel, "") or (copy, None, "file:line: reason")."""
        from ..pipeline import Renderer
        from ..usermodel import UserModelError, load_user_model

        try:
            data = path.read_bytes()
        except OSError as e:
            return None, None, f"{path}:0: cannot be read ({e.strerror or e.__class__.__name__})"
        copy = self.snapshots.keep(path, data)
        if CHECK_TOP_LEVEL and not _loaded_here(copy):
            # The child also compiles (into the disk cache: this process then only loads)
            # and checks it, so that an S that never returns stops there, not here.
            reason = run_top_level(copy, compile=True)
            if reason is not None:
                return copy, None, reason if reason.startswith(str(copy) + ":") else f"{path}:0: {reason}"
        try:
            model = load_user_model(copy, compile=True)
        except UserModelError as e:  # its line and reason, naming the student's file (not the copy)
            return copy, None, f"{path}:{e.line}: {e.reason}"
        # A tiny real frame of the window's scene with this model: it compiles what the
        # full-size frame runs and meets what would fail there, here, off the GUI thread.
        try:
            trial = scene.updated(_model_changes(scene, model, copy) | {
                "render.width": _PROBE_SIZE[0], "render.height": _PROBE_SIZE[1], "render.ssaa": 1})
            Renderer().render(trial)
            # The float64 terms kernel too: the probe panel's arrows read it in the GUI
            # thread while a pinned probe is carried through a drag (probe_dock.carried);
            # a model's kernels compile when first asked for, so it is asked for here.
            from ..usermodel.shader import compiled_for

            compiled_for(trial.material()).kernels64["terms_rows"]
        except UserModelError as e:
            return copy, None, f"{path}:{e.line}: {e.reason}"
        except SceneError as e:
            return copy, None, f"{path}:0: {e}"
        return copy, model, ""


def _loaded_here(copy: Path) -> bool:
    """Whether this very text has loaded in this process before (its top level run here
    and its grid check passed): the child would guard against nothing this text has not
    already done in this process, so it is not started again (2-3 CPU-s a child)."""
    from ..usermodel import UserModelError
    from ..usermodel.compiled import loaded_here
    from ..usermodel.model_file import read_model_file

    try:
        return loaded_here(read_model_file(copy).model.digest)
    except UserModelError:
        return False


def _model_changes(scene, model, copy: Path) -> dict:
    """The scene changes that put ``model`` (loaded from ``copy``) in: the copy as the
    file, and of the values the scene gives for material.user.*, those the model still
    defines within its ranges; the others are removed (they take the file's default).
    A scene of another file (one chosen) has no values for this one: none are kept."""
    changes = {"material.model": "user", "material.user_model": str(copy)}
    given = dict(scene["material.user"] or ()) if scene["material.user_model"] else {}
    for name, value in given.items():  # given again: another file's path alone drops its values
        p = model.parameter(name)
        changes[f"material.user.{name}"] = value if p is not None and p.lo <= value <= p.hi else None
    return changes


def _field_key(p) -> Key:
    """A scene key for one parameter, so the field is made, marked and tooltipped like
    every other number field of the panel."""
    return Key(f"material.user.{p.name}", "float", p.default, p.description.rstrip("."), lo=p.lo, hi=p.hi)


class UserModelPanel(QGroupBox):
    """The panel's "User model" group: the file, its parameters, its state; it watches the
    file and reloads it when it changes."""

    changed = Signal(dict)  # scene changes, like the panel's

    def __init__(self, window):
        super().__init__("User model")
        self.window = window
        self.model = None  # the UserModel on screen (the last good version)
        self.path: Path | None = None  # the file watched
        self.error: str | None = None  # why the file on disk is not the one on screen
        self.loaded_digest: str | None = None
        self.fields: dict[str, NumberEditor] = {}
        self._pending: int | None = None  # serial of the load under way
        self._pending_digest: str | None = None
        self._built = None  # the parameters the fields were made for
        self._choosing = False  # the pending load came from the chooser (a new file)
        column = QVBoxLayout(self)
        top = QHBoxLayout()
        self.file_label = QLabel("no file")
        self.file_label.setTextInteractionFlags(Qt.TextSelectableByMouse)
        top.addWidget(self.file_label, 1)
        self.choose_button = QPushButton("Choose…")
        self.choose_button.setToolTip("Choose a model file (a Python file: see docs/user-models.md)")
        self.choose_button.clicked.connect(self.choose_file)
        top.addWidget(self.choose_button)
        self.reload_button = QPushButton("Reload")
        self.reload_button.setToolTip("Read the file again (done by itself whenever the file changes on disk)")
        self.reload_button.clicked.connect(lambda: self.reload(force=True))
        top.addWidget(self.reload_button)
        column.addLayout(top)
        self.formula = QLabel()
        self.formula.setWordWrap(True)
        self.formula.setTextInteractionFlags(Qt.TextSelectableByMouse)
        column.addWidget(self.formula)
        self.form = QFormLayout()
        column.addLayout(self.form)
        self.state = QLabel()
        self.state.setWordWrap(True)
        self.state.setTextInteractionFlags(Qt.TextSelectableByMouse)
        column.addWidget(self.state)
        self.problem = QLabel()
        self.problem.setWordWrap(True)
        self.problem.setStyleSheet("color: #e0443e;")
        self.problem.setTextInteractionFlags(Qt.TextSelectableByMouse)
        self.problem.hide()
        column.addWidget(self.problem)
        self.snapshots = Snapshots()
        self.loader = ModelLoader(self.snapshots, self)
        self.loader.finished.connect(self._loaded)
        self.watcher = QFileSystemWatcher(self)
        self.watcher.fileChanged.connect(self._file_event)
        self.watcher.directoryChanged.connect(self._file_event)  # a save by rename replaces the file
        self._settle = QTimer(self, singleShot=True, interval=_SETTLE_MS)
        self._settle.timeout.connect(self.reload)
        self._stuck = QTimer(self, singleShot=True, interval=int(LOAD_WATCH_S * 1000))
        self._stuck.timeout.connect(self._say_stuck)
        self.status_note = QLabel()  # the status bar's note while the file on disk is broken
        self.status_note.setStyleSheet("color: #e0443e;")
        window.statusBar().addPermanentWidget(self.status_note)
        window.viewport.overlays.append(self._paint_problem)
        self.hide()

    # ---- choosing -------------------------------------------------------------------
    def choose_file(self) -> None:
        from .window import settings

        s = settings()
        start = s.value("user_model/folder", "") or str(self.path.parent if self.path else Path.cwd())
        path, _ = QFileDialog.getOpenFileName(self.window, "User model", start, "Model files (*.py)")
        if path:
            s.setValue("user_model/folder", str(Path(path).parent))
            self.open(path)
        else:
            self.window.panel.show_scene(self.window.scene, only={"material.model"})  # back to the model in effect

    def open(self, path) -> None:
        """Load ``path`` as the scene's model (the chooser's file, or a test's)."""
        self._watch(Path(path).resolve())
        self._choosing = True
        self._start_load()

    # ---- watching -------------------------------------------------------------------
    def _watch(self, path: Path) -> None:
        if self.path == path:
            self._rewatch()
            return
        for p in self.watcher.files() + self.watcher.directories():
            self.watcher.removePath(p)
        self.path = path
        self.loaded_digest = None
        self._rewatch()

    def _rewatch(self) -> None:
        """Watch the file and its folder: an editor that saves by writing a new file and
        renaming it over the old one leaves the watcher watching nothing (Qt drops the
        path), so the path is added again after every change."""
        if self.path is None:
            return
        for p in (self.path, self.path.parent):
            if p.exists() and str(p) not in self.watcher.files() + self.watcher.directories():
                self.watcher.addPath(str(p))

    def _file_event(self, _path: str) -> None:
        self._settle.start()  # a burst of events (write, rename, chmod) is one reload

    def reload(self, force: bool = False) -> None:
        """Load the watched file again if its text changed (or ``force``)."""
        self._rewatch()
        if self.path is None:
            return
        digest = digest_of(self.path)
        if digest is None:
            if not self.path.exists():  # between an editor's delete and its write: the next event loads it
                self._say_problem(f"{self.path}:0: the file is gone (moved or deleted?); the last good version "
                                  "stays on screen")
            return
        if not force and digest == self.loaded_digest and self.error is None:
            return
        if not force and self._pending is not None and digest == self._pending_digest:
            return
        self._start_load()

    def _start_load(self) -> None:
        self._pending_digest = digest_of(self.path)
        self._pending = self.loader.load(self.path, self.window.scene)
        self._stuck.start()
        what = f"the user model {self.path.name}"
        self.window.viewport.show_waiting(what, compiling=True)
        self.window.state_label.setText(f"Checking and compiling {what} off the window's thread: the frame follows")
        self.state.setText(f"checking and compiling {self.path.name}…")

    def _say_stuck(self) -> None:
        if self._pending is not None:
            self._clear_overlay()
            self._say_problem(f"{self.path}:0: still checking and compiling after {LOAD_WATCH_S:g} s (an endless "
                              "loop in the model's functions?); the last good version stays on screen. The load's "
                              "thread cannot be stopped: it holds a core until the viewer is closed")

    # ---- a load's end ----------------------------------------------------------------
    def _loaded(self, result: LoadResult) -> None:
        if result.serial != self.loader.serial or result.path != self.path:
            return  # a later load (or another file) is under way
        self._pending = None
        self._stuck.stop()
        self._clear_overlay()
        chosen, self._choosing = self._choosing, False
        if result.model is None:
            if self.window._state_of is not None:  # the status line back to the frame on screen
                self.window._show_state(*self.window._state_of)
            self._say_problem(result.error)
            if chosen:  # the model choice back to the model in effect
                self.window.panel.show_scene(self.window.scene, only={"material.model"})
            return
        changes = _model_changes(self.window.scene, result.model, result.copy)
        self._saved_with_copy(result.model, result.copy)
        previous, self.model = self.model, result.model
        before = dict(self.window.refused)
        if not self.window.apply(changes, from_panel=True):
            # The scene refused what the loader took: say so as the file's problem, not as a panel value.
            why = next((m for k, m in self.window.refused.items() if before.get(k) != m), "refused by the scene")
            self.window.refused.clear()
            self.window.refused.update(before)
            self.window._show_refusals()
            self.model = previous
            self._say_problem(f"{result.path}:0: {why}")
            return
        self.loaded_digest = result.model.digest
        self._clear_problem()
        self._build_fields()
        self.show_scene(self.window.scene)
        self.state.setText(f"{result.model.name} · loaded {time.strftime('%H:%M:%S')} "
                           f"(checked and compiled in {result.seconds:.1f} s)")
        self.window.request_render()  # the same scene keys, maybe a new text: draw it again

    def _clear_overlay(self) -> None:
        waiting = self.window.viewport.waiting
        if waiting is not None and waiting.waiting_for and waiting.waiting_for.startswith("the user model"):
            self.window.viewport.show_waiting(None)

    def _say_problem(self, message: str) -> None:
        """The file's problem where the user sees it: in the group, over the picture (at
        its foot) and in the status bar, until a load succeeds."""
        self.error = message
        kept = f" · showing the last good version, {self.model.name}" if self.model is not None else ""
        self.problem.setText(message + kept)
        self.problem.show()
        self.state.setText("")
        self.status_note.setText("user model: the file has an error · the last good version is shown ·"
                                 if self.model is not None else "user model: the file has an error ·")
        self.status_note.setToolTip(message)
        self.setVisible(True)  # also when the scene's model is not "user" yet (a first load failed)
        self.window.viewport.update()

    def _clear_problem(self) -> None:
        self.error = None
        self.problem.hide()
        self.status_note.setText("")
        self.status_note.setToolTip("")
        self.window.viewport.update()

    def _paint_problem(self, painter, viewport) -> None:
        """The message over the foot of the picture (the banner at its head is the panel's refusals')."""
        if not self.error:
            return
        metrics = painter.fontMetrics()
        flags = int(Qt.AlignLeft | Qt.AlignVCenter | Qt.TextWordWrap)
        width = max(40, viewport.width() - 16)
        height = metrics.boundingRect(0, 0, width, 10_000, flags, self.error).height() + metrics.height()
        rect = QRectF(0, viewport.height() - height, viewport.width(), height)
        painter.fillRect(rect, QColor(150, 30, 25, 220))
        painter.setPen(QColor(255, 255, 255))
        painter.drawText(rect.adjusted(8, 0, -8, 0), flags, self.error)

    # ---- fields ----------------------------------------------------------------------
    def _build_fields(self) -> None:
        names = tuple((p.name, p.lo, p.hi, p.default, p.description) for p in self.model.parameters)
        if self._built == names:
            return
        self._built = names
        while self.form.rowCount():
            self.form.removeRow(0)
        self.fields = {}
        for p in self.model.parameters:
            editor = NumberEditor(_field_key(p))
            editor.edited.connect(lambda value, name=p.name: self.changed.emit({f"material.user.{name}": value}))
            label = QLabel(p.name)
            label.setToolTip(editor.toolTip())
            self.form.addRow(label, editor)
            self.fields[p.name] = editor
            for widget in (editor.box, editor.box.lineEdit()):  # the panel's keyboard and wheel rules
                widget.installEventFilter(self.window.guard)
        self.formula.setText(self.model.formula)  # the file's FORMULA line, as written ("S = ...")
        self.formula.setVisible(bool(self.model.formula))

    def show_scene(self, scene, skip=()) -> None:
        """Follow the scene: shown for material.model = "user", its values in the fields;
        a scene naming a file rather than one of this window's copies (a scene opened,
        say) has that file watched and loaded."""
        user = scene["material.model"] == "user"
        self.setVisible(user or (self.error is not None and self.model is None))
        path = scene["material.user_model"]
        if not user or not path:
            return
        if not self.snapshots.is_copy(path):
            resolved = Path(path).resolve()
            if resolved != self.path or self._pending is None and self.error is None:
                self._watch(resolved)
                self._start_load()
            return
        shown = self.snapshots.file_of(path)
        self.file_label.setText(shown.name)
        self.file_label.setToolTip(str(shown))
        values = scene.material().user_values()
        for name, editor in self.fields.items():
            if f"material.user.{name}" not in skip and name in values:
                editor.set_value(values[name])

    def _saved_with_copy(self, model, copy: Path) -> None:
        """The scene as saved, naming the copy where it names its file: loading the file
        is no edit of the scene (the title's mark, the question on quit)."""
        saved = self.window._saved
        if saved["material.model"] == "user" and self.snapshots.file_of(saved["material.user_model"]) == self.path:
            try:
                self.window._saved = saved.updated(_model_changes(saved, model, copy))
            except SceneError:
                pass  # the saved values do not fit this version: the scene is then modified indeed

    def scene_text(self, scene, folder: Path | None) -> str:
        """``scene.to_toml()`` naming the model file itself rather than this window's copy,
        relative to the scene file's ``folder`` where it lies inside it."""
        text = scene.to_toml()
        path = scene["material.user_model"]
        if not self.snapshots.is_copy(path):
            return text
        import tomlkit

        original = self.snapshots.file_of(path)
        shown = str(original)
        if folder is not None:
            try:
                shown = original.relative_to(folder.resolve()).as_posix()
            except ValueError:
                pass
        doc = tomlkit.parse(text)
        doc["material"]["user_model"] = shown
        return tomlkit.dumps(doc)

    def show_refusals(self, refused: dict) -> None:
        for name, editor in self.fields.items():
            editor.show_error(refused.get(f"material.user.{name}"))


def _hook_model_choice(window, group: UserModelPanel) -> None:
    """The panel's model choice: its "user" entry reads "user model…" and opens the
    chooser (also when it is the model already: another file); the other entries go to
    the scene as before."""
    editor = window.panel.editors["material.model"]
    box = editor.box
    index = box.findText("user")
    if index < 0:
        return  # a scene schema without user models: nothing to hook
    box.setItemText(index, USER_ITEM)
    to_text = lambda v: USER_ITEM if v == "user" else v  # noqa: E731
    editor._set = lambda value: box.setCurrentText(to_text(value))
    editor.value = lambda: "user" if box.currentText() == USER_ITEM else box.currentText()
    box.currentTextChanged.disconnect(editor._emit)

    def picked(text: str) -> None:
        if editor._setting or text == USER_ITEM:
            return  # the user entry is handled on activation: the chooser decides
        editor.edited.emit(text)

    box.currentTextChanged.connect(picked)

    def activated(i: int) -> None:
        if box.itemText(i) == USER_ITEM:
            scene = window.scene
            if scene["material.model"] != "user" and scene["material.user_model"] and group.model is not None:
                window.apply({"material.model": "user"}, from_panel=True)  # the file chosen before
            else:
                QTimer.singleShot(0, group.choose_file)  # after the list has closed

    box.activated.connect(activated)


def install_user_model(window) -> UserModelPanel:
    """The group under the panel's Material group, the model choice's entry, and the
    panel's scene and refusals followed."""
    group = UserModelPanel(window)
    group.changed.connect(lambda changes: window.apply(changes, from_panel=True))
    column = window.panel.widget().layout()
    at = next((i + 1 for i in range(column.count()) if isinstance(column.itemAt(i).widget(), QGroupBox)
               and column.itemAt(i).widget().title() == "Material"), column.count() - 1)
    column.insertWidget(at, group)
    _hook_model_choice(window, group)
    panel = window.panel
    show, refusals = panel.show_scene, panel.show_refusals

    def show_scene(scene, skip=(), only=None):
        show(scene, skip, only)
        if only is None or any(k.startswith("material.") for k in only):
            group.show_scene(scene, skip)

    def show_refusals(refused):
        refusals(refused)
        group.show_refusals(refused)

    panel.show_scene, panel.show_refusals = show_scene, show_refusals
    _hook_saving(window, group)
    group.show_scene(window.scene)
    return group


def _hook_saving(window, group: UserModelPanel) -> None:
    """Save and Save as write the model file's own path (the window's scene names a copy)."""
    window.docs.text_of_scene = group.scene_text

    def model_file_of(scene):
        """The user's model file a scene's copy stands for (None: no copy in the scene)."""
        path = scene["material.user_model"] if scene["material.model"] == "user" else None
        return group.snapshots.file_of(path) if group.snapshots.is_copy(path) else None

    window.docs.model_file_of = model_file_of  # File → Report… shows it (report_action.py)
