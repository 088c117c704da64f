"""The one line a benchmark's table names its machine by: host, CPU model, logical CPUs
and Python (benchmarks/user_model_drag.py and model_first_render.py)."""
from __future__ import annotations

import os
import platform
from pathlib import Path


def machine_line() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{platform.node()}: {cpu}, {os.cpu_count()} logical CPUs, Python {platform.python_version()}"


def write_between(path: Path, begin: str, end: str, table: str) -> None:
    """Put ``table`` (which starts with ``begin`` and ends with ``end``) in place of the part
    of the page between those markers, or at its end where it has none yet; written to a
    temporary name and renamed into place, so an interrupted run leaves the page whole."""
    text = path.read_text() if path.exists() else ""
    if begin in text and end in text:
        head, rest = text.split(begin, 1)
        text = head + table + rest.split(end, 1)[1]
    else:
        text = text.rstrip("\n") + ("\n\n" if text else "") + table + "\n"
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(text)
    tmp.replace(path)
