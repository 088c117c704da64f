"""Writing files so that nothing is lost: a temporary name beside the target, then rename."""
from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path

from .errors import SceneError

__all__ = ["write_atomic"]


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


_DEFAULT_MODE = 0o666 & ~_umask()  # what open() would have given a new file


def write_atomic(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path``; an existing file is replaced only once all is written."""
    p = Path(path)
    directory = p.parent if str(p.parent) else Path(".")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=directory)
    except OSError as e:
        raise SceneError(f"output {str(p)!r}: cannot write there ({e.strerror or e})") from None
    try:
        # mkstemp makes the file private (0600); give it the mode a plain write would have.
        os.fchmod(fd, stat.S_IMODE(os.stat(p).st_mode) if p.is_file() else _DEFAULT_MODE)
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
