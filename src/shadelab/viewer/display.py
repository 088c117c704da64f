"""Whether the viewer's window can be opened, found out before Qt can abort on it.

Qt ends the process (status 134, four lines about platform plugins) when its platform
cannot start: no X server at $DISPLAY, or the xcb plugin's libraries missing. So first
the display itself is opened with Xlib through ctypes (fast, and it names the display),
then Qt is started once in a child process: whatever stops it there is reported as one
line, and the viewer's own process never meets the abort.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import os
import re
import subprocess
import sys

from ..errors import quote

__all__ = ["display_problem", "HEADLESS_PLATFORMS", "debian_packages", "missing_xcb_libraries", "MissingLibraries"]

HEADLESS_PLATFORMS = ("offscreen", "minimal", "vnc", "eglfs", "linuxfb", "minimalegl", "vkkhrdisplay")
# Platforms that start anywhere (no device, no server): not worth a child process. Every
# other one is started once in a child first: eglfs with no DRM device, minimalegl with no
# EGL, wayland with no compositor and a misspelt name all abort the process (SIGABRT).
_ALWAYS_START = ("offscreen", "minimal")
_PROBE = "from PySide6.QtGui import QGuiApplication as A; a = A(['shadelab']); print(a.platformName())"
_PROBE_SECONDS = 30


# Debian / Ubuntu package of each shared library Qt's xcb plugin loads whose package name
# is not the library's name with its soname version appended (see debian_packages).
_PACKAGE_OF = {"libglib-2.0.so.0": "libglib2.0-0", "libGL.so.1": "libgl1", "libEGL.so.1": "libegl1",
               "libOpenGL.so.0": "libopengl0", "libGLX.so.0": "libglx0"}


class MissingLibraries(str):
    """A display problem that no display can solve: system libraries to install (the
    caller then suggests no xvfb-run, which needs the same libraries)."""


def debian_packages(libraries) -> list[str]:
    """The Debian / Ubuntu packages that ship ``libraries`` (sonames such as
    ``libxcb-icccm.so.4``), in order, once each. Debian names a library package after its
    soname: ``libxcb-icccm.so.4`` is in ``libxcb-icccm4``, and a name that ends in a digit
    takes a hyphen first (``libxkbcommon-x11.so.0``: ``libxkbcommon-x11-0``)."""
    out = []
    for soname in libraries:
        package = _PACKAGE_OF.get(soname)
        if package is None:
            name, _, version = soname.partition(".so")
            version = version.lstrip(".").split(".")[0]
            package = (name + ("-" if name[-1:].isdigit() else "") + version).lower()
        if package not in out:
            out.append(package)
    return out


def missing_xcb_libraries() -> list[str]:
    """The sonames that Qt's xcb platform plugin (and its Qt library) need and the system
    lacks, all of them at once, as ``ldd`` lists them ("not found"); [] where ldd or the
    plugin is not there. (Qt's own debug output names only the first one it failed on.)"""
    try:
        import PySide6

        qt = os.path.join(os.path.dirname(PySide6.__file__), "Qt")
    except ImportError:
        return []
    found: list[str] = []
    for path in (os.path.join(qt, "plugins", "platforms", "libqxcb.so"), os.path.join(qt, "lib", "libQt6XcbQpa.so.6")):
        if not os.path.exists(path):
            continue
        try:
            run = subprocess.run(["ldd", path], capture_output=True, text=True, errors="replace", timeout=20)
        except (OSError, subprocess.TimeoutExpired):
            return found
        for soname in re.findall(r"^\s*(\S+) => not found", run.stdout, re.MULTILINE):
            if soname not in found:
                found.append(soname)
    return found


def _missing_message(first: str) -> MissingLibraries:
    """One line: which libraries are missing, what works without them, and last the one
    command with their packages (errors.error_line never cuts a line's closing apt-get
    command: it cut the package names out of the middle of this one)."""
    libraries = missing_xcb_libraries() or [first]
    packages = debian_packages(libraries)
    many = len(libraries) > 1
    return MissingLibraries(
        f"Qt's window system plugin (xcb) cannot be loaded: the system {'libraries' if many else 'library'} "
        f"{', '.join(libraries)} {'are' if many else 'is'} missing ('shadelab render [SCENE] -o out.png' needs "
        f"none); on Debian or Ubuntu install {'them' if many else 'it'} with: sudo apt-get install {' '.join(packages)}")


def _x_display_opens(display: str) -> bool | None:
    """XOpenDisplay(display) != NULL, or None where Xlib is not installed."""
    name = ctypes.util.find_library("X11")
    if not name:
        return None
    try:
        xlib = ctypes.CDLL(name)
    except OSError:
        return None
    xlib.XOpenDisplay.restype = ctypes.c_void_p
    xlib.XOpenDisplay.argtypes = [ctypes.c_char_p]
    xlib.XCloseDisplay.argtypes = [ctypes.c_void_p]
    handle = xlib.XOpenDisplay(os.fsencode(display))
    if not handle:
        return False
    xlib.XCloseDisplay(handle)
    return True


def _qt_starts(env: dict) -> str | None:
    """None if Qt starts its platform in a child process, else why not (one line)."""
    try:
        run = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True,
                             errors="replace", timeout=_PROBE_SECONDS)
    except (OSError, subprocess.TimeoutExpired) as e:
        return f"Qt could not be started to check ({e.__class__.__name__})"
    if run.returncode == 0:
        return None
    missing = re.search(r"(lib[\w.+-]+\.so[\w.]*): cannot open shared object file", run.stderr)
    if missing:
        return _missing_message(missing.group(1))
    connect = re.search(r"could not connect to display (\S*)", run.stderr)
    if connect:
        return f"Qt cannot connect to the display {quote(connect.group(1))}"
    said = [line.strip() for line in run.stderr.splitlines()
            if line.strip() and not re.match(r"(qt\.core\.|QFactoryLoader|Got keys|checking directory|looking at|"
                                             r"Found metadata|loaded library|Available platform plugins)",
                                             line.strip())]
    reason = f" ({quote(said[0], limit=40, marks='')})" if said else ""
    return f"Qt's platform plugin {quote(env.get('QT_QPA_PLATFORM') or 'default')} could not be started{reason}"


def display_problem() -> str | None:
    """Why the viewer's window cannot be opened here (one line), or None."""
    platform = os.environ.get("QT_QPA_PLATFORM", "").split(":")[0]
    if platform in _ALWAYS_START or not sys.platform.startswith("linux"):
        return None
    if platform and platform != "xcb":  # eglfs, linuxfb, vnc, wayland, ...: whether it starts here
        return _qt_starts(dict(os.environ))
    display, wayland = os.environ.get("DISPLAY", ""), os.environ.get("WAYLAND_DISPLAY", "")
    uses_x = platform == "xcb" or (platform == "" and not wayland)
    if uses_x:
        if not display:
            return "no display to open the viewer on (DISPLAY is not set)"
        if _x_display_opens(display) is False:
            return f"cannot open the display DISPLAY={quote(display)}: no X server accepts connections there"
    elif not display and not wayland:
        return "no display to open the viewer on (neither WAYLAND_DISPLAY nor DISPLAY is set)"
    why = _qt_starts(dict(os.environ, QT_DEBUG_PLUGINS="1"))  # the debug lines name a missing library
    if isinstance(why, MissingLibraries):
        return why
    return f"{why} (DISPLAY={quote(display)})" if why and uses_x else why
