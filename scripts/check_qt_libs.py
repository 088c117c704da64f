"""Before `make run` opens the viewer: are the system libraries of Qt's X11 platform plugin
there? Qt itself, when one is missing, aborts with four lines that name one file (e.g.
libxcb-icccm.so.4), not the package, and suggest things that cannot help. This names
every missing library, its Debian/Ubuntu package and the one `apt-get install` line, and
exits 1 so that make stops there. Exit 0 when nothing is missing, when Qt is told to use
another platform (QT_QPA_PLATFORM=offscreen, wayland, ...), or when it cannot be told
(no ldd and no ldconfig: shadelab's own start-up check still reports it then).

    .venv/bin/python scripts/check_qt_libs.py

Plain standard library, no Qt import: it reads the plugin's dependencies with `ldd`.
"""
from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
from pathlib import Path

# The libraries Qt 6's xcb plugin links that a minimal Debian or Ubuntu lacks, first the six
# a fresh machine was seen to miss (issue 32), then the rest of the plugin's dependencies,
# with the Debian/Ubuntu package that holds each (`dpkg -S` on Debian 12).
PACKAGES = {
    "libxcb-cursor.so.0": "libxcb-cursor0",
    "libxcb-icccm.so.4": "libxcb-icccm4",
    "libxcb-image.so.0": "libxcb-image0",
    "libxcb-keysyms.so.1": "libxcb-keysyms1",
    "libxcb-render-util.so.0": "libxcb-render-util0",
    "libxkbcommon-x11.so.0": "libxkbcommon-x11-0",
    "libxkbcommon.so.0": "libxkbcommon0",
    "libxcb-util.so.1": "libxcb-util1",
    "libxcb-randr.so.0": "libxcb-randr0",
    "libxcb-shm.so.0": "libxcb-shm0",
    "libxcb-sync.so.1": "libxcb-sync1",
    "libxcb-xfixes.so.0": "libxcb-xfixes0",
    "libxcb-render.so.0": "libxcb-render0",
    "libxcb-shape.so.0": "libxcb-shape0",
    "libxcb-xkb.so.1": "libxcb-xkb1",
    "libxcb.so.1": "libxcb1",
    "libX11-xcb.so.1": "libx11-xcb1",
    "libX11.so.6": "libx11-6",
    "libGL.so.1": "libgl1",
    "libEGL.so.1": "libegl1",
    "libGLX.so.0": "libglx0",
    "libGLdispatch.so.0": "libglvnd0",
    "libglib-2.0.so.0": "libglib2.0-0",
    "libgthread-2.0.so.0": "libglib2.0-0",
    "libfreetype.so.6": "libfreetype6",
    "libfontconfig.so.1": "libfontconfig1",
    "libdbus-1.so.3": "libdbus-1-3",
}
SEEN_MISSING = list(PACKAGES)[:6]  # checked by ldconfig where there is no ldd


def xcb_plugin() -> Path | None:
    """PySide6's xcb platform plugin, found without importing Qt."""
    spec = importlib.util.find_spec("PySide6")
    if spec is None or not spec.submodule_search_locations:
        return None
    for root in spec.submodule_search_locations:
        plugin = Path(root) / "Qt" / "plugins" / "platforms" / "libqxcb.so"
        if plugin.exists():
            return plugin
    return None


def missing_from_ldd(output: str) -> list[str]:
    """The sonames ldd reports as 'not found', in its order, each once."""
    names = []
    for line in output.splitlines():
        name, _, where = line.strip().partition("=>")
        if where.strip() == "not found" and name.strip() not in names:
            names.append(name.strip())
    return names


def missing_libraries(plugin: Path) -> list[str] | None:
    """The plugin's missing libraries; None where neither ldd nor ldconfig can tell."""
    if shutil.which("ldd"):
        r = subprocess.run(["ldd", str(plugin)], capture_output=True, text=True, timeout=60)
        return missing_from_ldd(r.stdout)
    ldconfig = shutil.which("ldconfig") or ("/sbin/ldconfig" if os.path.exists("/sbin/ldconfig") else None)
    if ldconfig:
        known = subprocess.run([ldconfig, "-p"], capture_output=True, text=True, timeout=60).stdout
        return [name for name in SEEN_MISSING if f"{name} " not in known]
    return None


def message(missing: list[str]) -> str:
    packages = []
    for name in missing:
        package = PACKAGES.get(name)
        if package and package not in packages:
            packages.append(package)
    lines = ["shadelab: the viewer cannot start: Qt's X11 (xcb) platform plugin needs system libraries "
             "that are missing:"]
    for name in missing:
        package = PACKAGES.get(name)
        lines.append(f"  {name}" + (f"  (Debian/Ubuntu package {package})" if package
                                    else f"  (find its package with: apt-file search {name})"))
    if packages:
        sudo = "" if hasattr(os, "geteuid") and os.geteuid() == 0 else "sudo "
        lines += ["Install them, then run `make run` again (Debian/Ubuntu):",
                  f"  {sudo}apt-get install {' '.join(packages)}"]
    lines.append("(`shadelab render` and the other commands need none of them.)")
    return "\n".join(lines)


def main() -> int:
    platform = os.environ.get("QT_QPA_PLATFORM", "")
    if platform and not platform.startswith("xcb"):
        return 0
    plugin = xcb_plugin()
    if plugin is None:
        print("shadelab: PySide6's xcb platform plugin was not found; is the virtual environment installed?",
              file=sys.stderr)
        return 1
    missing = missing_libraries(plugin)
    if not missing:
        return 0
    print(message(missing), file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main())
