"""The window's menus as application-wide actions, the checkable choices of the View menu,
and the list of every control that Help -> Keyboard and mouse shows."""
from __future__ import annotations

from html import escape

from PySide6.QtCore import Qt
from PySide6.QtGui import QAction, QActionGroup, QKeySequence
from PySide6.QtWidgets import QDialog, QDialogButtonBox, QTextBrowser, QVBoxLayout

__all__ = ["Actions", "CHOICES", "LOOK_CHOICES", "MOUSE_CONTROLS"]

# The View menu's exclusive choices: scene key, menu title, [(key, value, text)].
CHOICES = [
    ("render.mode", "Mode", [("S", "shaded", "Shaded"), ("W", "wireframe", "Wireframe"),
                             ("H", "hidden_line", "Hidden lines removed"), ("E", "shaded_edges", "Shaded with edges")]),
    ("render.shading", "Interpolation", [("F", "flat", "Flat"), ("G", "gouraud", "Gouraud (per vertex)"),
                                         ("P", "phong", "Phong (per pixel)")]),
    ("material.model", "Lighting model", [("1", "lambert", "Lambert"), ("2", "phong", "Phong"),
                                          ("3", "blinn_phong", "Blinn-Phong"), ("4", "cook_torrance", "Cook-Torrance")]),
]
# Choosing how to look at the scene is not editing it (no unsaved mark, no prompt on quit);
# the lighting model is part of the material, so choosing it is.
LOOK_CHOICES = frozenset({"render.mode", "render.shading"})

MOUSE_CONTROLS = [
    ("left-drag", "arcball: turns the body so that the surface follows the cursor"),
    ("right-drag", "rolls the body about the view axis"),
    ("wheel", "scales the body (x1.1 a notch), between a few pixels and three viewports across"),
    ("middle-drag, Shift+left-drag", "moves the body in the view plane"),
    ("Ctrl+left-drag, or a drag from the light marker", "moves the light in the view plane at its depth"),
    ("double-click", "resets the view (as R)"),
    ("Ctrl+Shift+click, or click with the toolbar's Probe tool on",
     "pins a probe on the body: the Probe dock shows every term of that pixel (Alt+click too, where the "
     "window manager does not take it to move windows)"),
    ("wheel over the panel", "scrolls the panel; a field's value changes by the wheel only once it has the focus"),
    ("Enter / Escape in a field", "commits / abandons the edit and gives the keys back to the viewport"),
]


def label(name: str, value: str) -> str:
    """The menu text of a choice ('Cook-Torrance'), for the status bar too."""
    for key, _, entries in CHOICES:
        if key == name:
            for _, v, text in entries:
                if v == value:
                    return text
    return value


