"""Writing files so that nothing is lost: temporary names beside the targets, then renames.

``write_files`` writes several files all or nothing: every file is written in full to a
temporary name first, and only then are the targets replaced, with SIGTERM, SIGHUP and
SIGINT held back (``pthread_sigmask``) from the first rename to the last, so that a signal
never lands between them: both files new or both old. Should a rename fail, the ones
already made are undone from hard-linked copies of the old files. A signal while the
temporary files are written removes them first (a second signal waits until that is
done), then takes its usual course (the process ends with the signal, as it would have).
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

__all__ = ["write_atomic", "write_files", "same_file", "check_targets"]

_NAME_ROOM = 200  # bytes of the target's name kept in a temporary name: ".{name}.XXXXXXXX.tmp" fits 255
_SIGNALS = tuple(getattr(signal, n) for n in ("SIGTERM", "SIGHUP", "SIGINT") if hasattr(signal, n))
_CAN_MASK = hasattr(signal, "pthread_sigmask")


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


def _block(signals) -> set | None:
    """Hold ``signals`` back (they wait, pending, until unblocked); the mask before, or None."""
    return signal.pthread_sigmask(signal.SIG_BLOCK, signals) if _CAN_MASK and signals else None


def _unblock(mask) -> None:
    if mask is not None:
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)


@contextlib.contextmanager
def _signals_clean_up():
    """While the block runs, SIGTERM, SIGHUP and SIGINT raise _Signalled (so that the
    cleanup in the block runs), and are then delivered again to the handler that was there
    before. From the first signal on, they are held back until the cleanup is done: a
    doubled SIGTERM or Ctrl-C does not cut it short. Only the main thread can set
    handlers; elsewhere the block runs as it is."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {}
    state: dict = {"mask": None, "signum": None}

    def raise_signalled(signum, _frame):
        if state["signum"] is not None:  # a second one, let through before the mask: the first decides
            return
        state["signum"] = signum
        state["mask"] = _block(list(previous))
        raise _Signalled(signum)

    for s in _SIGNALS:
        old = signal.getsignal(s)
        if old is not signal.SIG_IGN and old is not None:  # an ignored signal stays ignored
            previous[s] = signal.signal(s, raise_signalled)
    try:
        yield
    except _Signalled as e:
        for s, old in previous.items():
            signal.signal(s, old)
        previous = {}
        signal.raise_signal(e.signum)  # pending while held back; the old handler gets it now:
        _unblock(state["mask"])  # the default one ends the process here
        raise SystemExit(128 + e.signum) from None  # a Python handler returned: still stop
    finally:
        for s, old in previous.items():
            signal.signal(s, old)
        _unblock(state["mask"])


@contextlib.contextmanager
def _signals_held():
    """SIGTERM, SIGHUP and SIGINT wait until the block is done (main thread or not: the
    mask is the calling thread's, and the others' handlers run in the main thread)."""
    mask = _block(_SIGNALS)
    try:
        yield
    finally:
        _unblock(mask)


_KINDS = ((stat.S_ISDIR, "is a folder"), (stat.S_ISFIFO, "is a FIFO (named pipe)"),
          (stat.S_ISCHR, "is a character device"), (stat.S_ISBLK, "is a block device"),
          (stat.S_ISSOCK, "is a socket"))


def _special(path) -> str | None:
    """What makes ``path`` no place for an output (a folder, a FIFO, a device, a socket:
    renaming over it would replace it, and writing into it is not saving a file), or None."""
    try:
        mode = os.stat(path).st_mode
    except (OSError, ValueError):
        return None  # not there (yet): a new file
    return next((why for test, why in _KINDS if test(mode)), None)


