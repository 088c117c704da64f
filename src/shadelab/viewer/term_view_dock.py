"""Term views in the viewer: T / Shift+T cycle ``render.show`` through the views, and the
view's legend (the same picture ``shadelab render`` burns in) is shown in a dock beside
the view, hidden while the colour image is shown."""
from __future__ import annotations

import numpy as np
from PySide6.QtCore import Qt
from PySide6.QtGui import QImage, QPixmap
from PySide6.QtWidgets import QDockWidget, QLabel

from ..pipeline.legend import legend_image
from ..pipeline.term_views import SHOWS

__all__ = ["TermViews", "install_term_views"]


class TermViews:
    def __init__(self, window):
        self.window = window
        self.dock = QDockWidget("Legend", window)
        self.dock.setObjectName("legend")
        self.label = QLabel()
        self.label.setAlignment(Qt.AlignTop | Qt.AlignHCenter)
        self.dock.setWidget(self.label)
        self.dock.hide()
        self._pixels = None
        self.legend = None

    def cycle(self, step: int) -> None:
        current = self.window.scene["render.show"]
        self.window.apply({"render.show": SHOWS[(SHOWS.index(current) + step) % len(SHOWS)]})

    def frame_shown(self, legend) -> None:
        """A frame is on screen: show its legend, or hide the dock for the colour image."""
        if legend == self.legend:
            return
        self.legend = legend
        if legend is None:
            self.dock.hide()
            return
        self._pixels = np.ascontiguousarray(legend_image(legend, 170, 220))  # short: the probe table shares the side
        h, w, _ = self._pixels.shape
        self.label.setPixmap(QPixmap.fromImage(QImage(self._pixels.data, w, h, 3 * w, QImage.Format_RGB888)))
        self.dock.show()


def install_term_views(window, menus) -> TermViews:
    """The legend dock, and T / Shift+T in the View menu (``menus``: the window's Actions)."""
    views = TermViews(window)
    window.addDockWidget(Qt.LeftDockWidgetArea, views.dock)
    menus.view_menu.addSeparator()
    for text, key, step in (("Next term view", "T", 1), ("Previous term view", "Shift+T", -1)):
        menus.add(menus.view_menu, text, lambda _=False, s=step: views.cycle(s), key,
                  "render.show: " + ", ".join(SHOWS))
    return views