class Actions:
    """Builds the menus of ``window`` and keeps the View menu's check marks on the scene."""

    def __init__(self, window):
        self.window = window
        self.choices: dict[str, dict[str, QAction]] = {}
        self.all: list[QAction] = []
        bar = window.menuBar()
        w, docs = window, window.docs
        file = bar.addMenu("&File")
        self._add(file, "&New scene", lambda: docs.new_scene(), QKeySequence.New,
                  "The default scene, untitled (unsaved changes are asked about first)")
        self._add(file, "&Open scene...", lambda: docs.open_scene(), QKeySequence.Open)
        docs.recent_menu = file.addMenu("Open &recent")
        self._add(file, "&Save scene", lambda: docs.save_scene(), QKeySequence.Save)
        self._add(file, "Save scene &as...", lambda: docs.save_scene_as(), "Ctrl+Shift+S")
        file.addSeparator()
        self._add(file, "&Export image...", lambda: docs.export_image(), "Ctrl+E")
        self._add(file, "Export &mesh...", lambda: docs.export_mesh(), "Ctrl+M")
        file.addSeparator()
        self._add(file, "&Quit", w.close, QKeySequence.Quit)
        view = self.view_menu = bar.addMenu("&View")
        for name, title, entries in CHOICES:
            section = view.addMenu(title)
            group = QActionGroup(window)
            group.setExclusive(True)
            self.choices[name] = {}
            for key, value, text in entries:
                action = self._add(section, text, lambda _=False, n=name, v=value: w.choose(n, v), key,
                                   f'{name} = "{value}"')
                action.setCheckable(True)
                group.addAction(action)
                self.choices[name][value] = action
        view.addSeparator()
        self.light_marker = self._add(view, "Show the &light marker", w.toggle_light, "L")
        self.light_marker.setCheckable(True)
        self.light_marker.setChecked(True)
        self._add(view, "&Reset view", w.reset_view, "R",
                  "Back to the scene's own rotation, scale and translation (also: double-click)")
        self._add(view, "&Frame the body", w.frame_body, "Home",
                  "Centre the body and fit it to the view, keeping its rotation")
        self._add(view, "Reset the l&ight", w.reset_light, "Shift+L", "Back to the scene's own light position")
        view.addSeparator()
        self.panels_menu = view.addMenu("&Panels")  # filled by add_panels, once every dock exists
        help_menu = bar.addMenu("&Help")
        self._add(help_menu, "&Keyboard and mouse", w.show_controls, QKeySequence.HelpContents)

    def add(self, menu, text, slot, shortcut=None, tip=None) -> QAction:
        """An action in ``menu``; its shortcut works wherever the focus is, and F1 lists it."""
        return self._add(menu, text, slot, shortcut, tip)

    def _add(self, menu, text, slot, shortcut=None, tip=None) -> QAction:
        action = QAction(text, self.window)
        if shortcut:
            action.setShortcut(QKeySequence(shortcut))
            # Application-wide: the keys work with the focus in the panel, or in a floating dock.
            action.setShortcutContext(Qt.ApplicationShortcut)
        if tip:
            action.setToolTip(tip)
            action.setStatusTip(tip)
        action.triggered.connect(slot)
        menu.addAction(action)
        self.all.append(action)
        return action

    def add_panels(self) -> None:
        """View -> Panels: a check entry for every dock and toolbar of the window, to close
        and bring back each one (Qt's own toggle actions)."""
        from PySide6.QtWidgets import QDockWidget, QToolBar

        self.panels_menu.clear()
        for kind in (QDockWidget, QToolBar):
            for widget in self.window.findChildren(kind):
                if widget.parent() is self.window:
                    self.panels_menu.addAction(widget.toggleViewAction())

    def sync(self, scene) -> None:
        """Check the entries that match the scene (whatever changed it: key, menu or panel)."""
        for name, actions in self.choices.items():
            action = actions.get(scene[name])
            if action is not None and not action.isChecked():
                action.setChecked(True)

    def controls_html(self) -> str:
        """Every control: each action with a shortcut (from the actions themselves), then the mouse."""
        rows, seen = [], set()
        # The menus' actions first, then any other the window has (the compare toolbar's, say).
        for action in self.all + self.window.findChildren(QAction):
            if action.shortcut().isEmpty() or id(action) in seen:
                continue
            seen.add(id(action))
            text = action.text().replace("&", "")
            keys = action.shortcut().toString(QKeySequence.NativeText)
            rows.append((keys, text))
        rows += MOUSE_CONTROLS
        body = "".join(f"<tr><td><b>{escape(k)}</b></td><td>{escape(v)}</td></tr>" for k, v in rows)
        return f"<table cellspacing='6'>{body}</table>"


def show_controls(parent, html: str) -> QDialog:
    """Help -> Keyboard and mouse: a dialog listing every control (non-blocking)."""
    dialog = QDialog(parent)
    dialog.setWindowTitle("Keyboard and mouse")
    layout = QVBoxLayout(dialog)
    text = QTextBrowser()
    text.setHtml(html)
    layout.addWidget(text)
    buttons = QDialogButtonBox(QDialogButtonBox.Close)
    buttons.rejected.connect(dialog.close)
    layout.addWidget(buttons)
    dialog.resize(620, 560)
    dialog.show()
    return dialog
