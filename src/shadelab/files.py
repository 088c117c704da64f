"""Writing files so that nothing is lost: a temporary name beside the target, then rename."""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

from .errors import SceneError

__all__ = ["write_atomic"]


def write_atomic(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path``; an existing file is replaced only once all is written."""
    p = Path(path)
    directory = p.parent if str(p.parent) else Path(".")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=directory)
    except OSError as e:
        raise SceneError(f"output {str(p)!r}: cannot write there ({e.strerror or e})") from None
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        if p.exists() and p.is_dir():
            raise SceneError(f"output {str(p)!r}: is a directory")
        os.replace(tmp, p)
    except BaseException as e:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(e, OSError):
            raise SceneError(f"output {str(p)!r}: cannot write there ({e.strerror or e})") from None
        raise