def check_targets(outputs, inputs=()) -> None:
    """Refuse, before anything is drawn, outputs that cannot be saved as files: an empty
    path, a folder, FIFO, device or socket, a missing folder, a path given twice, or the
    path of an input (``shadelab render cone.png -o cone.png`` would overwrite the scene).
    ``outputs`` and ``inputs``: (what the user typed it as, path) pairs; None paths skipped."""
    outputs = [(flag, p) for flag, p in outputs if p is not None]
    for i, (flag, path) in enumerate(outputs):
        shown = f"{flag} {quote(os.fsdecode(path))}"
        if not os.fsdecode(path):
            raise SceneError(f"{flag} \"\": the path is empty; give a file name")
        why = _special(path)
        if why:
            raise SceneError(f"{shown}: {why}; an output must be a regular file (or a new name)")
        folder = Path(path).parent
        if not folder.is_dir():
            raise SceneError(f"{shown}: no such folder {quote(os.fsdecode(folder))}")
        for other_flag, other in list(inputs) + outputs[:i]:
            if other is not None and os.fsdecode(other) and same_file(path, other):
                raise SceneError(f"{shown}: is the same file as {other_flag} {quote(os.fsdecode(other))}; "
                                 "each output needs a file of its own, and an input is never overwritten")


def _temp_prefix(p: Path) -> str:
    """'.' + the name cut to _NAME_ROOM bytes (at a character boundary) + '.'."""
    name = os.fsencode(p.name)[:_NAME_ROOM]
    return "." + os.fsdecode(name).encode("utf-8", "surrogateescape").decode("utf-8", "ignore") + "."


def _cannot(p: Path, e: OSError) -> SceneError:
    return SceneError(f"output {quote(os.fsdecode(p))}: cannot write there ({e.strerror or e})")


def _write_temp(p: Path, data: bytes, temps: list[str]) -> None:
    """``data`` in full in a new temporary file beside ``p``, its name added to ``temps``
    (at once, signals held: a signal never finds a temporary file that cleanup does not know)."""
    directory = p.parent if str(p.parent) else Path(".")
    why = _special(p)  # checked again here: a writer that never called check_targets
    if why:
        raise SceneError(f"output {quote(os.fsdecode(p))}: {why}; an output must be a regular file (or a new name)")
    try:
        with _signals_held():
            fd, tmp = tempfile.mkstemp(prefix=_temp_prefix(p), suffix=".tmp", dir=directory)
            temps.append(tmp)
    except OSError as e:
        raise _cannot(p, e) from None
    try:
        # mkstemp makes the file private (0600); give it the mode a plain write would have.
        os.fchmod(fd, stat.S_IMODE(os.stat(p).st_mode) if p.is_file() else _DEFAULT_MODE)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
    except OSError as e:
        raise _cannot(p, e) from None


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


def _commit(pairs: list[tuple[Path, str]]) -> None:
    """Rename each (target, temporary) into place, signals held back throughout: the
    targets are all replaced, or (a rename failed) all as they were, and no temporary or
    backup file is left either way."""
    with _signals_held():
        several = len(pairs) > 1
        # One file is replaced atomically by the rename alone; with several, keep the old
        # ones until all are in place, so that a failed rename can be undone.
        before = [(p.exists(), _link_old(p) if several else None) for p, _ in pairs]
        done = 0
        try:
            for target, tmp in pairs:
                os.replace(tmp, target)
                done += 1
        except OSError as e:
            for (target, _), (existed, backup) in reversed(list(zip(pairs[:done], before[:done]))):
                if not existed:
                    _unlink(os.fspath(target))
                elif backup is not None:
                    with contextlib.suppress(OSError):
                        os.replace(backup, target)
            for _, tmp in pairs[done:]:
                _unlink(tmp)
            raise _cannot(pairs[done][0], e) from None
        finally:
            for _, backup in before:
                if backup is not None:
                    _unlink(backup)


def write_files(items) -> None:
    """Write each (path, bytes) of ``items``: all targets replaced, or none."""
    items = [(Path(path), data) for path, data in items]
    for i, (p, _) in enumerate(items):
        if any(same_file(p, q) for q, _ in items[:i]):
            raise SceneError(f"output {quote(os.fsdecode(p))}: given twice; each output needs its own file")
    temps: list[str] = []
    with _signals_clean_up():
        try:
            for path, data in items:
                _write_temp(path, data, temps)
        except BaseException:
            for tmp in temps:
                _unlink(tmp)
            raise
        _commit([(path, tmp) for (path, _), tmp in zip(items, temps)])


def write_atomic(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path``; an existing file is replaced only once all is written."""
    write_files([(path, data)])
