"""Writing files so that nothing is lost: temporary names beside the targets, then renames.

``write_files`` writes several files all or nothing: every file is written in full to a
temporary name first, and only then are the targets replaced; should a replacement fail,
the ones already made are undone from hard-linked copies of the old files. SIGTERM and
SIGHUP while files are written remove the temporary files first, then take their usual
course (the process ends with the signal, as it would have).
"""
from __future__ import annotations

import contextlib
import os
import signal
import stat
import tempfile
import threading
from pathlib import Path

from .errors import SceneError, quote

__all__ = ["write_atomic", "write_files", "same_file"]

_NAME_ROOM = 200  # bytes of the target's name kept in a temporary name: ".{name}.XXXXXXXX.tmp" fits 255
_SIGNALS = tuple(getattr(signal, n) for n in ("SIGTERM", "SIGHUP") if hasattr(signal, n))


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


_DEFAULT_MODE = 0o666 & ~_umask()  # what open() would have given a new file


class _Signalled(BaseException):
    """SIGTERM / SIGHUP arrived while files were being written."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


@contextlib.contextmanager
def _signals_clean_up():
    """While the block runs, SIGTERM and SIGHUP raise _Signalled (so that the cleanup in
    the block runs), and are then delivered again to the handler that was there before.
    Only the main thread can set handlers; elsewhere the block runs as it is."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {}

    def raise_signalled(signum, _frame):
        raise _Signalled(signum)

    for s in _SIGNALS:
        old = signal.getsignal(s)
        if old is not signal.SIG_IGN:  # an ignored signal stays ignored
            previous[s] = signal.signal(s, raise_signalled)
    try:
        yield
    except _Signalled as e:
        for s, old in previous.items():
            signal.signal(s, old)
        previous = {}
        signal.raise_signal(e.signum)  # the default handler ends the process here
        raise SystemExit(128 + e.signum) from None  # a Python handler returned: still stop
    finally:
        for s, old in previous.items():
            signal.signal(s, old)


def _temp_prefix(p: Path) -> str:
    """'.' + the name cut to _NAME_ROOM bytes (at a character boundary) + '.'."""
    name = os.fsencode(p.name)[:_NAME_ROOM]
    return "." + os.fsdecode(name).encode("utf-8", "surrogateescape").decode("utf-8", "ignore") + "."


def _cannot(p: Path, e: OSError) -> SceneError:
    return SceneError(f"output {quote(os.fsdecode(p))}: cannot write there ({e.strerror or e})")


def _write_temp(p: Path, data: bytes) -> str:
    directory = p.parent if str(p.parent) else Path(".")
    if p.is_dir():
        raise SceneError(f"output {quote(os.fsdecode(p))}: is a folder")
    try:
        fd, tmp = tempfile.mkstemp(prefix=_temp_prefix(p), suffix=".tmp", dir=directory)
    except OSError as e:
        raise _cannot(p, e) from None
    try:
        # mkstemp makes the file private (0600); give it the mode a plain write would have.
        os.fchmod(fd, stat.S_IMODE(os.stat(p).st_mode) if p.is_file() else _DEFAULT_MODE)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
    except BaseException as e:
        _unlink(tmp)
        if isinstance(e, OSError):
            raise _cannot(p, e) from None
        raise
    return tmp


def _unlink(path: str) -> None:
    try:
        os.unlink(path)
    except OSError:
        pass


def same_file(a, b) -> bool:
    """Whether two paths name the same file (existing or not)."""
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.realpath(a) == os.path.realpath(b)


def _link_old(p: Path) -> str | None:
    """A hard link to the file now at ``p`` (to undo its replacement), or None."""
    if not p.is_file():
        return None
    for _ in range(8):
        backup = tempfile.mktemp(prefix=_temp_prefix(p), suffix=".old", dir=p.parent)
        try:
            os.link(p, backup)
            return backup
        except FileExistsError:
            continue
        except OSError:  # no hard links here: the replacement cannot be undone
            return None
    return None


_NEW = object()  # in ``done``: the target did not exist before, so undoing removes it


def write_files(items) -> None:
    """Write each (path, bytes) of ``items``: all targets replaced, or none."""
    items = [(Path(path), data) for path, data in items]
    for i, (p, _) in enumerate(items):
        if any(same_file(p, q) for q, _ in items[:i]):
            raise SceneError(f"output {quote(os.fsdecode(p))}: given twice; each output needs its own file")
    temps: list[str] = []
    done: list[tuple[Path, str | None]] = []  # replaced so far: a link to the old file, _NEW or None
    current = items[0][0] if items else None
    with _signals_clean_up():
        try:
            for current, data in items:
                temps.append(_write_temp(current, data))
            for (current, _), tmp in zip(items, temps):
                # One file is replaced atomically by the rename alone; with several, keep the
                # old ones until all are in place, so a failed rename can be undone.
                existed = current.exists()
                backup = _link_old(current) if len(items) > 1 else None
                try:
                    os.replace(tmp, current)
                except BaseException:
                    if backup is not None:
                        _unlink(backup)
                    raise
                done.append((current, backup if existed else _NEW))
        except BaseException as e:
            for tmp in temps:
                _unlink(tmp)
            for p, backup in reversed(done):  # undo: the old files come back, new ones go
                if backup is _NEW:
                    _unlink(os.fspath(p))
                elif backup is not None:
                    with contextlib.suppress(OSError):
                        os.replace(backup, p)
            if isinstance(e, OSError):
                raise _cannot(current, e) from None
            raise
        finally:
            for _, backup in done:
                if backup is not None and backup is not _NEW:
                    _unlink(backup)


def write_atomic(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path``; an existing file is replaced only once all is written."""
    write_files([(path, data)])
